// The command-line programs as a user runs them: bad bytes and bad requests are answered and
// the next line is read; every option value is checked, with the option, the value and why.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "program_run.h"

namespace
{
using cdpr_printer::test::ProgramRun;

// Runs a program of the devel bin directory with `args` (shell words) and `input` on stdin.
ProgramRun run(const std::string& program, const std::string& args, const std::string& input = "")
{
  return cdpr_printer::test::runCommand(std::string(CDPR_TOOL_BIN_DIR) + "/" + program + " " + args, input,
                          "cdpr_tools_cli");
}

std::vector<nlohmann::json> lines(const std::string& text)
{
  std::vector<nlohmann::json> out;
  std::stringstream in(text);
  std::string line;
  while (std::getline(in, line))
  {
    out.push_back(nlohmann::json::parse(line));
  }
  return out;
}

const char* kPlantRequest =
    "{\"op\":\"equilibrium\","
    "\"L0\":[4.665,4.6663,4.723,4.75],\"mass\":35,\"guess\":[0,0.25,1.2]}\n";
}  // namespace

TEST(ToolsCli, PlantAnswersInvalidUtf8AndGoesOn)
{
  const std::string input = std::string("{\"op\":\"equilibrium\",\"mass\":\"\xff\xfe\"}\n") +
                            "{\"op\":\"equil\xc3\"}\n" + "\xff\n" + kPlantRequest;
  const ProgramRun r = run("cdpr_plant", "", input);
  EXPECT_EQ(r.status, 0) << r.err;
  const std::vector<nlohmann::json> answers = lines(r.out);
  ASSERT_EQ(answers.size(), 4u) << r.out;
  for (int i = 0; i < 3; ++i)
  {
    EXPECT_TRUE(answers[i].contains("error")) << answers[i];
  }
  EXPECT_FALSE(answers[3].contains("error")) << answers[3];
}

TEST(ToolsCli, KinematicsAnswersInvalidUtf8AndGoesOn)
{
  const ProgramRun r = run("cdpr_kinematics", "",
                    std::string("{\"op\":\"\xff\"}\n") +
                        "{\"op\":\"ik\",\"pose\":[0,0.3,1.0],\"mass\":35}\n");
  EXPECT_EQ(r.status, 0) << r.err;
  const std::vector<nlohmann::json> answers = lines(r.out);
  ASSERT_EQ(answers.size(), 2u);
  EXPECT_TRUE(answers[0].contains("error"));
  EXPECT_TRUE(answers[1].contains("solutions"));
}

TEST(ToolsCli, PlantAndKinematicsNameTheLimit)
{
  const ProgramRun plant = run("cdpr_plant", "",
                        "{\"op\":\"equilibrium\",\"L0\":[1,1,1,1],\"mass\":35}\n"
                        "{\"op\":\"equilibrium\",\"L0\":[4.665,4.6663,4.723,4.75],\"mass\":1e6}\n"
                        "{\"op\":\"equilibrium\","
                        "\"L0\":[4.665,4.6663,4.723,4.75],\"mass\":\"heavy\"}\n"
                        "{\"L0\":[4.665,4.6663,4.723,4.75],\"mass\":35}\n");
  const std::vector<nlohmann::json> p = lines(plant.out);
  ASSERT_EQ(p.size(), 4u) << plant.out;
  EXPECT_NE(p[0].value("error", "").find("cable.max_tension"), std::string::npos) << p[0];
  EXPECT_NE(p[1].value("error", "").find("platform.mass_range"), std::string::npos) << p[1];
  EXPECT_NE(p[2].value("error", "").find("\"mass\" must be a number"), std::string::npos) << p[2];
  EXPECT_NE(p[3].value("error", "").find("missing \"op\""), std::string::npos) << p[3];
  const ProgramRun kin = run("cdpr_kinematics", "",
                      "{\"op\":\"ik\",\"pose\":[0,0.3,1.0],\"mass\":1e6}\n"
                      "{\"op\":\"ik\",\"pose\":[0,0.3,2.5],\"mass\":35}\n");
  const std::vector<nlohmann::json> k = lines(kin.out);
  ASSERT_EQ(k.size(), 2u);
  EXPECT_NE(k[0].value("error", "").find("platform.mass_range [10, 60]"), std::string::npos)
      << k[0];
  EXPECT_NE(k[1].value("error", "").find("z = 2.5 m is above the workspace's z max 1.8 m"),
            std::string::npos)
      << k[1];
}

TEST(ToolsCli, DriveSimRefusesBadValuesBeforeTouchingTheBus)
{
  struct Case
  {
    const char* args;
    const char* expected;
  };
  const Case cases[] = {
      {"--bus unix:///nonexistent/bus --nodes 1,1", "--nodes = 1,1: 1 is given twice"},
      {"--bus unix:///nonexistent/bus --nodes 1,200", "--nodes = 1,200"},
      {"--bus unix:///nonexistent/bus --nodes 1,", "--nodes = 1,"},
      {"--bus unix:///nonexistent/bus --heartbeat-ms abc", "--heartbeat-ms = abc"},
      {"--bus unix:///nonexistent/bus --heartbeat-ms -5", "--heartbeat-ms = -5"},
      {"--bus unix:///nonexistent/bus --heartbeat-ms 1.5", "--heartbeat-ms = 1.5"},
      {"--bus unix:///nonexistent/bus --time-constant nan", "--time-constant = nan"},
      {"--bus unix:///nonexistent/bus --time-constant -1", "--time-constant = -1"},
      {"--bus unix:///nonexistent/bus --heartbeat-ms", "heartbeat-ms"},
      {"--nodes 1,2", "--bus"},
      {"--bus unix:///nonexistent/bus --colour red", "colour"},
  };
  for (const Case& c : cases)
  {
    const ProgramRun r = run("cdpr_drive_sim", c.args);
    EXPECT_EQ(r.status, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find("usage: cdpr_drive_sim"), std::string::npos) << r.err;
  }
}

TEST(ToolsCli, HelpWorksAndRoslaunchArgumentsAreSkipped)
{
  for (const char* tool :
       {"cdpr_drive_sim", "cdpr_can_hub", "cdpr_can_latency", "cdpr_plant", "cdpr_kinematics"})
  {
    const ProgramRun r = run(tool, "--help __name:=x __log:=/tmp/x.log");
    EXPECT_EQ(r.status, 0) << tool << "\n" << r.err;
    EXPECT_NE(r.out.find(std::string("usage: ") + tool), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("--help"), std::string::npos);
  }
}

TEST(ToolsCli, HubAndLatencyRefuseBadValues)
{
  const ProgramRun drop = run("cdpr_can_hub", "--bus unix:///nonexistent/bus --drop-rate abc");
  EXPECT_EQ(drop.status, 2);
  EXPECT_NE(drop.err.find("--drop-rate = abc: must be a number in [0, 1]"), std::string::npos)
      << drop.err;
  const ProgramRun drop_suffix =
      run("cdpr_can_hub", "--bus unix:///nonexistent/bus --drop-rate 0.5x");
  EXPECT_EQ(drop_suffix.status, 2);
  const ProgramRun delay = run("cdpr_can_hub", "--bus unix:///nonexistent/bus --delay-ms -3");
  EXPECT_EQ(delay.status, 2);
  EXPECT_NE(delay.err.find("--delay-ms = -3"), std::string::npos) << delay.err;
  const ProgramRun seconds = run("cdpr_can_latency", "--seconds nan");
  EXPECT_EQ(seconds.status, 2);
  EXPECT_NE(seconds.err.find("--seconds = nan"), std::string::npos) << seconds.err;
  const ProgramRun fifo = run("cdpr_can_latency", "--fifo high");
  EXPECT_EQ(fifo.status, 2);
}

TEST(ToolsCli, DirectoryAsConfigNamesTheFile)
{
  for (const char* tool : {"cdpr_kinematics", "cdpr_plant"})
  {
    const ProgramRun r = run(tool, std::string("--config ") + CDPR_CONFIG_DIR, "");
    EXPECT_EQ(r.status, 1) << tool;
    EXPECT_NE(r.err.find(std::string(CDPR_CONFIG_DIR) + ": (file)"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("is a directory"), std::string::npos) << r.err;
  }
  const ProgramRun d =
      run("cdpr_drive_sim", std::string("--bus unix:///nonexistent/bus --config ") +
                                          CDPR_CONFIG_DIR);
  EXPECT_EQ(d.status, 1);
  EXPECT_NE(d.err.find("is a directory"), std::string::npos) << d.err;
}

TEST(ToolsCli, EveryJsonLinesToolRefusesDeepNestingAndKeysGivenTwice)
{
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string long_op(100000, 'q');
  const ProgramRun kin =
      run("cdpr_kinematics", "",
          "{\"op\":\"ik\",\"pose\":" + deep + ",\"mass\":35}\n" +
              "{\"op\":\"ik\",\"pose\":[0,0.3,1.0],\"mass\":35,\"mass\":1e6}\n" +
              "{\"op\":\"" + long_op + "\"}\n" +
              "{\"op\":\"ik\",\"pose\":[0,0.3,1.0],\"mass\":35}\n");
  EXPECT_EQ(kin.status, 0) << kin.err;
  const std::vector<nlohmann::json> k = lines(kin.out);
  ASSERT_EQ(k.size(), 4u);
  EXPECT_NE(k[0].value("error", "").find("nested deeper than 64 levels"), std::string::npos)
      << k[0].dump().substr(0, 300);
  EXPECT_NE(k[1].value("error", "").find("key \"mass\" given twice in one object"),
            std::string::npos)
      << k[1];
  EXPECT_LT(k[2].value("error", "").size(), 700u);
  EXPECT_TRUE(k[3].contains("solutions")) << k[3];
  const ProgramRun plant =
      run("cdpr_plant", "",
          "{\"op\":\"equilibrium\",\"L0\":" + deep + ",\"mass\":35}\n" +
              "{\"op\":\"equilibrium\",\"L0\":[4.665,4.6663,4.723,4.75],\"L0\":[1,1,1,1],"
              "\"mass\":35}\n" +
              kPlantRequest);
  EXPECT_EQ(plant.status, 0) << plant.err;
  const std::vector<nlohmann::json> p = lines(plant.out);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_NE(p[0].value("error", "").find("nested deeper"), std::string::npos);
  EXPECT_NE(p[1].value("error", "").find("key \"L0\" given twice"), std::string::npos) << p[1];
  EXPECT_FALSE(p[2].contains("error")) << p[2];
}
