#include "cdpr_printer/ros/parameters.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <cmath>

namespace cdpr_printer
{
namespace ros_io
{
std::string stringParam(const ::ros::NodeHandle& nh, const std::string& name,
                        const std::string& default_value)
{
  std::string value;
  if (!nh.getParam(name, value))
  {
    if (nh.hasParam(name))
    {
      throw core::ConfigError(nh.getNamespace(), name, "(not a string)", "must be a string");
    }
    return default_value;
  }
  return value;
}

double doubleParam(const ::ros::NodeHandle& nh, const std::string& name, double default_value,
                   double lo, double hi)
{
  double value = default_value;
  if (nh.hasParam(name))
  {
    int as_int = 0;
    if (!nh.getParam(name, value))
    {
      if (!nh.getParam(name, as_int))
      {
        throw core::ConfigError(nh.getNamespace(), name, "(not a number)", "must be a number");
      }
      value = as_int;
    }
  }
  if (!std::isfinite(value) || value < lo || value > hi)
  {
    throw core::ConfigError(
        nh.getNamespace(), name, core::formatNumber(value),
        "must be in [" + core::formatNumber(lo) + ", " + core::formatNumber(hi) + "]");
  }
  return value;
}

bool boolParam(const ::ros::NodeHandle& nh, const std::string& name, bool default_value)
{
  bool value = default_value;
  if (nh.hasParam(name) && !nh.getParam(name, value))
  {
    throw core::ConfigError(nh.getNamespace(), name, "(not a bool)", "must be true or false");
  }
  return value;
}

core::Geometry loadGeometryParam(const ::ros::NodeHandle& nh)
{
  return core::loadGeometryFile(stringParam(nh, "geometry", core::defaultGeometryPath()));
}

}  // namespace ros_io
}  // namespace cdpr_printer
