// Simulated sensor structs (sim/sensor_types.h) -> ROS messages, in one place.
#ifndef CDPR_PRINTER_ROS_SIM_CONVERSIONS_H
#define CDPR_PRINTER_ROS_SIM_CONVERSIONS_H

#include "cdpr_printer/sim/deposition.h"
#include "cdpr_printer/sim/machine_simulator.h"
#include "cdpr_printer/sim/sensor_types.h"

#include <cdpr_printer/CableAccelerations.h>
#include <cdpr_printer/SimTruth.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/Range.h>
#include <sensor_msgs/RelativeHumidity.h>
#include <sensor_msgs/Temperature.h>

#include <string>

namespace cdpr_printer
{
namespace ros_io
{
/// Laid out as rplidar_ros publishes it (the struct already is); stamp = first point.
void toMsg(const sim::LaserScanData& scan, const std::string& frame_id,
           sensor_msgs::LaserScan* msg);
void toMsg(const sim::ImuSample& sample, const std::string& frame_id, sensor_msgs::Imu* msg);
void toMsg(const sim::CableAccelSample& sample, const std::string& frame_id,
           cdpr_printer::CableAccelerations* msg);
void toMsg(const sim::DistanceSample& sample, const std::string& frame_id, sensor_msgs::Range* msg);
void toMsg(const sim::EnvironmentSample& sample, const std::string& frame_id,
           sensor_msgs::Temperature* temperature, sensor_msgs::RelativeHumidity* humidity);

/// Ground truth of the simulated machine at its current time.
void toTruthMsg(const sim::MachineSimulator& machine, const std::string& frame_id,
                cdpr_printer::SimTruth* msg);
/// Floor height map as a cloud: one point (x, y, height) per cell higher than min_height_m.
void toPointCloud(const sim::HeightMap& map, double min_height_m, double stamp_s,
                  const std::string& frame_id, sensor_msgs::PointCloud2* msg);

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_SIM_CONVERSIONS_H
