// The whole simulated machine, stepped by its user: four CiA 402 drives (sim::DriveSimulator)
// whose motor angles turn the winches of the plant (sim::Plant), the drum sensors, room and
// deposition (sim::DrumSensors), and fault injection. ROS-free and free of wall time: the
// winch_sim node steps it against /clock, a headless closed-loop tool steps it in-process.
#ifndef CDPR_PRINTER_SIM_MACHINE_SIMULATOR_H
#define CDPR_PRINTER_SIM_MACHINE_SIMULATOR_H

#include "cdpr_printer/sim/drive_simulator.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/drum_sensors.h"
#include "cdpr_printer/sim/plant.h"
#include "cdpr_printer/sim/plant_config.h"
#include "cdpr_printer/sim/sensors_config.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>

namespace cdpr_printer
{
namespace sim
{
/// Start of the simulation and the drives on the bus (config/sim/machine.yaml).
struct MachineConfig
{
  /// CANopen node IDs of the winch drives, cable order.
  std::array<uint8_t, core::kNumCables> node_ids = {1, 2, 3, 4};
  /// First-order motor velocity loop of the simulated drives (s).
  double velocity_time_constant_s = 0.02;
  /// Initial pose of B, the cable left slack and its extra length over the chord (m).
  Eigen::Vector3d start_pose_m = Eigen::Vector3d(0.0, 0.3, 1.0);
  int start_slack_cable = 3;
  double start_slack_extra_m = 0.02;
  /// Simulation step (s): the plant and sensors advance by this much per step.
  double step_s = 0.01;
  /// Samples replaced by NaN in one lidar revolution during a NaN burst.
  int nan_burst_points = 40;
  std::string source;
};

MachineConfig loadMachineConfigFile(const std::string& path, const core::Geometry& geometry);
MachineConfig loadMachineConfigString(const std::string& text, const std::string& source_name,
                                      const core::Geometry& geometry);
/// config/sim/machine.yaml (the CDPR_PRINTER_CONFIG_DIR environment variable wins).
std::string defaultMachineConfigPath();

enum class FaultKind : uint8_t
{
  kLidarBlackout,
  kNanBurst,
  kImuSpike,
  kCableSensorFailure,
  kDriveFault,
  kDriveSilence,
  kHeartbeatLoss,
  kLightBarrier,
};
constexpr int kNumFaultKinds = 8;
const char* toString(FaultKind kind);
/// "lidar_blackout", "nan_burst", ... (the names of srv/InjectFault.srv).
bool parseFaultKind(const std::string& name, FaultKind* kind);

struct FaultRequest
{
  FaultKind kind = FaultKind::kLidarBlackout;
  /// Lidar (0 north, 1 south, 2 vertical), cable index, or drive node ID; -1: all.
  int target = -1;
  /// <= 0: until cleared (an IMU spike is a single sample; a drive fault lasts until the
  /// master resets it).
  double duration_s = 0.0;
  bool clear = false;
};

struct FaultResult
{
  bool ok = false;
  std::string message;
};

/// The drives' motor angles at one step time (what the plant turns its winches with).
struct DriveSample
{
  double time_s = 0.0;
  CableArray motor_angles_rad{};
};

struct MachineStepResult
{
  PlantStepStatus plant;
  SensorStepResult sensors;
};

class MachineSimulator
{
public:
  MachineSimulator(const core::Geometry& geometry, const PlantConfig& plant_config,
                   const SensorsConfig& sensors_config, const MachineConfig& machine_config);
  MachineSimulator(const MachineSimulator&) = delete;
  MachineSimulator& operator=(const MachineSimulator&) = delete;

  /// Powers the drives on (boot-up frames to `sink`) and puts B at the configured start.
  /// Throws std::runtime_error when the plant cannot hold that pose.
  void start(const can::FrameSink& sink);

  /// A frame from the bus, handled at the drives' current time.
  void handleFrame(const can::Frame& frame, const can::FrameSink& sink);

  /// Advances everything by config.step_s: step() = stepPlant(advanceDrives()). The two
  /// halves touch disjoint state, so a bus thread may run the drives (answering every SYNC
  /// at once, timers on time) while another thread steps the plant and sensors from the
  /// samples, in order.
  MachineStepResult step(const can::FrameSink& sink);
  /// Drives only: their clock advances by one step; returns their motor angles then.
  DriveSample advanceDrives(const can::FrameSink& sink);
  /// Plant and sensors only, to the sample's time (one step after the previous sample).
  MachineStepResult stepPlant(const DriveSample& sample);

  FaultResult injectFault(const FaultRequest& request, const can::FrameSink& sink);

  void setValveOpening(double opening);
  void refill() { plant_.refill(); }

  /// Time of the plant and sensors (what is published); the drives may be ahead.
  double time() const { return time_s_; }
  double driveTime() const { return drive_time_s_; }
  const Plant& plant() const { return plant_; }
  Plant& plant() { return plant_; }
  const DrumSensors& sensors() const { return sensors_; }
  DrumSensors& sensors() { return sensors_; }
  DriveSimulator& drives() { return drives_; }
  const MachineConfig& config() const { return machine_config_; }
  /// Latest scan of a lidar with the faults applied (NaN bursts).
  const LaserScanData& scan(LidarId id) const { return scans_[id]; }
  double depositedMass() const { return deposited_kg_; }
  bool lightBarrierInterrupted() const { return light_barrier_; }

private:
  void expireFaults();
  void applyTimedFault(FaultKind kind, int target, bool on);

  core::Geometry geometry_;
  MachineConfig machine_config_;
  Plant plant_;
  DrumSensors sensors_;
  DriveSimulator drives_;
  std::array<LaserScanData, kNumLidars> scans_;
  DrumKinematics kinematics_;
  double time_s_ = 0.0;
  double drive_time_s_ = 0.0;
  double valve_opening_ = 0.0;
  double deposited_kg_ = 0.0;
  bool light_barrier_ = false;
  std::uint64_t nan_burst_seed_ = 1;

  // Timed faults: end time per kind and target (+inf: until cleared; NaN: inactive).
  static constexpr int kMaxTargets = 8;
  std::array<std::array<double, kMaxTargets>, kNumFaultKinds> fault_until_s_;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_MACHINE_SIMULATOR_H
