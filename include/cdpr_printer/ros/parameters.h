// ROS parameters of the nodes, read and checked in one place. A bad value stops the node
// with the parameter's name, its value and why (core::ConfigError), like a bad file.
#ifndef CDPR_PRINTER_ROS_PARAMETERS_H
#define CDPR_PRINTER_ROS_PARAMETERS_H

#include "cdpr_printer/core/config.h"

#include <ros/node_handle.h>

#include <string>

namespace cdpr_printer
{
namespace ros_io
{
std::string stringParam(const ::ros::NodeHandle& nh, const std::string& name,
                        const std::string& default_value);
/// Finite and within [lo, hi], else ConfigError.
double doubleParam(const ::ros::NodeHandle& nh, const std::string& name, double default_value,
                   double lo, double hi);
bool boolParam(const ::ros::NodeHandle& nh, const std::string& name, bool default_value);
/// The machine geometry from the file named by ~geometry (default: the shipped reference).
core::Geometry loadGeometryParam(const ::ros::NodeHandle& nh);

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_PARAMETERS_H
