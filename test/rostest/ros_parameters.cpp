// rostest: the parameter helpers and the winch driver's parameter loading on a real
// parameter server. A parameter of the wrong type is an error, never a silent default.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/ros/parameters.h"
#include "cdpr_printer/ros/winch_conversions.h"

#include <gtest/gtest.h>
#include <ros/ros.h>

#include <cstdio>
#include <functional>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

namespace cros = cdpr_printer::ros_io;
using cdpr_printer::core::ConfigError;

namespace
{
std::string expectError(const std::function<void()>& f)
{
  try
  {
    f();
  }
  catch (const ConfigError& e)
  {
    return e.what();
  }
  ADD_FAILURE() << "no ConfigError";
  return "";
}

std::string shippedDriverConfig()
{
  return std::string(CDPR_CONFIG_DIR) + "/winch_driver.yaml";
}
}  // namespace

TEST(RosParameters, WrongTypesAreRefused)
{
  ros::NodeHandle nh("~types");
  nh.setParam("speed", std::string("fast"));
  nh.setParam("count", 3);
  nh.setParam("flag", std::string("yes"));
  nh.setParam("name", 7);
  nh.setParam("ratio", 0.25);
  EXPECT_DOUBLE_EQ(cros::doubleParam(nh, "count", 0.0, 0.0, 10.0), 3.0);
  EXPECT_DOUBLE_EQ(cros::doubleParam(nh, "ratio", 0.0, 0.0, 1.0), 0.25);
  EXPECT_DOUBLE_EQ(cros::doubleParam(nh, "unset", 0.5, 0.0, 1.0), 0.5);
  const std::string speed = expectError([&] { cros::doubleParam(nh, "speed", 1.0, 0.0, 10.0); });
  EXPECT_NE(speed.find("speed = \"fast\": must be a number, not a string"), std::string::npos)
      << speed;
  const std::string flag = expectError([&] { cros::boolParam(nh, "flag", false); });
  EXPECT_NE(flag.find("flag = \"yes\": must be true or false, not a string"), std::string::npos)
      << flag;
  const std::string name = expectError([&] { cros::stringParam(nh, "name", ""); });
  EXPECT_NE(name.find("name = 7: must be a string, not an integer"), std::string::npos) << name;
  const std::string range = expectError([&] { cros::doubleParam(nh, "count", 0.0, 0.0, 1.0); });
  EXPECT_NE(range.find("count = 3: must be in [0, 1]"), std::string::npos) << range;
}

TEST(RosParameters, WinchDriverRefusesAWrongTypedTimeScale)
{
  ros::NodeHandle nh("~driver_fast");
  nh.setParam("config", shippedDriverConfig());
  EXPECT_NO_THROW(cros::loadWinchDriverParameters(nh));
  nh.setParam("time_scale", std::string("fast"));
  const std::string e = expectError([&] { cros::loadWinchDriverParameters(nh); });
  EXPECT_NE(e.find("time_scale = \"fast\": must be a number"), std::string::npos) << e;
  nh.setParam("time_scale", 2);
  EXPECT_DOUBLE_EQ(cros::loadWinchDriverParameters(nh).time_scale, 2.0);
  nh.setParam("enable_on_start", std::string("true"));
  EXPECT_FALSE(expectError([&] { cros::loadWinchDriverParameters(nh); }).empty());
}

TEST(RosParameters, WinchDriverConfigWithAMisspeltKeyIsRefused)
{
  std::ifstream in(shippedDriverConfig());
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string from = "  sdo_retries:";
  ASSERT_NE(yaml.find(from), std::string::npos);
  yaml.replace(yaml.find(from), from.size(), "  sdo_retrys:");
  const std::string path = "/tmp/cdpr_rostest_parameters_" + std::to_string(::getpid()) + ".yaml";
  {
    std::ofstream out(path);
    out << yaml;
  }
  ros::NodeHandle nh("~driver_misspelt");
  nh.setParam("config", path);
  const std::string e = expectError([&] { cros::loadWinchDriverParameters(nh); });
  std::remove(path.c_str());
  EXPECT_NE(e.find("winch_driver.sdo_retrys"), std::string::npos) << e;
  EXPECT_NE(e.find("did you mean \"sdo_retries\""), std::string::npos) << e;
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "ros_parameters_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
