#include "cdpr_printer/ros/parameters.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <XmlRpcValue.h>

#include <cmath>

namespace cdpr_printer
{
namespace ros_io
{
namespace
{
const char* typeName(const XmlRpc::XmlRpcValue& v)
{
  switch (v.getType())
  {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return "a bool";
    case XmlRpc::XmlRpcValue::TypeInt:
      return "an integer";
    case XmlRpc::XmlRpcValue::TypeDouble:
      return "a number";
    case XmlRpc::XmlRpcValue::TypeString:
      return "a string";
    case XmlRpc::XmlRpcValue::TypeArray:
      return "a list";
    case XmlRpc::XmlRpcValue::TypeStruct:
      return "a dictionary";
    default:
      return "of another type";
  }
}

// The value as the user wrote it, for messages.
std::string valueText(const XmlRpc::XmlRpcValue& v)
{
  XmlRpc::XmlRpcValue copy = v;
  switch (v.getType())
  {
    case XmlRpc::XmlRpcValue::TypeString:
      return "\"" + static_cast<std::string&>(copy) + "\"";
    case XmlRpc::XmlRpcValue::TypeBoolean:
      return static_cast<bool&>(copy) ? "true" : "false";
    case XmlRpc::XmlRpcValue::TypeInt:
      return std::to_string(static_cast<int&>(copy));
    case XmlRpc::XmlRpcValue::TypeDouble:
      return core::formatNumber(static_cast<double&>(copy));
    default:
      return "(" + std::string(typeName(v)) + ")";
  }
}

// The parameter if set; a parameter that exists but cannot be read is an error too.
bool lookUp(const ::ros::NodeHandle& nh, const std::string& name, XmlRpc::XmlRpcValue* value)
{
  if (!nh.hasParam(name))
  {
    return false;
  }
  if (!nh.getParam(name, *value))
  {
    throw core::ConfigError(nh.getNamespace(), name, "(unreadable)", "cannot be read");
  }
  return true;
}

[[noreturn]] void wrongType(const ::ros::NodeHandle& nh, const std::string& name,
                            const XmlRpc::XmlRpcValue& value, const char* expected)
{
  throw core::ConfigError(nh.getNamespace(), name, valueText(value),
                          std::string("must be ") + expected + ", not " + typeName(value));
}
}  // namespace

std::string stringParam(const ::ros::NodeHandle& nh, const std::string& name,
                        const std::string& default_value)
{
  XmlRpc::XmlRpcValue value;
  if (!lookUp(nh, name, &value))
  {
    return default_value;
  }
  if (value.getType() != XmlRpc::XmlRpcValue::TypeString)
  {
    wrongType(nh, name, value, "a string");
  }
  return static_cast<std::string&>(value);
}

double doubleParam(const ::ros::NodeHandle& nh, const std::string& name, double default_value,
                   double lo, double hi)
{
  double number = default_value;
  XmlRpc::XmlRpcValue value;
  if (lookUp(nh, name, &value))
  {
    if (value.getType() == XmlRpc::XmlRpcValue::TypeDouble)
    {
      number = static_cast<double&>(value);
    }
    else if (value.getType() == XmlRpc::XmlRpcValue::TypeInt)
    {
      number = static_cast<int&>(value);
    }
    else
    {
      wrongType(nh, name, value, "a number");
    }
  }
  if (!std::isfinite(number) || number < lo || number > hi)
  {
    throw core::ConfigError(
        nh.getNamespace(), name, core::formatNumber(number),
        "must be in [" + core::formatNumber(lo) + ", " + core::formatNumber(hi) + "]");
  }
  return number;
}

bool boolParam(const ::ros::NodeHandle& nh, const std::string& name, bool default_value)
{
  XmlRpc::XmlRpcValue value;
  if (!lookUp(nh, name, &value))
  {
    return default_value;
  }
  if (value.getType() != XmlRpc::XmlRpcValue::TypeBoolean)
  {
    wrongType(nh, name, value, "true or false");
  }
  return static_cast<bool&>(value);
}

core::Geometry loadGeometryParam(const ::ros::NodeHandle& nh)
{
  return core::loadGeometryFile(stringParam(nh, "geometry", core::defaultGeometryPath()));
}

}  // namespace ros_io
}  // namespace cdpr_printer
