#include "cdpr_printer/closed_loop/closed_loop.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <cstdio>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>

#include <Eigen/Geometry>

#include "cdpr_printer/can/winch_driver_config.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/sim/plant_config.h"
#include "cdpr_printer/sim/sensors_config.h"

namespace cdpr_printer
{
namespace closed_loop
{
namespace est = estimation;

/// One thread that runs a job while the caller does something else; run() then wait().
class ClosedLoop::Worker
{
public:
  Worker() : thread_([this] { loop(); }) {}
  ~Worker()
  {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  void run(std::function<void()> job)
  {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = std::move(job);
      busy_ = true;
    }
    cv_.notify_all();
  }
  void wait()
  {
    std::unique_lock<std::mutex> lock(mutex_);
    cv_.wait(lock, [this] { return !busy_; });
    if (error_)
    {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

private:
  void loop()
  {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true)
    {
      cv_.wait(lock, [this] { return busy_ || quit_; });
      if (quit_)
      {
        return;
      }
      std::function<void()> job = std::move(job_);
      lock.unlock();
      try
      {
        job();
      }
      catch (...)
      {
        lock.lock();
        error_ = std::current_exception();
        lock.unlock();
      }
      lock.lock();
      busy_ = false;
      cv_.notify_all();
    }
  }
  std::mutex mutex_;
  std::condition_variable cv_;
  std::function<void()> job_;
  bool busy_ = false, quit_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

namespace
{
constexpr const char* kOptions = "cdpr_simulate options";

std::string orDefault(const std::string& path, const std::string& fallback)
{
  return path.empty() ? fallback : path;
}

void require(bool ok, const std::string& key, double value, const std::string& why)
{
  if (!ok)
  {
    throw core::ConfigError(kOptions, key, core::formatNumber(value), why);
  }
}

control::TrajectoryChecks checks(const ClosedLoopOptions& o)
{
  control::TrajectoryChecks c;
  c.min_self_intersections = o.min_self_intersections;
  return c;
}
}  // namespace

void validateOptions(const ClosedLoopOptions& o)
{
  require(o.layers >= 0 && o.layers <= 100000, "layers", o.layers, "must be in [0, 100000]");
  require(std::isfinite(o.duration_s) && o.duration_s >= 0.0, "duration_s", o.duration_s,
          "must be >= 0 (0: until the print has finished)");
  require(std::isfinite(o.max_duration_s) && o.max_duration_s >= 0.0, "max_duration_s",
          o.max_duration_s, "must be >= 0");
  require(o.min_self_intersections >= 0, "min_self_intersections", o.min_self_intersections,
          "must be >= 0");
  require(std::isfinite(o.light_barrier_rate_per_hour) && o.light_barrier_rate_per_hour >= 0.0 &&
              o.light_barrier_rate_per_hour <= 3600.0,
          "light_barrier_rate_per_hour", o.light_barrier_rate_per_hour, "must be in [0, 3600]");
  require(std::isfinite(o.measured_error_x_m) && std::abs(o.measured_error_x_m) <= 0.5,
          "measured_error_x_m", o.measured_error_x_m, "must be within 0.5 m");
  require(std::isfinite(o.measured_error_y_m) && std::abs(o.measured_error_y_m) <= 0.5,
          "measured_error_y_m", o.measured_error_y_m, "must be within 0.5 m");
  require(std::isfinite(o.time_offset_s) && o.time_offset_s > 0.0, "time_offset_s",
          o.time_offset_s, "must be > 0");
  if (!o.pcd_directory.empty())
  {
    std::error_code ec;
    std::filesystem::create_directories(o.pcd_directory, ec);
    if (!std::filesystem::is_directory(o.pcd_directory, ec))
    {
      throw core::ConfigError(kOptions, "pcd_directory", o.pcd_directory,
                              "is not a directory and cannot be created");
    }
  }
}

ClosedLoop::ClosedLoop(const ClosedLoopOptions& options, ClosedLoopObserver* observer)
  : options_(options)
  , observer_(observer)
  , geometry_(core::loadGeometryFile(orDefault(options.geometry_path, core::defaultGeometryPath())))
  , temperature_c_(std::nan(""))
  , humidity_percent_(std::nan(""))
  , trajectory_config_(control::loadTrajectoryFile(
        orDefault(options.trajectory_path, core::configPath("trajectories/default.yaml")), geometry_,
        checks(options)))
  , score_trajectory_(std::make_unique<control::Trajectory>(trajectory_config_.points))
  , scorer_(core::KinematicsModel::fromGeometry(geometry_), *score_trajectory_,
            trajectory_config_.speed_m_s)
  , barrier_rng_(options.seed * 0x9E3779B97F4A7C15ull + 17)
{
  validateOptions(options_);
  // The machine, as winch_sim builds it.
  sim::SensorsConfig sensors = sim::loadSensorsConfigFile(
      orDefault(options.sensors_config_path, sim::defaultSensorsConfigPath()), geometry_);
  if (options.seed > 0)
  {
    sensors.seed = options.seed;
  }
  machine_ = std::make_unique<sim::MachineSimulator>(
      geometry_,
      sim::loadPlantConfigFile(orDefault(options.plant_config_path, sim::defaultPlantConfigPath()),
                               geometry_),
      sensors,
      sim::loadMachineConfigFile(
          orDefault(options.machine_config_path, sim::defaultMachineConfigPath()), geometry_));
  stepper_ = std::make_unique<sim::SyncStepper>(*machine_, true, 1e9);

  // The bus and the winch driver's master on it, stepped by the machine's clock.
  auto buses = can::MemoryCanBus::makePair();
  sim_bus_ = std::move(buses.first);
  master_bus_ = buses.second.get();
  can::WinchDriverConfig driver = can::loadWinchDriverConfig(
      orDefault(options.winch_driver_config_path, core::configPath("winch_driver.yaml")), geometry_);
  driver.time_scale = 1.0;
  driver.enable_on_start = false;
  master_ = std::make_unique<can::CanopenWinchMaster>(driver, std::move(buses.second));
  master_->setCycleCallback(
      [this](const can::CycleState& s)
      {
        cycle_ = s;
        have_cycle_ = true;
      });
  sim_sink_ = [this](const can::Frame& frame) { sim_bus_->send(frame); };

  // The estimators and the controller, as their nodes build them (sim.launch's parameters).
  const std::string estimation_path =
      orDefault(options.estimation_config_path, est::defaultEstimationConfigPath());
  est::LidarEstimationConfig lidar = est::loadLidarEstimationConfigFile(estimation_path);
  lidar.lidar.tilt_correction = !options.ablations.no_tilt_correction;
  localizer_ = std::make_unique<est::LocalizationSession>(geometry_, lidar.lidar, lidar.wall_localizer);
  const Eigen::Vector3d& start = machine_->config().start_pose_m;
  localizer_->setUnattended(true, start.x() + options.measured_error_x_m, true,
                            start.y() + options.measured_error_y_m);
  height_ = std::make_unique<est::HeightSession>(geometry_, lidar);
  slack_ = std::make_unique<est::SlackDetector>(core::KinematicsModel::fromGeometry(geometry_),
                                                est::loadSlackDetectorConfigFile(estimation_path));
  est::StateEstimatorConfig state_config = est::loadStateEstimatorConfigFile(estimation_path, geometry_);
  if (options.ablations.constant_radius)
  {
    state_config.estimate_radius = false;
  }
  estimator_ = std::make_unique<est::StateEstimator>(geometry_, state_config);
  control::ControllerConfig controller = control::loadControllerConfigFile(
      orDefault(options.controller_config_path, core::configPath("controller.yaml")));
  controller.supervisor.layers = options.layers;
  if (options.ablations.no_slack_regulation)
  {
    controller.law.slack_gain_m_s_per_rad = 0.0;
  }
  controller.law.ideal_cables = options.ablations.ideal_cables;
  controller_ = std::make_unique<control::PrintController>(controller, geometry_, trajectory_config_);
  trajectory_name_ = trajectory_config_.name;
  layers_requested_ = controller_->supervisor().layersToPrint();
  scorer_.setLayers(0, layers_requested_);  // a run that ends before the first status too
  std::string why;
  if (!controller_->supervisor().start(&why))
  {
    last_warning_ = "auto start: " + why;
  }

  const double nominal_s =
      layers_requested_ * controller_->trajectory().length_m() / trajectory_config_.speed_m_s;
  end_time_s_ = options.duration_s > 0.0       ? options.duration_s
                : options.max_duration_s > 0.0 ? options.max_duration_s
                                               : 2.0 * nominal_s + 900.0;

  if (options.parallel_plant)
  {
    worker_ = std::make_unique<Worker>();
  }
  // Power on: the drives boot, then the master configures them.
  machine_->start(sim_sink_);
  now_s_ = stamp(machine_->time());
  master_now_ns_ = static_cast<int64_t>(std::llround(stamp(machine_->driveTime()) * 1e9));
  master_->startStepped([this] { return master_now_ns_; });
  exchangeFrames();
}

ClosedLoop::~ClosedLoop()
{
  worker_.reset();
  master_->stop();
}

bool ClosedLoop::over() const
{
  return finished_ || machine_->time() >= end_time_s_ - 1e-9;
}

void ClosedLoop::exchangeFrames()
{
  // Every frame is answered at once, as on an idle bus: SDO exchanges of the boot complete
  // within the step, the TPDOs of a SYNC are in before the cycle closes.
  for (int round = 0; round < 64; ++round)
  {
    int moved = 0;
    can::Frame frame;
    while (sim_bus_->receive(frame, 0).ok())
    {
      stepper_->onFrame(frame, sim_sink_);
      ++moved;
    }
    moved += master_->pollNow();
    if (moved == 0)
    {
      return;
    }
  }
}

bool ClosedLoop::step()
{
  if (over())
  {
    return false;
  }
  now_s_ = stamp(machine_->time());
  // The SYNC of this step at the drives' time; the drives answer and move on by one step.
  master_now_ns_ = static_cast<int64_t>(std::llround(stamp(machine_->driveTime()) * 1e9));
  master_->syncNow();
  exchangeFrames();
  samples_.clear();
  stepper_->takeSamples(samples_, 0.0);
  // The plant and the sensors follow the drives (winch_sim) while the 10 ms chain runs:
  // /winch/state -> kinematics -> /cdpr/state -> controller -> command (the other nodes).
  if (worker_)
  {
    worker_->run([this] { stepPlant(); });
  }
  else
  {
    stepPlant();
  }
  if (have_cycle_)
  {
    have_cycle_ = false;
    onCycle(cycle_);
  }
  if (worker_)
  {
    worker_->wait();
  }
  applyPlantRequests();
  now_s_ = stamp(machine_->time());
  for (const sim::MachineStepResult& r : plant_results_)
  {
    onSensors(r);
  }
  // The controller's timer (twice per period in the node; the second tick is the next step's).
  const control::ControllerCommand tick = controller_->onTick(now());
  if (tick.status.phase != last_phase_ || !tick.status.move)
  {
    publish(tick);
  }
  applyPlantRequests();
  maybeCrossLightBarrier();
  scoreEndedLayers();
  return !over();
}

void ClosedLoop::stepPlant()
{
  plant_results_.clear();
  for (const sim::DriveSample& sample : samples_)
  {
    plant_results_.push_back(machine_->stepPlant(sample));
  }
}

void ClosedLoop::applyPlantRequests()
{
  if (pending_valve_ >= 0.0)
  {
    machine_->setValveOpening(pending_valve_);
    pending_valve_ = -1.0;
  }
  if (pending_refill_)
  {
    machine_->refill();
    pending_refill_ = false;
  }
}

void ClosedLoop::run()
{
  while (step())
  {
  }
}

sim::FaultResult ClosedLoop::injectFault(const sim::FaultRequest& request)
{
  const sim::FaultResult r = machine_->injectFault(request, sim_sink_);
  exchangeFrames();
  return r;
}

void ClosedLoop::maybeCrossLightBarrier()
{
  if (!(options_.light_barrier_rate_per_hour > 0.0) || machine_->lightBarrierInterrupted())
  {
    return;
  }
  const double p = options_.light_barrier_rate_per_hour / 3600.0 * machine_->config().step_s;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  if (u(barrier_rng_) >= p)
  {
    return;
  }
  sim::FaultRequest request;
  request.kind = sim::FaultKind::kLightBarrier;
  request.duration_s = 3.0 + 17.0 * u(barrier_rng_);
  if (machine_->injectFault(request, sim_sink_).ok)
  {
    ++barrier_crossings_;
  }
}

void ClosedLoop::onCycle(const can::CycleState& cycle)
{
  // winch_driver publishes /winch/state stamped with the machine's clock.
  const double t = now();
  if (observer_)
  {
    observer_->onWinchState(cycle, t);
  }
  // velocity_controller: the driver's state, and the enable once the drives are ready.
  controller_->setDriver(cycle.safety == can::SafetyState::kStopped, cycle.safety == can::SafetyState::kEnabled);
  if (cycle.safety == can::SafetyState::kReady && !enable_sent_)
  {
    enable_sent_ = true;
    const can::ServiceResult r = master_->enable();
    if (!r.success)
    {
      last_warning_ = "enable: " + r.message;
    }
  }
  // kinematics: the state at the SYNC's time.
  est::WinchSample sample;
  if (!toWinchSample(cycle, t, &sample))
  {
    return;
  }
  sample.stamp_s = sync_clock_.time(sample.sequence, sample.stamp_s);
  const est::EstimatedState& s = estimator_->onWinchState(sample);
  if (observer_)
  {
    observer_->onState(s);
  }
  // The subscribers of /cdpr/state.
  slack_->setRobotState(s.stamp_s, s.robot.b_m, s.load_mass_kg, s.tension_n, s.valid());
  if (s.valid())
  {
    localizer_->addState(s.stamp_s, s.robot.b_m, s.anchor_offset_m);
    height_->addState(s.stamp_s, s.robot.b_m);
  }
  scorer_.addEstimate(toEstimateSample(s));
  noteLayerError(s);
  publish(controller_->onState(toStateSample(s), now()));
}

void ClosedLoop::publish(const control::ControllerCommand& command)
{
  const double t = now();
  if (command.publish)
  {
    if (observer_)
    {
      observer_->onWinchCommand(command);
    }
    // winch_driver's onCommand: the command's age on the machine's clock.
    std::array<double, core::kNumCables> v{};
    for (int i = 0; i < core::kNumCables; ++i)
    {
      v[i] = command.enable ? command.motor_rad_s[i] : 0.0;
    }
    const double age_s = command.enable && command.stamp_s > 0.0 ? t - command.stamp_s : 0.0;
    const can::CommandResult r = master_->setCommand(v.data(), core::kNumCables, command.enable, age_s);
    if (r != can::CommandResult::kAccepted)
    {
      last_warning_ = std::string("command rejected: ") + can::toString(r);
    }
  }
  if (command.valve_opening != last_valve_)
  {
    // /drum/valve/command: the simulated valve and the estimator's load-mass model.
    pending_valve_ = command.valve_opening;
    estimator_->onValve(estimator_->state().stamp_s, command.valve_opening);
    last_valve_ = command.valve_opening;
    if (observer_)
    {
      observer_->onValve(command.valve_opening, t);
    }
  }
  const control::SupervisorOutput& s = command.status;
  last_phase_ = s.phase;
  if (command.new_stop)
  {
    last_warning_ = std::string("stop: ") + control::toString(s.stop_reason) + " (" +
                    controller_->supervisor().stopText() + ")";
  }
  if (s.request_refill)
  {
    // sim/refill, then ~refilled.
    pending_refill_ = true;
    ++refills_;
    controller_->supervisor().refilled(50.0);
  }
  if (observer_)
  {
    observer_->onControllerStatus(command, *controller_, t);
  }
  // sim_score's view of /cdpr/controller_status.
  const bool printing = s.phase == control::PrintPhase::kPrinting;
  scorer_.setLayer(s.layer);
  scorer_.setPrinting(printing, printing && s.speed_m_s >= trajectory_config_.speed_m_s * 0.999);
  const std::string stop_reason =
      s.stop_reason == control::StopReason::kNone ? "" : control::toString(s.stop_reason);
  if (!stop_reason.empty() && stop_reason != last_stop_)
  {
    scorer_.addStop(stop_reason);
  }
  last_stop_ = stop_reason;
  const int layers = controller_->supervisor().layersToPrint();
  const bool done = s.phase == control::PrintPhase::kFinished;
  scorer_.setLayers(done ? layers : std::max(0, s.layer - 1), layers);
  printing_ = printing;
  layer_ = s.layer;
  for (int k = height_->layersToEnd(s.layer, done); k > 0; --k)
  {
    // The measured structure now, the powder once the plant is idle.
    ended_layers_.push_back(EndedLayer{height_->model().layer(), height_->model().heightMap()});
    if (options_.pcd_directory.empty())
    {
      height_->model().nextLayer();
      continue;
    }
    std::string path, error;
    if (!height_->model().endLayer(options_.pcd_directory, &path, &error))
    {
      std::fprintf(stderr, "cdpr_simulate: %s\n", error.c_str());
    }
  }
  finished_ = finished_ || done;
}

void ClosedLoop::onSensors(const sim::MachineStepResult& r)
{
  const double t = now();
  const sim::DrumSensors& sensors = machine_->sensors();
  if (r.sensors.imu)
  {
    const sim::ImuSample& imu = sensors.imuSample();
    const double ts = stamp(imu.stamp_s);
    if (observer_)
    {
      observer_->onImu(imu, ts);
    }
    Eigen::Vector3d g;
    if (est::gravityFromSpecificForce(imu.linear_acceleration, &g))
    {
      localizer_->addGravity(ts, g);
      height_->addGravity(ts, g);
    }
  }
  if (r.sensors.environment)
  {
    const sim::EnvironmentSample& e = sensors.environmentSample();
    if (observer_)
    {
      observer_->onEnvironment(e, t);
    }
    temperature_c_ = e.temperature_c;
    humidity_percent_ = e.relative_humidity_percent;
  }
  if (r.sensors.distance && observer_)
  {
    observer_->onDistance(sensors.distanceSample(), stamp(sensors.distanceSample().stamp_s));
  }
  if (r.sensors.cable_accel)
  {
    // slack_detector: one answer per sample, to the state estimator and the controller.
    const sim::CableAccelSample& a = sensors.cableAccelSample();
    const double ts = stamp(a.stamp_s);
    if (observer_)
    {
      observer_->onCableAccel(a, ts);
    }
    est::CableFlags valid;
    for (int k = 0; k < core::kNumCables; ++k)
    {
      valid[k] = a.valid[k];
    }
    slack_->addSample(ts, a.specific_force, valid);
    const est::SlackEstimate& e = slack_->evaluate(ts);
    if (observer_)
    {
      observer_->onSlack(e, temperature_c_, humidity_percent_);
    }
    estimator_->onSlack(toSlackInput(e));
    const int k = e.slack_cable;
    controller_->setSlack(k, k >= 0 && k < core::kNumCables ? e.gamma_error_rad[k] : 0.0, e.confident);
  }
  for (int id = 0; id < sim::kNumLidars; ++id)
  {
    if (!r.sensors.scan[id])
    {
      continue;
    }
    if (observer_)
    {
      const sim::LaserScanData& scan = machine_->scan(static_cast<sim::LidarId>(id));
      observer_->onScan(id, scan, stamp(scan.stamp_s));
    }
    if (id == sim::kLidarVertical)
    {
      onVerticalScan();
    }
    else
    {
      onHorizontalScan(static_cast<sim::LidarId>(id));
    }
  }
  const bool barrier = r.sensors.light_barrier_interrupted;
  if (observer_)
  {
    observer_->onLightBarrier(barrier, t);
  }
  controller_->setLightBarrier(barrier, t);
  if (barrier)
  {
    publish(controller_->onTick(t));  // zero speed now
  }
  const referee::TruthSample truth = toTruthSample(*machine_, t);
  if (observer_)
  {
    observer_->onTruth(*machine_, t);
  }
  scorer_.addTruth(truth);
  for (const PendingFix& f : pending_fixes_)
  {
    if (f.height)
      scorer_.addHeightFix(f.stamp_s, f.value);
    else
      scorer_.addLidarFix(f.stamp_s, f.x_m, f.y_m, f.value);
  }
  pending_fixes_.clear();
  truth_b_ = truth.b_m;
  sim::DrumPose pose;
  pose.b_world = machine_->plant().position();
  pose.drum_to_world = machine_->plant().drumAttitude();
  const Eigen::Vector3d valve = sensors.valveTip(pose);
  truth_powder_m_ = sensors.deposition().heightAt(valve.x(), valve.y());
  have_truth_ = true;
  last_truth_s_ = t;
  if (first_truth_s_ < 0.0)
  {
    first_truth_s_ = t;
  }
}

void ClosedLoop::onHorizontalScan(sim::LidarId id)
{
  const sim::LaserScanData& data = machine_->scan(id);
  const est::LidarId lidar = id == sim::kLidarNorth ? est::LidarId::kNorth : est::LidarId::kSouth;
  using Event = est::LocalizationSession::Event;
  const Event e = localizer_->addScan(toScan(data, lidar, stamp(data.stamp_s)), data.scan_time);
  if (e == Event::kCandidates || e == Event::kConfirmed)
  {
    if (observer_)
    {
      observer_->onCandidates(*localizer_);
    }
    controller_->setPoseConfirmed(localizer_->confirmed());
  }
  if (e != Event::kConfirmed && e != Event::kFix)
  {
    return;
  }
  if (observer_)
  {
    observer_->onLidarPose(*localizer_);
  }
  // /cdpr/lidar_pose to the state estimator, the height estimator and the referee.
  const est::PlanarPose& p = localizer_->lastFix();
  if (e == Event::kConfirmed)
  {
    // The drum has not moved yet: the truth now is the truth of the start-up scans.
    const Eigen::Vector3d& b = machine_->plant().position();
    static_fix_error_m_ = std::hypot(p.x - b.x(), p.y - b.y());
  }
  const Eigen::Matrix3d& c = localizer_->lastCovariance();
  est::PoseFix fix;
  fix.stamp_s = localizer_->lastFixTime();
  fix.x_m = p.x;
  fix.y_m = p.y;
  fix.var_x_m2 = c(0, 0);
  fix.var_y_m2 = c(1, 1);
  fix.yaw_rad = std::atan2(std::sin(p.yaw), std::cos(p.yaw));
  if (std::isfinite(fix.x_m) && std::isfinite(fix.y_m) && std::isfinite(fix.stamp_s) &&
      c(0, 0) >= 0.0 && c(1, 1) >= 0.0)
  {
    estimator_->onPoseFix(fix);
  }
  height_->setYaw(p.yaw);
  // The referee hears of a fix after the truth of its step (sim_score: a later message).
  pending_fixes_.push_back(PendingFix{false, fix.stamp_s, p.x, p.y, fix.yaw_rad});
}

void ClosedLoop::onVerticalScan()
{
  const sim::LaserScanData& data = machine_->scan(sim::kLidarVertical);
  const est::HeightResult& r =
      height_->addScan(toScan(data, est::LidarId::kVertical, stamp(data.stamp_s)), data.scan_time);
  const double ts = height_->resultStamp();
  if (observer_)
  {
    observer_->onHeight(r, ts);
    if (height_->structureEvent() == est::HeightSession::StructureEvent::kAdded)
    {
      observer_->onStructure(height_->model(), ts);
    }
  }
  if (r.ok && std::isfinite(r.z_m) && std::isfinite(r.variance_m2) && r.variance_m2 >= 0.0)
  {
    est::HeightFix fix;
    fix.stamp_s = ts;
    fix.z_m = r.z_m;
    fix.var_m2 = r.variance_m2;
    estimator_->onHeightFix(fix);
    localizer_->setBHeight(r.z_m, r.variance_m2);
    pending_fixes_.push_back(PendingFix{true, ts, 0.0, 0.0, r.z_m});
  }
  controller_->setFictiveHeight(r.fictive_height_m, r.ok);
  if (r.ok && std::isfinite(r.fictive_height_m))
  {
    fictive_height_m_ = r.fictive_height_m;  // what the controller holds (setFictiveHeight)
  }
}

control::StateSample toStateSample(const est::EstimatedState& s)
{
  control::StateSample c;
  c.stamp_s = s.stamp_s;
  c.valid = s.valid();
  c.fk_certified = s.fk_certified;
  c.b_m = s.robot.b_m;
  c.free_length_m = s.free_length_m;
  c.drum_radius_m = s.drum_radius_m;
  c.inverse_jacobian = s.inverse_jacobian;
  c.slack_cable = s.slack_cable;
  return c;
}

est::SlackInput toSlackInput(const est::SlackEstimate& e)
{
  est::SlackInput in;
  in.stamp_s = e.stamp_s;
  in.slack_cable = e.slack_cable;
  in.confident = e.confident;
  in.from_accelerometers = e.source == est::SlackSource::kAccelerometers;
  in.extra_length_m = e.extra_length_m;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    in.gamma_m_rad[k] = e.gamma_m_rad[k];
    in.sensor_ok[k] = e.sensor_ok[k];
  }
  return in;
}

referee::TruthSample toTruthSample(const sim::MachineSimulator& machine, double stamp_s)
{
  const sim::Plant& plant = machine.plant();
  referee::TruthSample t;
  t.stamp_s = stamp_s;
  t.b_m = plant.position();
  const Eigen::Vector3d x_axis = plant.drumAttitude().normalized() * Eigen::Vector3d::UnitX();
  t.yaw_rad = std::atan2(x_axis.y(), x_axis.x());
  for (int i = 0; i < core::kNumCables; ++i)
  {
    t.free_length_m[i] = plant.freeLength(i);
    t.drum_radius_m[i] = plant.effectiveDrumRadius(i);
  }
  t.slack_cable = plant.slackestCable();
  t.load_mass_kg = plant.loadMass();
  t.deposited_kg = machine.depositedMass();
  return t;
}

referee::EstimateSample toEstimateSample(const est::EstimatedState& s)
{
  referee::EstimateSample e;
  e.stamp_s = s.stamp_s;
  e.valid = s.valid();
  e.b_m = s.robot.b_m;
  e.drum_radius_m = s.drum_radius_m;
  e.slack_cable = s.slack_cable;
  e.fk_certified = s.fk_certified;
  e.fk_time_us = s.fk_time_us;
  e.fk_cpu_time_us = s.fk_cpu_time_us;
  return e;
}

bool toWinchSample(const can::CycleState& cycle, double stamp_s, est::WinchSample* out)
{
  if (cycle.drive_count != core::kNumCables)
  {
    return false;
  }
  out->stamp_s = stamp_s;
  out->sequence = cycle.sync_sequence;
  out->fresh = cycle.complete;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    out->motor_angle_rad[k] = cycle.drives[k].motor_angle_rad;
    out->fresh = out->fresh && cycle.drives[k].fresh;
  }
  return true;
}

est::LaserScan toScan(const sim::LaserScanData& scan, est::LidarId id, double stamp_s)
{
  return est::scanFromDriver(id, stamp_s, scan.angle_min, scan.angle_increment,
                             scan.time_increment, scan.scan_time, scan.range_min, scan.range_max,
                             scan.ranges, true);
}

}  // namespace closed_loop
}  // namespace cdpr_printer
