// parameter_recorder: puts the controller's parameters into the recording. rosbag records
// topics, not the parameter server, so this node publishes once, latched, on /cdpr/parameters
// (std_msgs/String, YAML): the controller's scalar parameters and the text of its trajectory
// file, so that a bag analysed elsewhere (analyze_bags) still knows the curve that was printed.
#include <ros/ros.h>
#include <std_msgs/String.h>
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <sstream>

#include "cdpr_printer/ros/parameters.h"

namespace
{
void emitScalar(YAML::Emitter& out, XmlRpc::XmlRpcValue& v)
{
  switch (v.getType())
  {
    case XmlRpc::XmlRpcValue::TypeBoolean:
      out << static_cast<bool>(v);
      break;
    case XmlRpc::XmlRpcValue::TypeInt:
      out << static_cast<int>(v);
      break;
    case XmlRpc::XmlRpcValue::TypeDouble:
      out << static_cast<double>(v);
      break;
    case XmlRpc::XmlRpcValue::TypeString:
      out << static_cast<std::string>(v);
      break;
    default:
      out << YAML::Null;  // lists and dictionaries: not the controller's parameters today
  }
}
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "parameter_recorder");
  ::ros::NodeHandle nh, pnh("~");
  const std::string controller = cdpr_printer::ros_io::stringParam(pnh, "controller", "/velocity_controller");
  std::vector<std::string> names;
  ::ros::param::getParamNames(names);

  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "controller" << YAML::Value << controller;
  std::string trajectory;
  out << YAML::Key << "parameters" << YAML::Value << YAML::BeginMap;
  for (const std::string& name : names)
  {
    if (name.rfind(controller + "/", 0) != 0)
    {
      continue;
    }
    XmlRpc::XmlRpcValue value;
    if (!nh.getParam(name, value))
    {
      continue;
    }
    const std::string key = name.substr(controller.size() + 1);
    out << YAML::Key << key << YAML::Value;
    emitScalar(out, value);
    if (key == "trajectory" && value.getType() == XmlRpc::XmlRpcValue::TypeString)
    {
      trajectory = static_cast<std::string>(value);
    }
  }
  out << YAML::EndMap;
  if (!trajectory.empty())
  {
    out << YAML::Key << "trajectory" << YAML::Value << trajectory;
    std::ifstream file(trajectory);
    std::stringstream text;
    text << file.rdbuf();
    if (file && !text.str().empty())
    {
      out << YAML::Key << "trajectory_file_text" << YAML::Value << YAML::Literal << text.str();
    }
    else
    {
      ROS_WARN("parameter_recorder: cannot read the trajectory file %s: only its name is recorded",
               trajectory.c_str());
    }
  }
  else
  {
    ROS_WARN("parameter_recorder: %s/trajectory is not set (the controller's default file)",
             controller.c_str());
  }
  out << YAML::EndMap;

  ::ros::Publisher pub = nh.advertise<std_msgs::String>("cdpr/parameters", 1, true);
  std_msgs::String msg;
  msg.data = out.c_str();
  pub.publish(msg);
  ROS_INFO("parameter_recorder: %zu bytes of %s's parameters on /cdpr/parameters", msg.data.size(),
           controller.c_str());
  ::ros::spin();
  return 0;
}
