// cdpr_estimate, the program itself: requests built from simulated scans with the truth
// known, the documented conventions (ray angles, no-return spellings, defaults), and bad
// lines answered with {"error": ...} without stopping.
#include "cdpr_printer/core/ik.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_estimation_scan_sim.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

using namespace cdpr_printer;
using estimation::LidarId;
using nlohmann::json;
using Eigen::Vector3d;

namespace
{
constexpr double kDeg = M_PI / 180.0;

/// Runs the program on the given lines; returns its output lines.
std::vector<std::string> run(const std::vector<std::string>& lines, const std::string& args = "")
{
  const std::string input = ::testing::TempDir() + "cdpr_estimate_input.jsonl";
  {
    std::ofstream out(input, std::ios::binary);
    for (const std::string& l : lines)
    {
      out << l << "\n";
    }
  }
  const std::string command = std::string(CDPR_ESTIMATE_CLI) + " " + args + " < " + input;
  FILE* pipe = popen(command.c_str(), "r");
  EXPECT_NE(pipe, nullptr);
  std::vector<std::string> answers;
  std::string current;
  char buffer[65536];
  std::size_t n;
  while ((n = fread(buffer, 1, sizeof(buffer), pipe)) > 0)
  {
    current.append(buffer, n);
  }
  EXPECT_EQ(pclose(pipe), 0);
  std::istringstream in(current);
  std::string line;
  while (std::getline(in, line))
  {
    answers.push_back(line);
  }
  return answers;
}

json scanJson(const estimation::LaserScan& s)
{
  json ranges = json::array();
  for (float r : s.ranges)
  {
    if (std::isfinite(r))
    {
      ranges.push_back(r);
    }
    else
    {
      ranges.push_back(nullptr);
    }
  }
  return json{{"lidar", estimation::lidarName(s.lidar)},
              {"angle_min", s.angle_min},
              {"angle_increment", s.angle_increment},
              {"ranges", ranges}};
}

json gravityJson(const sim::DrumPose& pose)
{
  const Vector3d g = test::gravityDrum(pose);
  return json::array({g.x(), g.y(), g.z()});
}

json localizeRequest(const sim::DrumPose& pose, const sim::Room& room, std::uint64_t seed)
{
  json scans = json::array();
  for (int k = 0; k < 3; ++k)
  {
    for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
    {
      scans.push_back(scanJson(test::simulateScan(
          id, k, [&](double) { return pose; }, room, seed + 10 * k + static_cast<int>(id))));
    }
  }
  return json{{"op", "localize"}, {"scans", scans}, {"gravity_drum", gravityJson(pose)}};
}
}  // namespace

TEST(EstimateCli, LocalizeAndHeightOnSimulatedScans)
{
  const core::Geometry& g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 3);
  const sim::DrumPose pose =
      test::drumPose(Vector3d(0.4, 0.6, 1.1), 2.0 * kDeg, 0.4 * kDeg, -0.3 * kDeg);
  const json height_request{
      {"op", "height"},
      {"scan", scanJson(test::simulateScan(
                   LidarId::kVertical, 0.0, [&](double) { return pose; }, room, 9))},
      {"gravity_drum", gravityJson(pose)}};
  const std::vector<std::string> out =
      run({localizeRequest(pose, room, 40).dump(), height_request.dump()});
  ASSERT_EQ(out.size(), 2u);
  const json loc = json::parse(out[0]);
  ASSERT_TRUE(loc.contains("candidates")) << out[0];
  ASSERT_GE(loc["candidates"].size(), 1u) << out[0];
  const json& best = loc["candidates"][0];
  EXPECT_NEAR(best["x"].get<double>(), 0.4, 0.004) << out[0];
  EXPECT_NEAR(best["y"].get<double>(), 0.6, 0.004) << out[0];
  EXPECT_NEAR(best["yaw"].get<double>(), test::yawOf(pose), 0.2 * kDeg);
  EXPECT_EQ(best["walls"][0], "NORTH");
  EXPECT_TRUE(best["walls"][1] == "WEST" || best["walls"][1] == "EAST");
  ASSERT_EQ(best["variance"].size(), 2u);
  EXPECT_GT(best["variance"][0].get<double>(), 0.0);
  const json h = json::parse(out[1]);
  ASSERT_TRUE(h.contains("z")) << out[1];
  EXPECT_NEAR(h["z"].get<double>(), 1.1, 0.005) << out[1];
  EXPECT_NEAR(h["fictive_height"].get<double>(), 0.0, 1e-9) << out[1];
}

TEST(EstimateCli, NoReturnSpellingsAndYawRange)
{
  const core::Geometry& g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 3);
  const sim::DrumPose pose = test::drumPose(Vector3d(-0.3, 0.2, 1.0), -1.0 * kDeg);
  json request = localizeRequest(pose, room, 70);
  // Spell the no-returns every documented way: the answer must not change.
  std::string text = request.dump();
  std::string mixed;
  int k = 0;
  for (std::size_t pos = 0;;)
  {
    const std::size_t at = text.find("null", pos);
    if (at == std::string::npos)
    {
      mixed += text.substr(pos);
      break;
    }
    const char* spellings[] = {"null", "0.0", "inf", "\"inf\"", "\"NaN\"", "NaN"};
    mixed += text.substr(pos, at - pos) + spellings[k++ % 6];
    pos = at + 4;
  }
  ASSERT_GT(k, 100);
  json narrow = request;
  narrow["yaw_range_deg"] = json::array({5.0, 10.0});
  const std::vector<std::string> out = run({text, mixed, narrow.dump()});
  ASSERT_EQ(out.size(), 3u);
  const json a = json::parse(out[0]), b = json::parse(out[1]), c = json::parse(out[2]);
  ASSERT_GE(a["candidates"].size(), 1u) << out[0];
  ASSERT_GE(b["candidates"].size(), 1u) << out[1];
  EXPECT_DOUBLE_EQ(a["candidates"][0]["x"].get<double>(), b["candidates"][0]["x"].get<double>());
  EXPECT_DOUBLE_EQ(a["candidates"][0]["y"].get<double>(), b["candidates"][0]["y"].get<double>());
  EXPECT_EQ(a["dropped"], b["dropped"]);
  // A yaw range that excludes the true yaw (-1 deg) finds no NORTH wall.
  EXPECT_EQ(c["candidates"].size(), 0u) << out[2];
  EXPECT_NE(c["message"].get<std::string>().find("no (NORTH, WEST/EAST) pair"), std::string::npos);
}

TEST(EstimateCli, BadLinesAreAnsweredAndTheNextOneIsRead)
{
  const std::string good_height =
      R"({"op":"height","gravity_drum":[0,0,-1],"scan":{"lidar":"vertical","angle_min":-1.9,)"
      R"("angle_increment":0.01,"ranges":[)" +
      [] {
        // The vertical lidar 0.55 m above a flat floor: B at 1.00 m (lidar 0.45 m below B).
        std::string r;
        for (int i = 0; i < 70; ++i)
        {
          const double th = -1.9 + 0.01 * i;
          r += (i ? "," : "") + std::to_string(-0.55 / std::sin(th));
        }
        return r;
      }() + "]}}";
  const std::vector<std::string> lines = {
      "not json",
      "{\"op\":\"fly\"}",
      "{\"scans\":[]}",
      "[1,2]",
      "{\"op\":\"localize\",\"scans\":[],\"gravity_drum\":[0,0,-1]}",
      "{\"op\":\"localize\",\"scans\":[{\"lidar\":\"east\",\"angle_min\":0,\"angle_increment\":0.1,"
      "\"ranges\":[1]}],\"gravity_drum\":[0,0,-1]}",
      "{\"op\":\"localize\",\"scans\":[{\"lidar\":\"north\",\"angle_min\":0,\"angle_increment\":0,"
      "\"ranges\":[1]}],\"gravity_drum\":[0,0,-1]}",
      "{\"op\":\"localize\",\"scans\":[{\"lidar\":\"north\",\"angle_min\":0,\"angle_increment\":0.1,"
      "\"ranges\":[\"far\"]}],\"gravity_drum\":[0,0,-1]}",
      "{\"op\":\"height\",\"scan\":{\"lidar\":\"north\",\"angle_min\":0,\"angle_increment\":0.1,"
      "\"ranges\":[1]},\"gravity_drum\":[0,0,-1]}",
      "{\"op\":\"height\",\"scan\":{\"lidar\":\"vertical\",\"angle_min\":0,\"angle_increment\":0.1,"
      "\"ranges\":[1]},\"gravity_drum\":[0,0,0]}",
      "{\"op\":\"height\",\"scan\":{\"lidar\":\"vertical\",\"angle_min\":0,\"angle_increment\":0.1,"
      "\"ranges\":[1]},\"gravity_drum\":[1,0,0]}",
      "{\"op\":\"height\",\"scan\":{\"lidar\":\"vertical\",\"angle_min\":0,\"angle_increment\":0.1,"
      "\"ranges\":[1]},\"gravity_drum\":[0,0,-1],\"typo\":1}",
      std::string("{\"op\":\"height\",\"x\":\"\xff\xfe\"}"),
      good_height,
  };
  const std::vector<std::string> out = run(lines);
  ASSERT_EQ(out.size(), lines.size());
  for (std::size_t k = 0; k + 1 < lines.size(); ++k)
  {
    const json a = json::parse(out[k]);
    EXPECT_TRUE(a.contains("error")) << lines[k] << " -> " << out[k];
  }
  EXPECT_NE(out[1].find("unknown op"), std::string::npos) << out[1];
  EXPECT_NE(out[2].find("missing \\\"op\\\""), std::string::npos) << out[2];
  EXPECT_NE(out[5].find("scans[0].lidar"), std::string::npos) << out[5];
  EXPECT_NE(out[7].find("ranges[0]"), std::string::npos) << out[7];
  EXPECT_NE(out[9].find("gravity_drum"), std::string::npos) << out[9];
  EXPECT_NE(out[10].find("deg from the drum axis"), std::string::npos) << out[10];
  EXPECT_NE(out[11].find("typo"), std::string::npos) << out[11];
  const json h = json::parse(out.back());
  ASSERT_TRUE(h.contains("z")) << out.back();
  EXPECT_NEAR(h["z"].get<double>(), 1.0, 1e-5);
}

TEST(EstimateCli, BadConfigurationStopsWithItsName)
{
  const std::string bad = ::testing::TempDir() + "cdpr_bad_estimation.yaml";
  {
    std::ofstream out(bad);
    out << "wall_localizer:\n  yaw_range_deg: [10, -10]\n";
  }
  const std::string command =
      std::string(CDPR_ESTIMATE_CLI) + " --estimation " + bad + " < /dev/null 2>&1";
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buffer[4096];
  const std::size_t n = fread(buffer, 1, sizeof(buffer) - 1, pipe);
  buffer[n] = '\0';
  EXPECT_NE(pclose(pipe), 0);
  EXPECT_NE(std::string(buffer).find("wall_localizer.yaw_range_deg"), std::string::npos) << buffer;
}

TEST(EstimateCli, SlackNamesTheSaggingCableFromTheTautModelAngles)
{
  // gamma_t of the three taut cables at B from the core IK; the fourth cable sags: its
  // measured angle is 10 deg below what it would be taut.
  const core::KinematicsModel model =
      core::KinematicsModel::fromGeometry(core::loadGeometryFile(core::defaultGeometryPath()));
  const Eigen::Vector3d b(0.3, 0.4, 1.0);
  const core::IkResult ik = core::solveIk(model, b, 40.0);
  ASSERT_TRUE(ik.ok());
  std::array<double, 4> gamma{};
  std::array<bool, 4> have{};
  std::array<double, 4> tension{};
  for (int n = 0; n < ik.count; ++n)
  {
    for (int k = 0; k < 3; ++k)
    {
      // The model angle of a cable is that of the feasible triplet where it pulls hardest.
      const int i = ik.solutions[n].taut[k];
      if (!have[i] || ik.solutions[n].cables[k].tension_b_n > tension[i])
      {
        gamma[i] = ik.solutions[n].cables[k].gamma_sensor_rad;
        tension[i] = ik.solutions[n].cables[k].tension_b_n;
        have[i] = true;
      }
    }
  }
  ASSERT_TRUE(have[0] && have[1] && have[2] && have[3]);
  int sagging = 6;
  for (int k = 0; k < 3; ++k)
  {
    sagging -= ik.solutions[0].taut[k];
  }
  auto request = [&](const std::array<double, 4>& g)
  {
    return json{{"op", "slack"}, {"pose", {b.x(), b.y(), b.z()}}, {"mass", 40.0}, {"gamma_m", g}}
        .dump();
  };
  std::array<double, 4> measured = gamma;
  measured[sagging] -= 10.0 * M_PI / 180.0;
  const std::vector<std::string> out =
      run({request(measured), request(gamma),
           R"({"op":"slack","pose":[0,0],"mass":40,"gamma_m":[0,0,0,0]})"});
  ASSERT_EQ(out.size(), 3u);
  const json slack = json::parse(out[0]);
  ASSERT_TRUE(slack.contains("slack")) << out[0];
  EXPECT_EQ(slack["slack"].get<int>(), sagging);
  EXPECT_GT(slack["dL0"].get<double>(), 0.002);  // ~1 cm per 12 deg on a 2.5 m cable
  EXPECT_LT(slack["dL0"].get<double>(), 0.03);
  for (int i = 0; i < 4; ++i)
  {
    EXPECT_NEAR(slack["gamma_t"][i].get<double>(), gamma[i], 1e-6) << i;
  }
  EXPECT_EQ(json::parse(out[1])["slack"].get<int>(), -1);
  EXPECT_TRUE(json::parse(out[2]).contains("error")) << out[2];
}

TEST(EstimateCli, DeepNestingAndHugeValuesAreRefusedShortAndTheNextLineIsRead)
{
  // 60000 nested arrays where an array is expected: the error echoes the value; the JSON
  // library's dump (and copy) recurse once per level and overflowed the stack.
  const std::string deep = std::string(60000, '[') + std::string(60000, ']');
  const std::string good = R"({"op":"slack","pose":[0.3,0.4,1.0],"mass":40,"gamma_m":[0,0,0,0]})";
  const std::string huge(1000000, 'x');
  const std::vector<std::string> out =
      run({R"({"op":"slack","pose":)" + deep + R"(,"mass":40,"gamma_m":[0,0,0,0]})", good,
           R"({"op":"slack","pose":")" + huge + R"(","mass":40,"gamma_m":[0,0,0,0]})", good,
           "{\"op\":\"height\",\"scan\":" + deep + "}"});
  ASSERT_EQ(out.size(), 5u);
  EXPECT_NE(out[0].find("nested deeper than 64 levels"), std::string::npos) << out[0].substr(0, 300);
  EXPECT_TRUE(json::parse(out[1]).contains("slack")) << out[1];
  ASSERT_TRUE(json::parse(out[2]).contains("error"));
  EXPECT_NE(out[2].find("\\\"pose\\\""), std::string::npos) << out[2].substr(0, 300);
  EXPECT_LT(out[2].size(), 800u) << out[2].substr(0, 300);
  EXPECT_TRUE(json::parse(out[3]).contains("slack")) << out[3];
  EXPECT_NE(out[4].find("nested deeper"), std::string::npos) << out[4].substr(0, 300);
}

TEST(EstimateCli, ImpossibleInputsAreRefusedNamingTheLimit)
{
  auto slack = [](const std::string& pose, const std::string& mass, const std::string& gamma)
  {
    return R"({"op":"slack","pose":)" + pose + R"(,"mass":)" + mass + R"(,"gamma_m":)" + gamma +
           "}";
  };
  // A vertical scan reading 11.9 m on every ray: a floor 11.9 m below the lidar.
  std::string far_floor = R"({"op":"height","gravity_drum":[0,0,-1],"scan":{"lidar":"vertical",)"
                          R"("angle_min":-1.9,"angle_increment":0.01,"ranges":[)";
  for (int i = 0; i < 70; ++i)
  {
    far_floor += std::string(i ? "," : "") + "11.9";
  }
  far_floor += "]}}";
  const std::vector<std::string> lines = {
      slack("[0.3,0.4,1.0]", "1e9", "[0,0,0,0]"),
      slack("[0.3,0.4,1.0]", "5", "[0,0,0,0]"),
      slack("[0.3,0.4,1.0]", "40", "[0,1e6,0,0]"),
      slack("[0.3,0.4,2.5]", "40", "[0,0,0,0]"),
      slack("[0.3,9.0,1.0]", "40", "[0,0,0,0]"),
      far_floor,
      R"({"op":"slack","pose":[0.3,0.4,1.0],"mass":40,"mass":1e9,"gamma_m":[0,0,0,0]})",
      R"({"op":"slack","pose":[0.3,0.4,1.0],"mass":40,"gamma_m":[0,0,0,0],"op":"height"})",
      slack("[0.3,0.4,1.0]", "40", "[0,0.2,-0.3,null]"),
  };
  const std::vector<std::string> out = run(lines);
  ASSERT_EQ(out.size(), lines.size());
  std::vector<std::string> errors;
  for (std::size_t k = 0; k < out.size(); ++k)
  {
    const json a = json::parse(out[k]);
    errors.push_back(a.value("error", ""));
    if (k + 1 < out.size())
    {
      EXPECT_FALSE(errors[k].empty()) << lines[k].substr(0, 200) << " -> " << out[k];
    }
  }
  EXPECT_NE(errors[0].find("mass 1000000000 kg is outside platform.mass_range [10, 60] kg"),
            std::string::npos)
      << errors[0];
  EXPECT_NE(errors[1].find("platform.mass_range [10, 60] kg"), std::string::npos) << errors[1];
  EXPECT_NE(errors[2].find("\"gamma_m\"[1] = 1000000 rad is outside [-pi/2, pi/2]"),
            std::string::npos)
      << errors[2];
  EXPECT_NE(errors[3].find("B z = 2.5 m is above the workspace's z max 1.8 m"), std::string::npos)
      << errors[3];
  EXPECT_NE(errors[4].find("B y = 9 m is above the workspace's y max 2.2 m"), std::string::npos)
      << errors[4];
  EXPECT_NE(errors[5].find("is above the workspace's z max 1.8 m (workspace.z)"),
            std::string::npos)
      << errors[5];
  EXPECT_NE(errors[6].find("key \"mass\" given twice"), std::string::npos) << errors[6];
  EXPECT_NE(errors[7].find("key \"op\" given twice"), std::string::npos) << errors[7];
  // Inside every limit, with one sensor missing: an answer.
  EXPECT_TRUE(json::parse(out.back()).contains("slack")) << out.back();
}
