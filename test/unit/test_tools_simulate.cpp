// cdpr_simulate as a user runs it: --help, bad options and bad files refused with one line
// naming them (exit 2), a short run with its summary and a bag that rosbag reads with the
// recorded topics of the ROS graph.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "program_run.h"

namespace
{
using cdpr_printer::test::ProgramRun;

ProgramRun run(const std::string& command_line)
{
  return cdpr_printer::test::runCommand(command_line, "", "cdpr_simulate_test");
}

std::string simulate(const std::string& args)
{
  return std::string(CDPR_TOOL_BIN_DIR) + "/cdpr_simulate " + args;
}

const std::string kCircle = std::string(CDPR_TEST_DATA_DIR) + "/controller_circle.yaml";
}  // namespace

TEST(CdprSimulate, HelpListsTheAblations)
{
  const ProgramRun r = run(simulate("--help"));
  EXPECT_EQ(r.status, 0);
  for (const char* option : {"--trajectory", "--layers", "--seed", "--duration-s", "--bag",
                             "--constant-radius", "--no-slack-regulation", "--no-tilt-correction",
                             "--ideal-cables", "--light-barrier-rate", "--progress"})
  {
    EXPECT_NE(r.out.find(option), std::string::npos) << option;
  }
}

TEST(CdprSimulate, BadOptionsAndFilesAreRefused)
{
  ProgramRun r = run(simulate("--layers abc"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--layers"), std::string::npos) << r.err;
  r = run(simulate("--light-barrier-rate -3"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--light-barrier-rate"), std::string::npos) << r.err;
  r = run(simulate("--duration-s nan"));
  EXPECT_EQ(r.status, 2);
  r = run(simulate("--no-such-option"));
  EXPECT_EQ(r.status, 2);
  r = run(simulate("--trajectory /nonexistent/circle.yaml"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("/nonexistent/circle.yaml"), std::string::npos) << r.err;
  // The circle crosses itself nowhere: refused by the default check, with the reason.
  r = run(simulate("--trajectory " + kCircle));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("self-intersection"), std::string::npos) << r.err;
}

TEST(CdprSimulate, ShortRunPrintsTheSummaryAndWritesABag)
{
  const std::string bag = "/tmp/cdpr_simulate_test_" + std::to_string(::getpid()) + ".bag";
  const ProgramRun r = run(simulate("--trajectory " + kCircle +
                                    " --min-self-intersections 0 --layers 0 --duration-s 15 "
                                    "--seed 3 --no-progress --bag " + bag));
  EXPECT_EQ(r.status, 1) << r.err;  // not finished in 15 s
  for (const char* line : {"distance B-curve (truth)", "B estimate vs truth", "lidar fix vs truth",
                           "slack cable identified", "lockstep run", "memory (RSS)", "result",
                           "ablation                    none (the method)\n"})
  {
    EXPECT_NE(r.out.find(line), std::string::npos) << line << "\n" << r.out;
  }
  // The bag holds the recorded topics with the messages of the ROS graph.
  const std::string script =
      "import rosbag, sys\n"
      "b = rosbag.Bag(sys.argv[1])\n"
      "t = b.get_type_and_topic_info().topics\n"
      "for k in sorted(t): print(k, t[k].msg_type, t[k].message_count)\n";
  {
    std::ofstream py(bag + ".py");
    py << script;
  }
  const ProgramRun topics = run("/usr/bin/python3 " + bag + ".py " + bag);
  std::remove((bag + ".py").c_str());
  std::remove(bag.c_str());
  ASSERT_EQ(topics.status, 0) << topics.err;
  for (const char* topic :
       {"/cdpr/state cdpr_printer/CdprState", "/sim/truth cdpr_printer/SimTruth",
        "/winch/state cdpr_printer/WinchState", "/winch/command cdpr_printer/WinchCommand",
        "/cdpr/lidar_pose geometry_msgs/PoseWithCovarianceStamped",
        "/cdpr/slack cdpr_printer/SlackState", "/cdpr/controller_status cdpr_printer/ControllerStatus",
        "/drum/cable_accel cdpr_printer/CableAccelerations", "/drum/imu sensor_msgs/Imu",
        "/lidar_north/scan sensor_msgs/LaserScan", "/lidar_south/scan sensor_msgs/LaserScan",
        "/lidar_vertical/scan sensor_msgs/LaserScan", "/tf tf2_msgs/TFMessage"})
  {
    EXPECT_NE(topics.out.find(topic), std::string::npos) << topic << "\n" << topics.out;
  }
}

TEST(CdprSimulate, ABadOptionIsOneLine)
{
  for (const char* args : {"--no-such-option", "--layers abc", "--seed -1", "--duration-s"})
  {
    const ProgramRun r = run(simulate(args));
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << args << "\n" << r.err;
    EXPECT_EQ(r.err.rfind("cdpr_simulate: ", 0), 0u) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
}

TEST(CdprSimulate, TheLayersAskedForArePrintedAndTheHeaderSaysSo)
{
  // The circle's file says 1 layer: --layers 3 is 3 (the run ends at once: only the counts).
  ProgramRun r = run(simulate("--trajectory " + kCircle +
                              " --min-self-intersections 0 --layers 3 --duration-s 1e-9 --no-progress"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.out.find("\"circle (test)\", 3 layer(s) (the trajectory file has 1)"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("layers printed                      0 of 3"), std::string::npos) << r.out;
  // 0: the file's, and the header says just that.
  r = run(simulate("--trajectory " + kCircle +
                   " --min-self-intersections 0 --layers 0 --duration-s 1e-9 --no-progress"));
  EXPECT_NE(r.out.find("\"circle (test)\", 1 layer(s) on the simulated machine"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("layers printed                      0 of 1"), std::string::npos) << r.out;
}

TEST(CdprSimulate, ARunThatPrintedNothingSaysSoAndNamesTheGoalsItMissed)
{
  const ProgramRun r = run(simulate("--trajectory " + kCircle +
                                    " --min-self-intersections 0 --duration-s 1e-9 --no-progress "
                                    "--constant-radius --ideal-cables"));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(r.out.find("0.00 mm max at s = 0.00 m"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("distance B-curve (truth)    nothing printed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("speed along the curve       nothing printed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ablation                    constant-radius, ideal-cables\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("result                      FAIL (missed: tracking: nothing printed; "),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("layers printed 0 of 1)\n"), std::string::npos) << r.out;
}

namespace
{
nlohmann::json readJson(const std::string& path)
{
  std::ifstream in(path);
  nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  std::remove(path.c_str());
  return j;
}

const char* const kSummaryKeys[] = {
    "result", "finished", "machine_time_s", "wall_time_s", "layers_requested", "layers_printed",
    "tracking", "speed", "b_estimate", "fk", "stops", "light_barrier_crossings", "refills",
    "rss_mb", "layers"};
const char* const kLayerKeys[] = {
    "layer", "tracking_mean_mm", "tracking_max_mm", "b_estimate_mean_mm", "b_estimate_max_mm",
    "mean_error_mm", "clearance_error_rms_mm", "clearance_error_max_mm", "structure_rms_mm",
    "structure_peak_error_mm", "structure_coverage", "rss_mb"};
}  // namespace

/// The points of a PCD v0.7 file of float x y z (binary or ascii): empty when it is not one.
static std::vector<std::array<float, 3>> readPcd(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::string line, data;
  long points = -1;
  bool fields = false, types = false;
  while (std::getline(in, line))
  {
    fields = fields || line == "FIELDS x y z";
    types = types || line == "TYPE F F F";
    if (line.rfind("POINTS ", 0) == 0)
    {
      points = std::stol(line.substr(7));
    }
    if (line.rfind("DATA ", 0) == 0)
    {
      data = line.substr(5);
      break;
    }
  }
  std::vector<std::array<float, 3>> out;
  if (!fields || !types || points < 0)
  {
    return out;
  }
  out.resize(static_cast<std::size_t>(points));
  for (std::array<float, 3>& p : out)
  {
    if (data == "binary")
    {
      in.read(reinterpret_cast<char*>(p.data()), sizeof(float) * 3);
    }
    else
    {
      in >> p[0] >> p[1] >> p[2];
    }
  }
  if (!in)
  {
    out.clear();
  }
  return out;
}

TEST(CdprSimulate, TheJsonSummaryOfAFinishedLayer)
{
  // One layer of the circle (3.8 m, ~160 s of machine time): finished, every key, the layer
  // with its clearance and its structure against the powder; the structure model's height
  // map and the powder as PCD files.
  const std::string path = "/tmp/cdpr_simulate_test_" + std::to_string(::getpid()) + ".json";
  const std::string pcd_dir = "/tmp/cdpr_simulate_test_pcd_" + std::to_string(::getpid());
  const ProgramRun r = run(simulate("--trajectory " + kCircle +
                                    " --min-self-intersections 0 --seed 3 --no-progress "
                                    "--pcd-dir " + pcd_dir + " --json-summary " + path));
  const nlohmann::json j = readJson(path);
  ASSERT_TRUE(j.is_object()) << r.err;
  for (const char* key : kSummaryKeys)
  {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["finished"], true);
  EXPECT_EQ(j["result"], r.status == 0 ? "PASS" : "FAIL") << r.out;
  EXPECT_EQ(j["layers_requested"], 1);
  EXPECT_EQ(j["layers_printed"], 1);
  EXPECT_GT(j["machine_time_s"].get<double>(), 126.0);  // the layer alone: 3.77 m at 3 cm/s
  for (const char* key : {"mean_mm", "std_mm", "max_mm"})
  {
    EXPECT_TRUE(j["tracking"][key].is_number()) << key;
  }
  EXPECT_LT(j["tracking"]["max_mm"].get<double>(), 20.0);
  EXPECT_NEAR(j["speed"]["mean_cm_s"].get<double>(), 3.0, 0.1);
  EXPECT_TRUE(j["speed"]["error_percent"].is_number());
  EXPECT_LT(j["b_estimate"]["max_mm"].get<double>(), 15.0);
  EXPECT_GT(j["fk"]["certified_fraction"].get<double>(), 0.9);
  EXPECT_GT(j["fk"]["p999_us"].get<double>(), 0.0);
  EXPECT_LE(j["fk"]["p999_us"].get<double>(), j["fk"]["max_us"].get<double>());
  // The FK on the thread's CPU clock: measured, and never more than its wall time.
  EXPECT_GT(j["fk"]["cpu_mean_us"].get<double>(), 0.0);
  EXPECT_LE(j["fk"]["cpu_mean_us"].get<double>(), j["fk"]["mean_us"].get<double>() * 1.01 + 1.0);
  EXPECT_TRUE(j["stops"].is_object());
  EXPECT_EQ(j["light_barrier_crossings"], 0);
  EXPECT_GT(j["rss_mb"]["peak"].get<double>(), 10.0);
  ASSERT_EQ(j["layers"].size(), 1u);
  const nlohmann::json& layer = j["layers"][0];
  for (const char* key : kLayerKeys)
  {
    EXPECT_TRUE(layer.contains(key)) << key;
  }
  EXPECT_EQ(layer["layer"], 1);
  EXPECT_EQ(layer["mean_error_mm"].size(), 3u);
  EXPECT_TRUE(layer["clearance_error_rms_mm"].is_number()) << layer.dump();
  // The layer ended: its structure was measured (the powder covers the ridge's cells).
  EXPECT_GT(layer["structure_cells"].get<long>(), 100) << layer.dump();
  EXPECT_GE(layer["structure_coverage"].get<double>(), 0.1) << layer.dump();  // the circle: seen on one side
  EXPECT_LE(layer["structure_coverage"].get<double>(), 1.0);
  EXPECT_LT(layer["structure_rms_mm"].get<double>(), 10.0) << layer.dump();
  // layer_001.pcd: one point per cell of at most 2 cm, z >= 0 (the floor at 0), the ridge
  // in it; truth_001.pcd: the powder's cells over 1 mm, as many as the summary counts.
  const auto model = readPcd(pcd_dir + "/layer_001.pcd");
  const auto truth = readPcd(pcd_dir + "/truth_001.pcd");
  ASSERT_GT(model.size(), 100u);
  ASSERT_EQ(static_cast<long>(truth.size()), layer["structure_cells"].get<long>());
  float model_top = 0.0f, truth_top = 0.0f;
  for (const auto& p : model)
  {
    EXPECT_GE(p[2], 0.0f);
    model_top = std::max(model_top, p[2]);
  }
  for (const auto& p : truth)
  {
    EXPECT_GT(p[2], 0.001f);
    truth_top = std::max(truth_top, p[2]);
  }
  for (std::size_t k = 1; k < model.size(); ++k)
  {
    const float dx = std::abs(model[k][0] - model[0][0]), dy = std::abs(model[k][1] - model[0][1]);
    const float cell = 0.02f;
    EXPECT_NEAR(dx / cell, std::round(dx / cell), 1e-2) << "not on the 2 cm grid";
    EXPECT_NEAR(dy / cell, std::round(dy / cell), 1e-2) << "not on the 2 cm grid";
    if (HasFailure())
    {
      break;
    }
  }
  EXPECT_NEAR(model_top, truth_top, 0.01);
  EXPECT_EQ(std::system(("rm -rf " + pcd_dir).c_str()), 0);
}

TEST(CdprSimulate, TheJsonSummaryIsWrittenWhenTheRunIsStoppedOrFails)
{
  const std::string path = "/tmp/cdpr_simulate_test_" + std::to_string(::getpid()) + ".json";
  // SIGTERM in the middle of a long run: the summary says so, the run did not finish. The
  // light barrier crossed about once a second: its stops are counted by their reason.
  ProgramRun r = run("timeout -s TERM 4 " +
                     simulate("--trajectory " + kCircle +
                              " --min-self-intersections 0 --layers 50 --no-progress "
                              "--light-barrier-rate 3600 --json-summary " + path));
  EXPECT_EQ(r.status, 124) << r.err;  // timeout's status: the program ended on the signal
  nlohmann::json j = readJson(path);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["stopped_by"], "SIGTERM");
  EXPECT_EQ(j["finished"], false);
  EXPECT_EQ(j["result"], "FAIL");
  EXPECT_EQ(j["layers_requested"], 50);
  EXPECT_GT(j["machine_time_s"].get<double>(), 1.0);
  EXPECT_GE(j["light_barrier_crossings"].get<long>(), 1);
  EXPECT_GE(j["stops"].value("light barrier", 0), 1) << j["stops"].dump();
  EXPECT_NE(r.out.find("run stopped by              SIGTERM"), std::string::npos) << r.out;
  // A file that cannot be loaded: exit 2, the summary names the error.
  r = run(simulate("--trajectory /nonexistent/circle.yaml --json-summary " + path));
  EXPECT_EQ(r.status, 2);
  j = readJson(path);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["result"], "FAIL");
  EXPECT_TRUE(j["machine_time_s"].is_null());
  EXPECT_NE(j["error"].get<std::string>().find("/nonexistent/circle.yaml"), std::string::npos);
}
