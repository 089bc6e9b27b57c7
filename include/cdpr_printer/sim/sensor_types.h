// Plain, ROS-free input and output types of the simulated drum sensors.
// The plant (sim::Plant) fills DrumKinematics every step; the sensors return
// the structs below, which the ROS layer converts to sensor_msgs one to one.
#ifndef CDPR_PRINTER_SIM_SENSOR_TYPES_H
#define CDPR_PRINTER_SIM_SENSOR_TYPES_H

#include "cdpr_printer/core/config.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

namespace cdpr_printer
{
namespace sim
{
/// Pose of the drum. Drum frame: origin B, z along the drum axis pointing up (towards B from
/// the valve), x/y as the lidar mounts of core::Geometry::platform are given.
/// p_world = b_world + drum_to_world * p_drum.
struct DrumPose
{
  Eigen::Vector3d b_world = Eigen::Vector3d::Zero();
  Eigen::Quaterniond drum_to_world = Eigen::Quaterniond::Identity();

  Eigen::Vector3d toWorld(const Eigen::Vector3d& p_drum) const
  {
    return b_world + drum_to_world * p_drum;
  }
};

/// Linear interpolation of B, slerp of the attitude; s in [0, 1].
DrumPose interpolatePose(const DrumPose& a, const DrumPose& b, double s);

/// State of one cable near B, from the plant's cable shape.
struct CableSensorState
{
  /// Unit tangent of the cable at the accelerometer (cable_sensor_distance from B), world
  /// frame, pointing from B towards the pulley.
  Eigen::Vector3d tangent_world = Eigen::Vector3d::UnitZ();
  double tension_n = 0.0;
  /// Free span length U..B (m), sets the natural frequencies.
  double free_length_m = 1.0;
  bool slack = false;
};

/// Everything the drum sensors need from the plant at one instant.
struct DrumKinematics
{
  double time_s = 0.0;
  DrumPose pose;
  Eigen::Vector3d b_velocity_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d b_acceleration_world = Eigen::Vector3d::Zero();
  /// Drum angular velocity and acceleration, expressed in the WORLD frame (rad/s, rad/s^2).
  Eigen::Vector3d angular_velocity_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_acceleration_world = Eigen::Vector3d::Zero();
  std::array<CableSensorState, core::kNumCables> cables;
};

/// One lidar revolution, laid out exactly like rplidar_ros's sensor_msgs/LaserScan:
/// angle_min = -pi, angle_max = +pi, angle_increment = 2 pi / (N - 1), ranges[i] measured at
/// angle_min + i * angle_increment (counter-clockwise about the lidar frame's z), +inf where
/// there is no return, range_min 0.15, range_max 12. time_increment = scan_time / (N - 1) > 0
/// as rplidar_ros publishes it, although the head turns clockwise so that index N-1 is
/// measured FIRST (at stamp_s) and index 0 last: time_offset_s[i] gives the true time of
/// every point relative to stamp_s (see reverse_time_order).
struct LaserScanData
{
  double stamp_s = 0.0;
  float angle_min = 0.0f;
  float angle_max = 0.0f;
  float angle_increment = 0.0f;
  float time_increment = 0.0f;
  float scan_time = 0.0f;
  float range_min = 0.0f;
  float range_max = 0.0f;
  bool reverse_time_order = true;
  std::vector<float> ranges;
  std::vector<float> intensities;
  std::vector<float> time_offset_s;
  /// Revolution counter (0 for the first complete scan).
  std::uint64_t sequence = 0;
};

/// Drum IMU sample (IMU frame, see ImuConfig::rotation_imu_to_drum).
struct ImuSample
{
  double stamp_s = 0.0;
  /// Specific force (m/s^2): +g along the IMU's up axis at rest.
  Eigen::Vector3d linear_acceleration = Eigen::Vector3d::Zero();
  /// Angular velocity (rad/s).
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  /// Fused orientation IMU -> world (BNO055-like), with its own noise.
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  double accel_sigma = 0.0;
  double gyro_sigma = 0.0;
  double orientation_sigma_rad = 0.0;
};

/// The 4 cable accelerometers at one instant. Sensor frame: x along the cable towards the
/// pulley, y horizontal (rotated by the mounting roll), z = x cross y.
struct CableAccelSample
{
  double stamp_s = 0.0;
  std::array<Eigen::Vector3d, core::kNumCables> specific_force;
  std::array<bool, core::kNumCables> valid;
};

struct EnvironmentSample
{
  double stamp_s = 0.0;
  double temperature_c = 20.0;
  double relative_humidity_percent = 50.0;
};

struct DistanceSample
{
  double stamp_s = 0.0;
  /// Range from the valve tip along -z of the drum (m), +inf when out of range.
  double range_m = 0.0;
  double min_range_m = 0.0;
  double max_range_m = 0.0;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_SENSOR_TYPES_H
