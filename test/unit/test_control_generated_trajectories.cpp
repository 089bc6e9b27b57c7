// The curves written by tools/design_trajectories load in the controller's trajectory
// validation, and the scores the tool wrote agree with what the controller computes.
// test/data/generated_trajectories/ holds a run of the tool (its pytest checks that the tool
// still writes exactly these files); CDPR_GENERATED_TRAJECTORIES=DIR checks another run.
#include "cdpr_printer/control/trajectory.h"

#include "test_support.h"

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace
{
std::vector<std::string> generatedFiles()
{
  const char* env = std::getenv("CDPR_GENERATED_TRAJECTORIES");
  const std::string dir = env != nullptr && *env != '\0' ?
                              std::string(env) :
                              std::string(CDPR_TEST_DATA_DIR) + "/generated_trajectories";
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
  {
    const std::string name = entry.path().filename().string();
    if (name.rfind("trajectory_", 0) == 0 && entry.path().extension() == ".yaml")
    {
      files.push_back(entry.path().string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

TEST(GeneratedTrajectories, LoadWithTheArtistsChecksAndMatchTheirScores)
{
  const core::Geometry& geometry = test::referenceGeometry();
  const std::vector<std::string> files = generatedFiles();
  ASSERT_GE(files.size(), 3u) << "no generated trajectories to check";
  for (const std::string& path : files)
  {
    SCOPED_TRACE(path);
    control::TrajectoryConfig config;
    // Default checks: the loader's workspace margin, cusp bound and two crossings.
    ASSERT_NO_THROW(config = control::loadTrajectoryFile(path, geometry)) << path;
    const control::Trajectory curve(config.points);
    const YAML::Node scores = YAML::LoadFile(path)["trajectory"]["scores"];
    ASSERT_TRUE(scores.IsMap()) << "no trajectory.scores in " << path;

    EXPECT_NEAR(curve.length_m(), scores["length_m"].as<double>(), 2e-3);
    EXPECT_EQ(curve.selfIntersections(), scores["self_intersections"].as<int>());
    EXPECT_GE(curve.selfIntersections(), 2);
    // The tool samples the spline more densely than the loader: its minimum is the lower.
    const double r_min = scores["min_radius_m"].as<double>();
    EXPECT_GE(curve.minRadiusOfCurvature_m(), r_min - 1e-3);
    EXPECT_LE(curve.minRadiusOfCurvature_m(), r_min * 1.03);

    const core::WorkspaceConfig& ws = geometry.workspace;
    double border = 1e9;
    for (const Eigen::Vector2d& p : curve.sample(0.005))
    {
      border = std::min({border, p.x() - ws.min_m.x(), ws.max_m.x() - p.x(), p.y() - ws.min_m.y(),
                         ws.max_m.y() - p.y()});
    }
    EXPECT_NEAR(border, scores["border_distance_m"].as<double>(), 2e-3);
    EXPECT_GE(border, control::TrajectoryChecks().workspace_margin_m);
    EXPECT_NEAR(scores["time_per_layer_s"].as<double>(), curve.length_m() / config.speed_m_s, 0.1);
  }
}

}  // namespace
}  // namespace cdpr_printer
