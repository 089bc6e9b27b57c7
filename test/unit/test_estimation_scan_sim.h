// Test helpers of the lidar estimators: scans of the reference room simulated by the
// machine simulator's lidar model (sim::LidarSim over sim::Room), with the truth known.
#ifndef CDPR_PRINTER_TEST_UNIT_TEST_ESTIMATION_SCAN_SIM_H
#define CDPR_PRINTER_TEST_UNIT_TEST_ESTIMATION_SCAN_SIM_H

#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/scan.h"
#include "cdpr_printer/sim/lidar_sim.h"
#include "cdpr_printer/sim/room.h"
#include "cdpr_printer/sim/sensors_config.h"

#include "test_support.h"

#include <Eigen/Geometry>

#include <functional>
#include <vector>

namespace cdpr_printer
{
namespace test
{
inline const estimation::LidarEstimationConfig& shippedEstimationConfig()
{
  static const estimation::LidarEstimationConfig config =
      estimation::loadLidarEstimationConfigFile(shippedConfig("estimation.yaml"));
  return config;
}

/// A drum pose from B, a yaw and a tilt (roll about world x, pitch about world y, rad).
inline sim::DrumPose drumPose(const Eigen::Vector3d& b, double yaw, double roll = 0.0,
                              double pitch = 0.0)
{
  sim::DrumPose p;
  p.b_world = b;
  p.drum_to_world = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()) *
                    Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ());
  return p;
}

/// What the IMU tells at rest: gravity (down) in the drum frame.
inline Eigen::Vector3d gravityDrum(const sim::DrumPose& pose)
{
  return pose.drum_to_world.conjugate() * Eigen::Vector3d(0.0, 0.0, -1.0);
}

/// The yaw of a drum pose as the estimators define it (horizontal projection of drum x).
inline double yawOf(const sim::DrumPose& pose)
{
  const Eigen::Vector3d x = pose.drum_to_world * Eigen::Vector3d::UnitX();
  return std::atan2(x.y(), x.x());
}

inline sim::LidarConfig noiseless(sim::LidarConfig c)
{
  c.range_sigma_abs_m = 0.0;
  c.range_sigma_rel = 0.0;
  c.range_quantum_m = 0.0;
  c.dropout_probability = 0.0;
  c.grazing_angle_deg = 90.0;
  return c;
}

inline sim::LidarConfig simLidar(estimation::LidarId id)
{
  const sim::SensorsConfig c = sim::defaultSensorsConfig(referenceGeometry());
  switch (id)
  {
    case estimation::LidarId::kNorth:
      return c.lidar_north;
    case estimation::LidarId::kSouth:
      return c.lidar_south;
    default:
      return c.lidar_vertical;
  }
}

inline estimation::LaserScan toScan(const sim::LaserScanData& d, estimation::LidarId id)
{
  estimation::LaserScan s;
  s.lidar = id;
  s.stamp_s = d.stamp_s;
  s.angle_min = d.angle_min;
  s.angle_increment = d.angle_increment;
  s.range_min = d.range_min;
  s.range_max = d.range_max;
  s.ranges = d.ranges;
  s.time_offset_s = d.time_offset_s;
  return s;
}

/// One revolution of a lidar starting at t0_s, each ray cast with pose_at(its time);
/// `rays` per revolution (0: the shipped lidar's 720).
inline estimation::LaserScan simulateScan(estimation::LidarId id, double t0_s,
                                          const std::function<sim::DrumPose(double)>& pose_at,
                                          const sim::Room& room, std::uint64_t seed,
                                          bool noisy = true, int rays = 0)
{
  sim::LidarConfig c = simLidar(id);
  if (!noisy)
  {
    c = noiseless(c);
  }
  if (rays > 0)
  {
    c.points_per_revolution = rays;
  }
  sim::LidarSim lidar(c, seed);
  sim::LaserScanData data;
  lidar.generateScan(t0_s, pose_at, room, &data);
  return toScan(data, id);
}

}  // namespace test
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TEST_UNIT_TEST_ESTIMATION_SCAN_SIM_H
