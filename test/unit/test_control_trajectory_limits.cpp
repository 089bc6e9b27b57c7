// The trajectory contract read from config/trajectory_limits.yaml (shared with
// tools/design_trajectories): the loader's defaults are the file's values, a bad file names
// its key, and the loader applies the limits it is given.
#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/control/trajectory_limits.h"

#include "test_support.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <fstream>

using cdpr_printer::control::loadTrajectoryLimits;
using cdpr_printer::control::loadTrajectoryString;
using cdpr_printer::control::TrajectoryChecks;
using cdpr_printer::control::TrajectoryLimits;
using cdpr_printer::core::ConfigError;
namespace test = cdpr_printer::test;

namespace
{
std::string writeLimits(const std::string& name, const std::string& body)
{
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << "trajectory_limits:\n" << body;
  return path;
}

const char* const kShippedBody =
    "  workspace_margin_m: 0.05\n  min_radius_of_curvature_m: 0.10\n"
    "  min_parametric_speed: 0.05\n  min_self_intersections: 2\n  speed_m_s: [0.001, 0.2]\n"
    "  max_layers: 100000\n";

std::string replaced(const std::string& from, const std::string& to)
{
  std::string body = kShippedBody;
  body.replace(body.find(from), from.size(), to);
  return body;
}
}  // namespace

TEST(TrajectoryLimits, TheLoadersDefaultsAreTheShippedFile)
{
  // The file read here with yaml-cpp alone, not through the loader under test.
  const YAML::Node file =
      YAML::LoadFile(test::shippedConfig("trajectory_limits.yaml"))["trajectory_limits"];
  const TrajectoryChecks checks;
  EXPECT_EQ(checks.workspace_margin_m, file["workspace_margin_m"].as<double>());
  EXPECT_EQ(checks.min_radius_of_curvature_m, file["min_radius_of_curvature_m"].as<double>());
  EXPECT_EQ(checks.min_parametric_speed, file["min_parametric_speed"].as<double>());
  EXPECT_EQ(checks.min_self_intersections, file["min_self_intersections"].as<int>());
  EXPECT_EQ(checks.min_speed_m_s, file["speed_m_s"][0].as<double>());
  EXPECT_EQ(checks.max_speed_m_s, file["speed_m_s"][1].as<double>());
  EXPECT_EQ(checks.max_layers, file["max_layers"].as<long>());
}

TEST(TrajectoryLimits, ABadFileNamesFileKeyAndWhy)
{
  struct Case
  {
    std::string body, key, why;
  };
  const Case cases[] = {
      {replaced("workspace_margin_m: 0.05", "workspace_margin_m: \"0.05\""),
       "trajectory_limits.workspace_margin_m", ""},
      {replaced("speed_m_s: [0.001, 0.2]", "speed_m_s: [0.2, 0.001]"),
       "trajectory_limits.speed_m_s", ""},
      {replaced("max_layers: 100000", "max_layers: 0"), "trajectory_limits.max_layers", ""},
      {replaced("min_self_intersections: 2", "min_self_intersections: 2.5"),
       "trajectory_limits.min_self_intersections", ""},
      {std::string(kShippedBody) + "  margin: 1\n", "margin", "unknown"},
  };
  int k = 0;
  for (const Case& c : cases)
  {
    const std::string path = writeLimits("limits_" + std::to_string(k++) + ".yaml", c.body);
    try
    {
      loadTrajectoryLimits(path);
      ADD_FAILURE() << "accepted: " << c.body;
    }
    catch (const ConfigError& e)
    {
      EXPECT_EQ(e.file(), path);
      EXPECT_NE(e.key().find(c.key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(c.why), std::string::npos) << e.what();
    }
    std::remove(path.c_str());
  }
}

TEST(TrajectoryLimits, TheLoaderAppliesTheLimitsItIsGiven)
{
  // The shipped default trajectory (3 cm/s) under limits that ask for 5 cm/s at least, or
  // more crossings than it has: refused, naming the key.
  const std::string text = [] {
    std::ifstream in(test::shippedConfig("trajectories/default.yaml"));
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }();
  const auto& g = test::referenceGeometry();
  EXPECT_NO_THROW(loadTrajectoryString(text, "default.yaml", g));
  const std::string path =
      writeLimits("limits_fast.yaml", replaced("[0.001, 0.2]", "[0.05, 0.2]"));
  const TrajectoryLimits fast = loadTrajectoryLimits(path);
  std::remove(path.c_str());
  TrajectoryChecks checks;
  checks.min_speed_m_s = fast.min_speed_m_s;
  checks.max_speed_m_s = fast.max_speed_m_s;
  try
  {
    loadTrajectoryString(text, "default.yaml", g, checks);
    ADD_FAILURE() << "a 3 cm/s trajectory accepted with a 5 cm/s minimum";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.key(), "trajectory.speed") << e.what();
  }
  checks = TrajectoryChecks();
  checks.max_layers = 0;
  EXPECT_THROW(loadTrajectoryString(text, "default.yaml", g, checks), ConfigError);
}
