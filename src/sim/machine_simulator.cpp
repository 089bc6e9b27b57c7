#include "cdpr_printer/sim/machine_simulator.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <set>
#include <stdexcept>

namespace cdpr_printer
{
namespace sim
{
namespace
{
constexpr double kInactive = std::numeric_limits<double>::quiet_NaN();
constexpr double kUntilCleared = std::numeric_limits<double>::infinity();

const char* const kFaultNames[kNumFaultKinds] = {
    "lidar_blackout", "nan_burst",     "imu_spike",      "cable_sensor_failure",
    "drive_fault",    "drive_silence", "heartbeat_loss", "light_barrier",
};

MachineConfig readMachineConfig(const core::YamlReader& root, const core::Geometry& geometry)
{
  const core::YamlReader r = root.child("machine");
  MachineConfig c;
  c.source = root.file();
  const Eigen::VectorXd ids = r.vector("node_ids", core::kNumCables);
  std::set<int> seen;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    // CANopen node IDs are 1..127.
    if (ids[i] != std::floor(ids[i]) || ids[i] < 1 || ids[i] > 127 ||
        !seen.insert(static_cast<int>(ids[i])).second)
    {
      r.fail("node_ids", "must be 4 distinct integers in [1, 127]");
    }
    c.node_ids[i] = static_cast<uint8_t>(ids[i]);
  }
  c.velocity_time_constant_s = r.inRange("velocity_time_constant", 1e-4, 1.0);
  const core::YamlReader start = r.child("start");
  c.start_pose_m = start.vector3("pose");
  if (!geometry.workspace.contains(c.start_pose_m))
  {
    start.fail("pose", "outside the workspace of the geometry file");
  }
  c.start_slack_cable = static_cast<int>(start.integer("slack_cable", 0, core::kNumCables - 1));
  c.start_slack_extra_m = start.inRange("slack_extra", 0.0, 1.0);
  c.step_s = r.inRange("step", 1e-4, 0.1);
  c.nan_burst_points = static_cast<int>(r.integer("nan_burst_points", 1, 100000));
  root.rejectUnknownKeys();
  return c;
}
}  // namespace

MachineConfig loadMachineConfigFile(const std::string& path, const core::Geometry& geometry)
{
  return readMachineConfig(core::YamlReader::fromFile(path), geometry);
}

MachineConfig loadMachineConfigString(const std::string& text, const std::string& source_name,
                                      const core::Geometry& geometry)
{
  return readMachineConfig(core::YamlReader::fromString(text, source_name), geometry);
}

std::string defaultMachineConfigPath()
{
  return core::configPath("sim/machine.yaml");
}

const char* toString(FaultKind kind)
{
  return kFaultNames[static_cast<int>(kind)];
}

bool parseFaultKind(const std::string& name, FaultKind* kind)
{
  for (int k = 0; k < kNumFaultKinds; ++k)
  {
    if (name == kFaultNames[k])
    {
      *kind = static_cast<FaultKind>(k);
      return true;
    }
  }
  return false;
}

namespace
{
SensorsConfig withPlantFlow(SensorsConfig sensors, const PlantConfig& plant)
{
  // The floor receives exactly what leaves the drum: one flow value, the plant's.
  sensors.deposition.max_flow_kg_per_s = plant.powder.flow_rate_kg_per_s;
  return sensors;
}

DriveModelParams driveParams(const core::Geometry& geometry, const MachineConfig& machine)
{
  DriveModelParams params = driveModelFromGeometry(geometry);
  params.velocity_time_constant_s = machine.velocity_time_constant_s;
  return params;
}
}  // namespace

MachineSimulator::MachineSimulator(const core::Geometry& geometry, const PlantConfig& plant_config,
                                   const SensorsConfig& sensors_config,
                                   const MachineConfig& machine_config)
  : geometry_(geometry)
  , machine_config_(machine_config)
  , plant_(geometry, plant_config)
  , sensors_(geometry, withPlantFlow(sensors_config, plant_config))
  , drives_(std::vector<uint8_t>(machine_config.node_ids.begin(), machine_config.node_ids.end()),
            driveParams(geometry, machine_config))
{
  for (auto& per_kind : fault_until_s_)
  {
    per_kind.fill(kInactive);
  }
}

void MachineSimulator::start(const can::FrameSink& sink)
{
  time_s_ = 0.0;
  drive_time_s_ = 0.0;
  drives_.powerOn(drive_time_s_, sink);
  CableArray motor_angles{};
  for (int i = 0; i < core::kNumCables; ++i)
  {
    motor_angles[i] = drives_.at(i).motorAngleRad();
  }
  const EquilibriumResult result =
      plant_.resetAtPose(machine_config_.start_pose_m, machine_config_.start_slack_cable,
                         machine_config_.start_slack_extra_m, motor_angles);
  if (result.status != EquilibriumStatus::kOk)
  {
    throw std::runtime_error(std::string("simulated plant cannot start at the configured pose: ") +
                             result.message);
  }
  plant_.fillDrumKinematics(&kinematics_);
}

void MachineSimulator::handleFrame(const can::Frame& frame, const can::FrameSink& sink)
{
  drives_.handleFrame(frame, drive_time_s_, sink);
}

MachineStepResult MachineSimulator::step(const can::FrameSink& sink)
{
  return stepPlant(advanceDrives(sink));
}

DriveSample MachineSimulator::advanceDrives(const can::FrameSink& sink)
{
  // Time as a multiple of the step, so that drive and plant clocks agree exactly.
  const long steps = std::lround(drive_time_s_ / machine_config_.step_s) + 1;
  drive_time_s_ = steps * machine_config_.step_s;
  drives_.advanceTo(drive_time_s_, sink);
  DriveSample sample;
  sample.time_s = drive_time_s_;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    sample.motor_angles_rad[i] = drives_.at(i).motorAngleRad();
  }
  return sample;
}

MachineStepResult MachineSimulator::stepPlant(const DriveSample& sample)
{
  MachineStepResult result;
  const double dt = sample.time_s - time_s_;
  const double powder_before = plant_.powderMass();
  result.plant = plant_.step(dt, sample.motor_angles_rad, valve_opening_);
  if (!result.plant.ok && !(dt > 0.0))
  {
    return result;  // a sample out of order: nothing advanced
  }
  const double released_kg = std::max(0.0, powder_before - plant_.powderMass());
  time_s_ = sample.time_s;

  expireFaults();
  plant_.fillDrumKinematics(&kinematics_);
  kinematics_.time_s = time_s_;
  result.sensors = sensors_.step(kinematics_, valve_opening_, dt, released_kg);
  deposited_kg_ += result.sensors.deposited_kg;
  light_barrier_ = result.sensors.light_barrier_interrupted;

  for (int id = 0; id < kNumLidars; ++id)
  {
    if (!result.sensors.scan[id])
    {
      continue;
    }
    LaserScanData& scan = scans_[id];
    scan = sensors_.scan(static_cast<LidarId>(id));
    const double until = fault_until_s_[static_cast<int>(FaultKind::kNanBurst)][id];
    if (!std::isnan(until) && !scan.ranges.empty())
    {
      // A burst of NaN samples at a pseudo-random place of the revolution, as a lidar with
      // a corrupted serial link delivers them.
      nan_burst_seed_ = nan_burst_seed_ * 6364136223846793005ULL + 1442695040888963407ULL;
      const std::size_t n = scan.ranges.size();
      const std::size_t first = static_cast<std::size_t>(nan_burst_seed_ >> 33) % n;
      for (int k = 0; k < machine_config_.nan_burst_points; ++k)
      {
        scan.ranges[(first + k) % n] = std::numeric_limits<float>::quiet_NaN();
      }
    }
  }
  return result;
}

void MachineSimulator::setValveOpening(double opening)
{
  valve_opening_ = std::isfinite(opening) ? std::min(1.0, std::max(0.0, opening)) : 0.0;
}

void MachineSimulator::applyTimedFault(FaultKind kind, int target, bool on)
{
  switch (kind)
  {
    case FaultKind::kLidarBlackout:
      sensors_.lidar(static_cast<LidarId>(target)).setBlackout(on);
      break;
    case FaultKind::kCableSensorFailure:
      sensors_.cableAccel().setFailed(target, on);
      break;
    case FaultKind::kLightBarrier:
      sensors_.room().forceLightBarrier(on);
      break;
    default:
      // NaN bursts are applied to each scan; drive faults time out inside the drives.
      break;
  }
}

void MachineSimulator::expireFaults()
{
  for (int k = 0; k < kNumFaultKinds; ++k)
  {
    for (int target = 0; target < kMaxTargets; ++target)
    {
      double& until = fault_until_s_[k][target];
      if (!std::isnan(until) && time_s_ >= until)
      {
        until = kInactive;
        applyTimedFault(static_cast<FaultKind>(k), target, false);
      }
    }
  }
}

FaultResult MachineSimulator::injectFault(const FaultRequest& request, const can::FrameSink& sink)
{
  FaultResult result;
  int first = 0;
  int count = 0;
  switch (request.kind)
  {
    case FaultKind::kLidarBlackout:
    case FaultKind::kNanBurst:
      count = kNumLidars;
      break;
    case FaultKind::kCableSensorFailure:
      count = core::kNumCables;
      break;
    case FaultKind::kDriveFault:
    case FaultKind::kDriveSilence:
    case FaultKind::kHeartbeatLoss:
      count = static_cast<int>(drives_.size());
      break;
    case FaultKind::kImuSpike:
    case FaultKind::kLightBarrier:
      count = 1;
      break;
  }
  int last = count - 1;
  const bool by_node = request.kind == FaultKind::kDriveFault ||
                       request.kind == FaultKind::kDriveSilence ||
                       request.kind == FaultKind::kHeartbeatLoss;
  if (request.target >= 0 && count > 1)
  {
    int index = request.target;
    if (by_node)
    {
      index = -1;
      for (int i = 0; i < count; ++i)
      {
        if (drives_.at(i).nodeId() == request.target)
        {
          index = i;
        }
      }
    }
    if (index < 0 || index >= count)
    {
      result.message =
          std::string(toString(request.kind)) + ": no target " + std::to_string(request.target);
      return result;
    }
    first = last = index;
  }
  const double until = request.duration_s > 0.0 ? time_s_ + request.duration_s : kUntilCleared;

  for (int target = first; target <= last; ++target)
  {
    switch (request.kind)
    {
      case FaultKind::kImuSpike:
        if (!request.clear)
        {
          // A shock on the drum: 5 g sideways for one sample.
          sensors_.imu().injectAccelSpike(Eigen::Vector3d(49.0, -20.0, 30.0));
        }
        break;
      case FaultKind::kDriveFault:
      case FaultKind::kDriveSilence:
      case FaultKind::kHeartbeatLoss:
      {
        SimulatedDrive& drive = drives_.at(target);
        if (request.clear)
        {
          drive.clearInjectedFault();
        }
        else
        {
          const InjectedFault fault =
              request.kind == FaultKind::kDriveFault
                  ? InjectedFault::kDriveFault
                  : (request.kind == FaultKind::kDriveSilence ? InjectedFault::kSilence
                                                              : InjectedFault::kHeartbeatLoss);
          drive.injectFault(fault, request.duration_s, drive_time_s_, sink);
        }
        break;
      }
      default:
      {
        double& slot = fault_until_s_[static_cast<int>(request.kind)][target];
        slot = request.clear ? kInactive : until;
        applyTimedFault(request.kind, target, !request.clear);
        break;
      }
    }
  }
  result.ok = true;
  result.message = std::string(request.clear ? "cleared " : "injected ") + toString(request.kind) +
                   (request.target >= 0 ? " on " + std::to_string(request.target) : " on all") +
                   (request.clear || request.duration_s <= 0.0
                        ? std::string()
                        : " for " + core::formatNumber(request.duration_s) + " s");
  return result;
}

}  // namespace sim
}  // namespace cdpr_printer
