// All simulated drum sensors, the room and the deposition, stepped together by
// the simulation loop (100 Hz): one call per step, no allocation, no wall time.
#ifndef CDPR_PRINTER_SIM_DRUM_SENSORS_H
#define CDPR_PRINTER_SIM_DRUM_SENSORS_H

#include "cdpr_printer/sim/sensors_config.h"

#include <array>
#include <limits>

namespace cdpr_printer
{
namespace sim
{
enum LidarId : int
{
  kLidarNorth = 0,
  kLidarSouth = 1,
  kLidarVertical = 2,
  kNumLidars = 3,
};

/// What became available during one step.
struct SensorStepResult
{
  std::array<bool, kNumLidars> scan = {false, false, false};
  bool imu = false;
  bool cable_accel = false;
  bool distance = false;
  bool environment = false;
  bool light_barrier_interrupted = false;
  /// Powder that left the valve during the step (kg).
  double deposited_kg = 0.0;
};

class DrumSensors
{
public:
  DrumSensors(const core::Geometry& geometry, const SensorsConfig& config);
  DrumSensors(const DrumSensors&) = delete;
  DrumSensors& operator=(const DrumSensors&) = delete;

  /// One simulation step ending at kin.time_s (dt_s long): people move, the valve lays
  /// powder (opening 0..1, at most available_powder_kg), lidars cast the slices of their
  /// revolutions falling in the step (pose interpolated from the previous step), the other
  /// sensors sample at their rates.
  SensorStepResult step(const DrumKinematics& kin, double valve_opening, double dt_s,
                        double available_powder_kg = std::numeric_limits<double>::infinity());

  /// Valve tip in the world (where the powder falls from).
  Eigen::Vector3d valveTip(const DrumPose& pose) const;

  const LaserScanData& scan(LidarId id) const { return lidars_[id].latestScan(); }
  const ImuSample& imuSample() const { return imu_sample_; }
  const CableAccelSample& cableAccelSample() const { return cable_sample_; }
  const DistanceSample& distanceSample() const { return distance_sample_; }
  const EnvironmentSample& environmentSample() const { return environment_sample_; }

  Room& room() { return room_; }
  Deposition& deposition() { return deposition_; }
  const Deposition& deposition() const { return deposition_; }
  LidarSim& lidar(LidarId id) { return lidars_[id]; }
  ImuSim& imu() { return imu_; }
  CableAccelSim& cableAccel() { return cable_accel_; }
  DistanceSensorSim& distance() { return distance_; }

private:
  SensorsConfig config_;
  double valve_below_b_m_;
  Deposition deposition_;
  Room room_;
  std::array<LidarSim, kNumLidars> lidars_;
  ImuSim imu_;
  CableAccelSim cable_accel_;
  DistanceSensorSim distance_;
  EnvironmentSim environment_;
  ImuSample imu_sample_;
  CableAccelSample cable_sample_;
  DistanceSample distance_sample_;
  EnvironmentSample environment_sample_;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_DRUM_SENSORS_H
