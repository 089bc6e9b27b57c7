// rostest: the parameter helpers of src/ros (they need a parameter server). Each value type is
// read, absent parameters give their defaults, and every bad value throws a ConfigError that
// names the parameter, its value and the reason.
#include "cdpr_printer/ros/parameters.h"
#include "cdpr_printer/ros/winch_conversions.h"

#include <gtest/gtest.h>
#include <ros/ros.h>

#include <string>

namespace cdpr_printer
{
namespace ros_io
{
namespace
{
/// Runs `read` and returns the ConfigError it must throw.
template <typename F>
core::ConfigError expectConfigError(F read)
{
  try
  {
    read();
  }
  catch (const core::ConfigError& e)
  {
    return e;
  }
  ADD_FAILURE() << "no ConfigError";
  return core::ConfigError("", "", "", "");
}

TEST(RosParameters, DoublesFromDoublesAndInts)
{
  ::ros::NodeHandle pnh("~");
  EXPECT_DOUBLE_EQ(doubleParam(pnh, "as_double", 0.0, 0.0, 10.0), 2.5);
  EXPECT_DOUBLE_EQ(doubleParam(pnh, "as_int", 0.0, 0.0, 10.0), 3.0);
  EXPECT_DOUBLE_EQ(doubleParam(pnh, "absent", 7.0, 0.0, 10.0), 7.0);
}

TEST(RosParameters, BadDoublesNameTheParameterValueAndReason)
{
  ::ros::NodeHandle pnh("~");
  const core::ConfigError not_number =
      expectConfigError([&] { doubleParam(pnh, "not_a_number", 1.0, 0.0, 10.0); });
  EXPECT_EQ(not_number.key(), "not_a_number");
  EXPECT_NE(not_number.reason().find("number"), std::string::npos) << not_number.what();
  EXPECT_NE(not_number.file().find("ros_parameter_server"), std::string::npos) << not_number.what();

  const core::ConfigError too_large =
      expectConfigError([&] { doubleParam(pnh, "too_large", 1.0, 0.0, 10.0); });
  EXPECT_EQ(too_large.key(), "too_large");
  EXPECT_EQ(std::stod(too_large.value()), 100.0);
  EXPECT_NE(too_large.reason().find("must be in [0, "), std::string::npos) << too_large.what();

  // A default outside the range is a programming error reported the same way.
  const core::ConfigError bad_default =
      expectConfigError([&] { doubleParam(pnh, "absent", 20.0, 0.0, 10.0); });
  EXPECT_EQ(bad_default.key(), "absent");
}

TEST(RosParameters, StringsAndBools)
{
  ::ros::NodeHandle pnh("~");
  EXPECT_EQ(stringParam(pnh, "as_string", "x"), "hello");
  EXPECT_EQ(stringParam(pnh, "absent", "x"), "x");
  const core::ConfigError number =
      expectConfigError([&] { stringParam(pnh, "number_as_string", "x"); });
  EXPECT_EQ(number.key(), "number_as_string");
  EXPECT_NE(number.reason().find("string"), std::string::npos) << number.what();

  EXPECT_TRUE(boolParam(pnh, "as_bool", false));
  EXPECT_FALSE(boolParam(pnh, "absent", false));
  const core::ConfigError yes = expectConfigError([&] { boolParam(pnh, "string_as_bool", false); });
  EXPECT_EQ(yes.key(), "string_as_bool");
}

TEST(RosParameters, GeometryFromTheParameterOrTheShippedReference)
{
  ::ros::NodeHandle pnh("~");
  const core::Geometry shipped = loadGeometryParam(pnh);
  const core::Geometry reference =
      core::loadGeometryFile(std::string(CDPR_CONFIG_DIR) + "/geometry/reference.yaml");
  for (int i = 0; i < core::kNumCables; ++i)
  {
    EXPECT_EQ(shipped.cables[i].pulley_axis_point, reference.cables[i].pulley_axis_point);
  }
  ::ros::NodeHandle bad("~bad_geometry");
  const core::ConfigError missing = expectConfigError([&] { loadGeometryParam(bad); });
  EXPECT_NE(std::string(missing.what()).find("no_such_geometry.yaml"), std::string::npos)
      << missing.what();
}

TEST(RosParameters, WinchDriverParametersOverrideTheFile)
{
  ::ros::NodeHandle driver("~driver");
  const can::WinchDriverConfig c = loadWinchDriverParameters(driver);
  std::string bus;
  ASSERT_TRUE(driver.getParam("bus", bus));
  EXPECT_EQ(c.bus_url, bus);
  EXPECT_NE(c.source.find("bus parameter"), std::string::npos) << c.source;
  EXPECT_TRUE(c.enable_on_start);
  EXPECT_DOUBLE_EQ(c.time_scale, 5.0);

  ::ros::NodeHandle no_config("~driver_without_config");
  const core::ConfigError missing =
      expectConfigError([&] { loadWinchDriverParameters(no_config); });
  EXPECT_EQ(missing.key(), "~config");
  EXPECT_NE(missing.reason().find("required"), std::string::npos) << missing.what();
}
}  // namespace
}  // namespace ros_io
}  // namespace cdpr_printer

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ::ros::init(argc, argv, "ros_parameters_test");
  return RUN_ALL_TESTS();
}
