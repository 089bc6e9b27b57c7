// cdpr_simulate as a user runs it: --help, bad options and bad files refused with one line
// naming them (exit 2), a short run with its summary and a bag that rosbag reads with the
// recorded topics of the ROS graph.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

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
                           "slack cable identified", "lockstep run", "memory (RSS)", "result"})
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
