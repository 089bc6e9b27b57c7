#include "cdpr_printer/sim/drum_sensors.h"

namespace cdpr_printer
{
namespace sim
{
DrumSensors::DrumSensors(const core::Geometry& geometry, const SensorsConfig& config)
  : config_(config)
  , valve_below_b_m_(geometry.platform.valve_below_b_m)
  , deposition_(config.deposition, geometry.workspace.min_m.head<2>(),
                geometry.workspace.max_m.head<2>())
  , room_(geometry, config.room, config.seed)
  , lidars_{LidarSim(config.lidar_north, deriveSeed(config.seed, 1)),
            LidarSim(config.lidar_south, deriveSeed(config.seed, 2)),
            LidarSim(config.lidar_vertical, deriveSeed(config.seed, 3))}
  , imu_(config.imu, geometry.gravity_m_per_s2, deriveSeed(config.seed, 4))
  , cable_accel_(config.cable_accel, geometry, deriveSeed(config.seed, 5))
  , distance_(config.distance, deriveSeed(config.seed, 6))
  , environment_(config.environment, deriveSeed(config.seed, 7))
{
  room_.attachHeightMap(&deposition_.map());
}

Eigen::Vector3d DrumSensors::valveTip(const DrumPose& pose) const
{
  return pose.toWorld(Eigen::Vector3d(0.0, 0.0, -valve_below_b_m_));
}

SensorStepResult DrumSensors::step(const DrumKinematics& kin, double valve_opening, double dt_s,
                                   double available_powder_kg)
{
  SensorStepResult r;
  room_.step(kin.time_s);
  r.light_barrier_interrupted = room_.lightBarrierInterrupted();
  const bool pose_ok = kin.pose.b_world.allFinite() && kin.pose.drum_to_world.coeffs().allFinite();
  if (pose_ok)
  {
    r.deposited_kg = deposition_.step(dt_s, valveTip(kin.pose), valve_opening, available_powder_kg);
    for (int k = 0; k < kNumLidars; ++k)
    {
      r.scan[k] = lidars_[k].advance(kin.time_s, kin.pose, room_);
    }
  }
  r.imu = imu_.step(kin, &imu_sample_);
  r.cable_accel = cable_accel_.step(kin, &cable_sample_);
  r.distance = distance_.step(kin, room_, &distance_sample_);
  r.environment = environment_.step(kin.time_s, &environment_sample_);
  return r;
}

}  // namespace sim
}  // namespace cdpr_printer
