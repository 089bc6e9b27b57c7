// The whole printer in one process, in lockstep, without a ROS master: the simulated machine
// (plant, sensors, CiA 402 drives), the real CANopen master of the winch driver talking to the
// drives over an in-process bus (the machine's clock drives SYNC), the four estimators (wall
// localiser with its unattended start, height, slack, the state estimator with its drum
// radii), the print controller, and the referee (referee::RunScorer). Each 10 ms step runs
// what the ROS graph runs after a SYNC, in the order of its 10 ms chain, with the same cores
// and the same data (what the nodes' messages carry, field for field).
//
// Area `closed_loop` (ROS-free): it depends on sim, can, estimation and control, and nothing
// depends on it but tools. Ground truth goes to the scorer and to observers only.
#ifndef CDPR_PRINTER_CLOSED_LOOP_CLOSED_LOOP_H
#define CDPR_PRINTER_CLOSED_LOOP_CLOSED_LOOP_H

#include <cstdint>
#include <deque>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "cdpr_printer/can/canopen_winch_master.h"
#include "cdpr_printer/can/memory_can_bus.h"
#include "cdpr_printer/closed_loop/structure_score.h"
#include "cdpr_printer/control/print_controller.h"
#include "cdpr_printer/referee/run_scorer.h"
#include "cdpr_printer/estimation/height_session.h"
#include "cdpr_printer/estimation/slack_detector.h"
#include "cdpr_printer/estimation/state_estimator.h"
#include "cdpr_printer/estimation/sync_clock.h"
#include "cdpr_printer/estimation/localization_session.h"
#include "cdpr_printer/sim/machine_simulator.h"
#include "cdpr_printer/sim/sync_stepper.h"

namespace cdpr_printer
{
namespace closed_loop
{
/// The paper's ideas, each switched off alone (all false: the method).
struct Ablations
{
  bool constant_radius = false;      // drum radii stay at their initial value
  bool no_slack_regulation = false;  // no gamma_t - gamma_m term on the slack cable
  bool no_tilt_correction = false;   // scans taken as level (wall localiser and height)
  bool ideal_cables = false;         // the controller's J^-1 from straight rigid cables
};

/// The switches in effect as cdpr_simulate names them ("constant-radius, ideal-cables"), or
/// "none (the method)".
std::string ablationName(const Ablations& ablations);

struct ClosedLoopOptions
{
  /// Empty: the shipped defaults (config/...).
  std::string geometry_path, trajectory_path, plant_config_path, sensors_config_path,
      machine_config_path, estimation_config_path, controller_config_path,
      winch_driver_config_path;
  /// Layers to print (0: the trajectory file's).
  int layers = 1;
  /// Noise of every sensor (0: the sensors file's seed).
  std::uint64_t seed = 42;
  /// Machine time limit (s); 0: until the controller has finished (or max_duration_s).
  double duration_s = 0.0;
  /// A run that has not finished by then ends (s); 0: twice the print's nominal time plus
  /// 15 minutes.
  double max_duration_s = 0.0;
  int min_self_intersections = 2;
  Ablations ablations;
  /// Light-barrier crossings per hour of machine time, at random (Poisson), each blocking
  /// it for a uniform 3..20 s; 0: none.
  double light_barrier_rate_per_hour = 0.0;
  /// The operator's laser-meter reading of B at start minus the simulator's start pose (m):
  /// the unattended start of sim.launch (measured_x/_y).
  double measured_error_x_m = 0.002;
  double measured_error_y_m = -0.002;
  /// Stamps are this plus machine time (winch_sim's time_offset).
  double time_offset_s = 1.0;
  /// Step the plant in a second thread while the estimators and the controller handle the
  /// drives' state of the same SYNC (as the separate processes of the ROS graph do). The
  /// order of every input is the same either way: the results are identical.
  bool parallel_plant = true;
  /// The structure model's layers are written here as PCD files when the controller finishes
  /// each; empty: layers end without a file.
  std::string pcd_directory;
};

/// Checks the options (core::ConfigError naming the option and why).
void validateOptions(const ClosedLoopOptions& options);

/// Everything published in one run, for a recorder (a bag writer) or a test. Times are
/// stamps (time_offset + machine time).
class ClosedLoopObserver
{
public:
  virtual ~ClosedLoopObserver() = default;
  virtual void onScan(int /*lidar*/, const sim::LaserScanData& /*scan*/, double /*stamp_s*/) {}
  virtual void onImu(const sim::ImuSample& /*sample*/, double /*stamp_s*/) {}
  virtual void onCableAccel(const sim::CableAccelSample& /*sample*/, double /*stamp_s*/) {}
  virtual void onDistance(const sim::DistanceSample& /*sample*/, double /*stamp_s*/) {}
  virtual void onEnvironment(const sim::EnvironmentSample& /*sample*/, double /*stamp_s*/) {}
  virtual void onLightBarrier(bool /*interrupted*/, double /*stamp_s*/) {}
  virtual void onTruth(const sim::MachineSimulator& /*machine*/, double /*stamp_s*/) {}
  virtual void onWinchState(const can::CycleState& /*cycle*/, double /*stamp_s*/) {}
  virtual void onState(const estimation::EstimatedState& /*state*/) {}
  virtual void onCandidates(const estimation::LocalizationSession& /*session*/) {}
  virtual void onLidarPose(const estimation::LocalizationSession& /*session*/) {}
  virtual void onHeight(const estimation::HeightResult& /*result*/, double /*stamp_s*/) {}
  virtual void onStructure(const estimation::StructureModel& /*model*/, double /*stamp_s*/) {}
  virtual void onSlack(const estimation::SlackEstimate& /*estimate*/, double /*temperature_c*/,
                       double /*humidity_percent*/)
  {
  }
  virtual void onWinchCommand(const control::ControllerCommand& /*command*/) {}
  virtual void onValve(double /*opening*/, double /*stamp_s*/) {}
  virtual void onControllerStatus(const control::ControllerCommand& /*command*/,
                                  const control::PrintController& /*controller*/,
                                  double /*stamp_s*/)
  {
  }
};

/// B estimate against truth over one layer (states while printing).
struct LayerEstimateError
{
  int layer = 0;
  long states = 0;
  double mean_m = 0.0;
  double max_m = 0.0;
  /// Mean of the signed error per axis (estimate - truth): a drift shows here.
  Eigen::Vector3d mean_error_m = Eigen::Vector3d::Zero();
  /// B's height above the powder under the valve, estimated (B's z minus the fictive height)
  /// minus true (B's z minus the deposited powder at the valve's x-y), states while printing.
  core::RunningStatistics clearance_error_m;
  /// The structure model's layer against the deposited powder when the layer ended (NaN
  /// while the layer runs).
  StructureScore structure;
};

class ClosedLoop
{
public:
  /// Loads and checks every configuration (core::ConfigError), builds the machine and the
  /// printer; the drives boot in the first steps.
  explicit ClosedLoop(const ClosedLoopOptions& options, ClosedLoopObserver* observer = nullptr);
  ~ClosedLoop();
  ClosedLoop(const ClosedLoop&) = delete;
  ClosedLoop& operator=(const ClosedLoop&) = delete;

  /// One 10 ms step of everything. False once the run is over (finished or time limit).
  bool step();
  /// Steps until over.
  void run();
  /// A fault of the simulated machine (winch_sim's sim/inject_fault), between two steps.
  sim::FaultResult injectFault(const sim::FaultRequest& request);

  bool finished() const { return finished_; }
  bool over() const;
  double machineTime() const { return machine_->time(); }
  /// The limit of this run (s of machine time).
  double endTime() const { return end_time_s_; }
  /// The main job's summary (sim_score's lines), with the wall time given.
  std::string summary(double wall_s) const;
  const referee::RunScorer& scorer() const { return scorer_; }
  const std::vector<LayerEstimateError>& layerErrors() const { return layer_errors_; }
  const control::PrintController& controller() const { return *controller_; }
  const estimation::StateEstimator& estimator() const { return *estimator_; }
  const sim::MachineSimulator& machine() const { return *machine_; }
  long lightBarrierCrossings() const { return barrier_crossings_; }
  /// Refills of the drum the controller asked for (each done at once, as sim/refill).
  long refills() const { return refills_; }
  /// Points of the height estimator's structure model (what /cdpr/structure carries).
  std::size_t structurePoints() const { return height_->model().cloud().size(); }
  /// The confirmed start-up fix against the true B (the drum at rest), m; NaN before it.
  double staticFixError() const { return static_fix_error_m_; }
  int layersRequested() const { return layers_requested_; }
  const std::string& trajectoryName() const { return trajectory_name_; }
  /// What a stop or a refused command said last (empty: nothing).
  const std::string& lastWarning() const { return last_warning_; }

private:
  double stamp(double machine_s) const { return options_.time_offset_s + machine_s; }
  /// The ROS clock of the step's callbacks (/clock: the plant's time when they run).
  double now() const { return now_s_; }
  void stepPlant();
  void applyPlantRequests();
  void exchangeFrames();
  void onCycle(const can::CycleState& cycle);
  void onSensors(const sim::MachineStepResult& r);
  void onHorizontalScan(sim::LidarId id);
  void onVerticalScan();
  void publish(const control::ControllerCommand& command);
  void maybeCrossLightBarrier();
  void noteLayerError(const estimation::EstimatedState& s);
  LayerEstimateError& layerError(int layer);
  /// The structure of the layers that ended against the powder (with the plant idle).
  void scoreEndedLayers();

  ClosedLoopOptions options_;
  ClosedLoopObserver* observer_ = nullptr;
  core::Geometry geometry_;
  std::unique_ptr<sim::MachineSimulator> machine_;
  std::unique_ptr<sim::SyncStepper> stepper_;
  std::unique_ptr<can::MemoryCanBus> sim_bus_;
  can::MemoryCanBus* master_bus_ = nullptr;  // owned by master_
  std::unique_ptr<can::CanopenWinchMaster> master_;
  can::FrameSink sim_sink_;
  int64_t master_now_ns_ = 0;
  bool have_cycle_ = false;
  can::CycleState cycle_;
  bool enable_sent_ = false;

  std::unique_ptr<estimation::LocalizationSession> localizer_;
  std::unique_ptr<estimation::HeightSession> height_;
  std::unique_ptr<estimation::SlackDetector> slack_;
  std::unique_ptr<estimation::StateEstimator> estimator_;
  estimation::SyncClock sync_clock_;
  std::unique_ptr<control::PrintController> controller_;
  double temperature_c_, humidity_percent_;
  double last_valve_ = -1.0;
  control::PrintPhase last_phase_ = control::PrintPhase::kIdle;

  control::TrajectoryConfig trajectory_config_;
  std::unique_ptr<control::Trajectory> score_trajectory_;
  referee::RunScorer scorer_;
  std::string last_stop_;
  std::string trajectory_name_;
  int layers_requested_ = 0;
  bool finished_ = false;
  double end_time_s_ = 0.0;
  double first_truth_s_ = -1.0, last_truth_s_ = 0.0;

  // The truth at the SYNC time of the next state (the plant's last step), for the per-layer
  // error of the estimate.
  Eigen::Vector3d truth_b_ = Eigen::Vector3d::Zero();
  bool have_truth_ = false;
  bool printing_ = false;
  int layer_ = 0;
  std::vector<LayerEstimateError> layer_errors_;
  // The clearance's two sides: the last valid fictive height (the estimator's powder under
  // the valve) and the deposited powder under the true valve at the truth's time (m).
  double fictive_height_m_ = std::numeric_limits<double>::quiet_NaN();
  double truth_powder_m_ = std::numeric_limits<double>::quiet_NaN();
  // Layers the controller has finished: the measured height map then, scored (and the powder
  // written as truth_NNN.pcd) once the plant is idle.
  struct EndedLayer
  {
    int layer;
    estimation::StructureHeightMap model;
  };
  std::vector<EndedLayer> ended_layers_;
  long refills_ = 0;

  std::mt19937_64 barrier_rng_;
  long barrier_crossings_ = 0;
  double static_fix_error_m_ = std::numeric_limits<double>::quiet_NaN();
  std::string last_warning_;
  std::deque<sim::DriveSample> samples_;
  struct PendingFix
  {
    bool height;
    double stamp_s, x_m, y_m;
    double value;  // yaw (rad) of a lidar fix, z (m) of a height fix
  };
  std::vector<PendingFix> pending_fixes_;

  // The plant's step of this SYNC, its results, and what the controller asked of the machine
  // meanwhile (valve, refill: applied once the plant is idle).
  std::vector<sim::MachineStepResult> plant_results_;
  double now_s_ = 0.0;
  double pending_valve_ = -1.0;
  bool pending_refill_ = false;
  class Worker;
  std::unique_ptr<Worker> worker_;
};

/// The state as the controller reads it from /cdpr/state.
control::StateSample toStateSample(const estimation::EstimatedState& s);
/// The slack answer as the state estimator reads it from /cdpr/slack.
estimation::SlackInput toSlackInput(const estimation::SlackEstimate& e);
/// The ground truth as the referee reads it from /sim/truth.
referee::TruthSample toTruthSample(const sim::MachineSimulator& machine, double stamp_s);
/// The estimate as the referee reads it from /cdpr/state.
referee::EstimateSample toEstimateSample(const estimation::EstimatedState& s);
/// The drives' state as the state estimator reads it from /winch/state.
bool toWinchSample(const can::CycleState& cycle, double stamp_s, estimation::WinchSample* out);
/// A simulated scan as the estimators read it from lidar_*/scan (clockwise RPLIDAR).
estimation::LaserScan toScan(const sim::LaserScanData& scan, estimation::LidarId id,
                             double stamp_s);

}  // namespace closed_loop
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CLOSED_LOOP_CLOSED_LOOP_H
