// What the printer is doing and whether it may move: the print state machine (idle ->
// waiting for the pose confirmation -> moving to the start point -> printing layer k ->
// between layers -> ... -> finished, with pause, refill and stops) and the safety checks
// that stop it. It decides speed, height, valve and stops; the velocity law turns them into
// motor speeds. ROS-free; no allocation in step().
#ifndef CDPR_PRINTER_CONTROL_PRINT_SUPERVISOR_H
#define CDPR_PRINTER_CONTROL_PRINT_SUPERVISOR_H

#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/kinematics.h"

#include <Eigen/Core>

#include <string>

namespace cdpr_printer
{
namespace control
{
enum class PrintPhase
{
  kIdle,            // not started
  kWaitingForPose,  // the lidar pose is not confirmed yet
  kMovingToStart,   // straight to the curve's start point at the layer height
  kPrinting,        // following the curve, valve open
  kBetweenLayers,   // valve closed, holding, then the next layer's height
  kRefilling,       // the drum is (nearly) empty: valve closed, holding for the refill
  kPaused,          // by the operator
  kStopped,         // a safety stop or the operator's stop: zero speed
  kFinished
};
const char* toString(PrintPhase phase);

enum class StopReason
{
  kNone,
  kLightBarrier,
  kStaleState,
  kInvalidState,
  kFkNotCertified,
  kOutsideWorkspace,
  kCableLength,
  kOperator,
  kDriver
};
const char* toString(StopReason reason);

struct SupervisorConfig
{
  /// A state older than this stops the machine (s).
  double stale_state_s = 0.05;
  /// After the light barrier clears: resume by itself after the hold time, or wait for the
  /// operator's resume.
  bool light_barrier_auto_resume = true;
  double light_barrier_hold_s = 5.0;
  /// The barrier's topic must keep coming: silent for longer than this counts as interrupted
  /// (fail closed: a dead barrier driver must not let the machine move). 0: not required
  /// (a bench without a barrier).
  double light_barrier_timeout_s = 0.5;
  /// A stop for a stale, invalid or uncertified state resumes by itself once the state has
  /// been good for the hold time (the estimator recovered); other stops wait for the operator.
  bool state_fault_auto_resume = true;
  double state_fault_hold_s = 2.0;
  /// Start point reached within (m); approach speed (m/s).
  double start_tolerance_m = 0.005;
  double approach_speed_m_s = 0.03;
  /// Hold between layers (s); speed ramp at start, resume and pause (s).
  double between_layers_s = 5.0;
  double ramp_s = 2.0;
  /// Powder model: flow with the valve fully open (kg/s); refill below this (kg).
  double powder_flow_kg_s = 0.0045;
  double refill_below_kg = 1.0;
  /// Free-span length limits (m) and the margin of B inside the workspace box (m).
  double min_free_length_m = 0.3;
  double max_free_length_m = 8.0;
  double workspace_margin_m = 0.0;
  /// Number of layers to print (more or fewer than the trajectory file's), 0: the file's.
  int layers = 0;
};

/// One period's facts.
struct SupervisorInput
{
  double now_s = 0.0;
  /// The latest /cdpr/state: its stamp (s), flags, B and free spans.
  bool have_state = false;
  double state_stamp_s = 0.0;
  bool state_valid = false;
  bool fk_certified = false;
  Eigen::Vector3d b_m = Eigen::Vector3d::Zero();
  core::CableArray free_length_m{};
  bool pose_confirmed = false;
  bool light_barrier_interrupted = false;
  /// Time of the barrier's latest message (s); < 0: none yet.
  double light_barrier_stamp_s = -1.0;
  /// The winch driver stopped the drives (its own latch).
  bool driver_stopped = false;
  /// The winch driver applies motion commands (its drives are enabled). Disabled drives
  /// hold zero whatever is commanded: the print stops, so that the valve does not pour onto
  /// one spot and motion restarts only through a resume, under the ramp.
  bool driver_enabled = false;
  /// Arc length the velocity law tracks (unwrapped, m) and the height of the structure
  /// under the valve (m, 0 when unknown).
  double s_m = 0.0;
  double fictive_height_m = 0.0;
};

struct SupervisorOutput
{
  PrintPhase phase = PrintPhase::kIdle;
  /// Run the velocity law this period; false: command zero speed.
  bool move = false;
  /// true: follow the curve at `speed_m_s`; false: go to `target_m`.
  bool follow_curve = false;
  double speed_m_s = 0.0;
  double height_m = 0.0;
  Eigen::Vector3d target_m = Eigen::Vector3d::Zero();
  double valve_opening = 0.0;
  int layer = 0;
  /// Arc length printed on this layer (m).
  double layer_progress_m = 0.0;
  StopReason stop_reason = StopReason::kNone;
  /// The last stop's reason (kept after the resume, for the status).
  StopReason last_stop_reason = StopReason::kNone;
  /// Just entered kRefilling: ask for the refill once.
  bool request_refill = false;
  /// The tracker must restart at arc length 0 (the start point was reached).
  bool start_curve = false;
  double powder_kg = 0.0;
};

class PrintSupervisor
{
public:
  PrintSupervisor(const SupervisorConfig& config, const core::Geometry& geometry,
                  const TrajectoryConfig& trajectory, double curve_length_m,
                  const Eigen::Vector2d& start_xy, double initial_powder_kg);

  SupervisorOutput step(const SupervisorInput& input);

  /// Operator commands, applied at the next step(). false (with the reason in `why`) when they
  /// do not apply now: a resume is refused while a cause of the stop remains (as of the last
  /// step). A stop wins over a pause, a resume or a start of the same period.
  bool start(std::string* why);
  bool pause(std::string* why);
  bool resume(std::string* why);
  void stop();
  /// The drum was refilled to `powder_kg`.
  void refilled(double powder_kg);

  PrintPhase phase() const { return phase_; }
  /// Text of the last stop (reason and details).
  const std::string& stopText() const { return stop_text_; }
  int layersToPrint() const { return layers_; }

private:
  static bool isActive(PrintPhase phase);
  static bool isPausable(PrintPhase phase);
  void applyOperatorStop(double now_s);
  /// The stopped phase: its causes, their holds and the resume.
  void stepStopped(const SupervisorInput& input);
  /// What the phase does this period (and its transitions).
  SupervisorOutput stepPhase(const SupervisorInput& input, double dt_s);
  void stepPrinting(const SupervisorInput& input, double dt_s, SupervisorOutput& out);
  /// The first failed safety check (its text in safety_text_), kNone when all pass.
  StopReason checkSafety(const SupervisorInput& input);
  bool barrierSilent(const SupervisorInput& input) const;
  void enterStop(StopReason reason, double now_s);
  /// What a stop for `reason` needs before it may resume; a stop whose cause changes keeps
  /// what every earlier cause needed.
  void require(StopReason reason);
  void enter(PrintPhase phase, double now_s);
  double ramped(double target_m_s, double now_s) const;

  SupervisorConfig config_;
  core::WorkspaceConfig workspace_;
  TrajectoryConfig trajectory_;
  double curve_length_m_;
  Eigen::Vector2d start_xy_;
  int layers_;

  PrintPhase phase_ = PrintPhase::kIdle;
  PrintPhase resume_phase_ = PrintPhase::kIdle;
  bool start_requested_ = false;
  bool pause_requested_ = false;
  bool resume_requested_ = false;
  bool stop_requested_ = false;
  bool refill_done_ = false;
  double phase_since_s_ = 0.0;
  double ramp_from_s_ = 0.0;
  double barrier_clear_since_s_ = -1.0;
  double state_good_since_s_ = -1.0;
  bool needs_operator_ = false;
  bool needs_barrier_hold_ = false;
  bool needs_state_hold_ = false;
  StopReason stop_reason_ = StopReason::kNone;
  StopReason last_stop_reason_ = StopReason::kNone;
  std::string stop_text_;
  std::string safety_text_;
  /// While stopped: the cause still present at the last step (a resume is refused).
  StopReason blocking_reason_ = StopReason::kNone;
  std::string blocking_text_;
  int layer_ = 0;
  double layer_start_s_m_ = 0.0;
  double layer_progress_m_ = 0.0;
  double powder_kg_;
  double last_now_s_ = 0.0;
  bool have_time_ = false;
};

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_PRINT_SUPERVISOR_H
