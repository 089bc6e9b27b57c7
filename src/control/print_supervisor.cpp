#include "cdpr_printer/control/print_supervisor.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cdpr_printer
{
namespace control
{
const char* toString(PrintPhase phase)
{
  switch (phase)
  {
    case PrintPhase::kIdle:
      return "idle";
    case PrintPhase::kWaitingForPose:
      return "waiting for pose confirmation";
    case PrintPhase::kMovingToStart:
      return "moving to the start point";
    case PrintPhase::kPrinting:
      return "printing";
    case PrintPhase::kBetweenLayers:
      return "between layers";
    case PrintPhase::kRefilling:
      return "refilling";
    case PrintPhase::kPaused:
      return "paused";
    case PrintPhase::kStopped:
      return "stopped";
    case PrintPhase::kFinished:
      return "finished";
  }
  return "unknown";
}

const char* toString(StopReason reason)
{
  switch (reason)
  {
    case StopReason::kNone:
      return "none";
    case StopReason::kLightBarrier:
      return "light barrier";
    case StopReason::kStaleState:
      return "stale state";
    case StopReason::kInvalidState:
      return "invalid state";
    case StopReason::kFkNotCertified:
      return "FK not certified";
    case StopReason::kOutsideWorkspace:
      return "B outside the workspace";
    case StopReason::kCableLength:
      return "cable length out of limits";
    case StopReason::kOperator:
      return "operator stop";
    case StopReason::kDriver:
      return "winch driver stopped";
  }
  return "unknown";
}

PrintSupervisor::PrintSupervisor(const SupervisorConfig& config, const core::Geometry& geometry,
                                 const TrajectoryConfig& trajectory, double curve_length_m,
                                 const Eigen::Vector2d& start_xy, double initial_powder_kg)
  : config_(config)
  , workspace_(geometry.workspace)
  , trajectory_(trajectory)
  , curve_length_m_(curve_length_m)
  , start_xy_(start_xy)
  , layers_(config.layers > 0 ? config.layers : trajectory.layers)
  , powder_kg_(initial_powder_kg)
{
  stop_text_.reserve(160);
  safety_text_.reserve(160);
  blocking_text_.reserve(160);
}

bool PrintSupervisor::start(std::string* why)
{
  if (phase_ == PrintPhase::kStopped && resume_phase_ == PrintPhase::kWaitingForPose)
  {
    return resume(why);  // stopped before the print began: a start is a resume
  }
  if (phase_ != PrintPhase::kIdle)
  {
    *why = std::string("already started (") + toString(phase_) + ")";
    return false;
  }
  start_requested_ = true;
  return true;
}

bool PrintSupervisor::pause(std::string* why)
{
  if (!isPausable(phase_) || stop_requested_)
  {
    *why = std::string("nothing to pause (") + (stop_requested_ ? "a stop is pending" : toString(phase_)) + ")";
    return false;
  }
  pause_requested_ = true;
  return true;
}

bool PrintSupervisor::resume(std::string* why)
{
  if (phase_ != PrintPhase::kPaused && phase_ != PrintPhase::kStopped)
  {
    *why = std::string("nothing to resume (") + toString(phase_) + ")";
    return false;
  }
  if (phase_ == PrintPhase::kStopped && blocking_reason_ != StopReason::kNone)
  {
    *why = "refused: " + blocking_text_;
    return false;
  }
  resume_requested_ = true;
  return true;
}

void PrintSupervisor::stop() { stop_requested_ = true; }

void PrintSupervisor::refilled(double powder_kg)
{
  powder_kg_ = powder_kg;
  refill_done_ = true;
}

void PrintSupervisor::enter(PrintPhase phase, double now_s)
{
  phase_ = phase;
  phase_since_s_ = now_s;
  ramp_from_s_ = now_s;
}

void PrintSupervisor::enterStop(StopReason reason, double now_s)
{
  if (phase_ != PrintPhase::kStopped)
  {
    // Where to go back to: a pause or a refill resumes as what it interrupted.
    resume_phase_ = phase_ == PrintPhase::kPaused ? resume_phase_ : phase_;
    needs_operator_ = needs_barrier_hold_ = needs_state_hold_ = false;
  }
  require(reason);
  stop_reason_ = reason;
  last_stop_reason_ = reason;
  barrier_clear_since_s_ = -1.0;
  state_good_since_s_ = -1.0;
  enter(PrintPhase::kStopped, now_s);
}

void PrintSupervisor::require(StopReason reason)
{
  switch (reason)
  {
    case StopReason::kNone:
      break;
    case StopReason::kLightBarrier:
      (config_.light_barrier_auto_resume ? needs_barrier_hold_ : needs_operator_) = true;
      break;
    case StopReason::kStaleState:
    case StopReason::kInvalidState:
    case StopReason::kFkNotCertified:
      (config_.state_fault_auto_resume ? needs_state_hold_ : needs_operator_) = true;
      break;
    default:
      needs_operator_ = true;
      break;
  }
}

double PrintSupervisor::ramped(double target_m_s, double now_s) const
{
  if (config_.ramp_s <= 0.0)
  {
    return target_m_s;
  }
  return target_m_s * std::min(1.0, std::max(0.0, (now_s - ramp_from_s_) / config_.ramp_s));
}

bool PrintSupervisor::barrierSilent(const SupervisorInput& in) const
{
  return config_.light_barrier_timeout_s > 0.0 &&
         (in.light_barrier_stamp_s < 0.0 || in.now_s - in.light_barrier_stamp_s > config_.light_barrier_timeout_s);
}

StopReason PrintSupervisor::checkSafety(const SupervisorInput& in)
{
  char text[160];
  StopReason reason = StopReason::kNone;
  if (in.light_barrier_interrupted)
  {
    reason = StopReason::kLightBarrier;
    std::snprintf(text, sizeof(text), "light barrier interrupted");
  }
  else if (barrierSilent(in))
  {
    reason = StopReason::kLightBarrier;
    if (in.light_barrier_stamp_s < 0.0)
    {
      std::snprintf(text, sizeof(text), "no light barrier message yet");
    }
    else
    {
      std::snprintf(text, sizeof(text), "light barrier silent for %.2f s (limit %.2f s)",
                    in.now_s - in.light_barrier_stamp_s, config_.light_barrier_timeout_s);
    }
  }
  else if (in.driver_stopped)
  {
    reason = StopReason::kDriver;
    std::snprintf(text, sizeof(text), "the winch driver stopped the drives");
  }
  else if (!in.driver_enabled)
  {
    reason = StopReason::kDriver;
    std::snprintf(text, sizeof(text),
                  "the winch driver's drives are not enabled (/winch/disable?): enable them, then resume");
  }
  else if (!in.have_state || in.now_s - in.state_stamp_s > config_.stale_state_s)
  {
    reason = StopReason::kStaleState;
    if (in.have_state)
    {
      std::snprintf(text, sizeof(text), "state %.3f s old (limit %.3f s)",
                    in.now_s - in.state_stamp_s, config_.stale_state_s);
    }
    else
    {
      std::snprintf(text, sizeof(text), "no state");
    }
  }
  else if (!in.state_valid)
  {
    reason = StopReason::kInvalidState;
    std::snprintf(text, sizeof(text), "the state estimator flags the state invalid");
  }
  else if (!in.fk_certified)
  {
    reason = StopReason::kFkNotCertified;
    std::snprintf(text, sizeof(text), "the forward kinematics did not certify");
  }
  else
  {
    const char* axes = "xyz";
    for (int a = 0; a < 3 && reason == StopReason::kNone; ++a)
    {
      const double lo = workspace_.min_m[a] + config_.workspace_margin_m;
      const double hi = workspace_.max_m[a] - config_.workspace_margin_m;
      if (!(in.b_m[a] >= lo && in.b_m[a] <= hi))
      {
        reason = StopReason::kOutsideWorkspace;
        std::snprintf(text, sizeof(text), "B outside the workspace: %c = %.3f m, limits [%.3f, %.3f]",
                      axes[a], in.b_m[a], lo, hi);
      }
    }
    for (int i = 0; i < core::kNumCables && reason == StopReason::kNone; ++i)
    {
      const double l0 = in.free_length_m[i];
      if (!(l0 >= config_.min_free_length_m && l0 <= config_.max_free_length_m))
      {
        reason = StopReason::kCableLength;
        std::snprintf(text, sizeof(text), "cable %d free length %.3f m outside [%.3f, %.3f]", i,
                      l0, config_.min_free_length_m, config_.max_free_length_m);
      }
    }
  }
  if (reason != StopReason::kNone)
  {
    safety_text_.assign(text);
  }
  return reason;
}

SupervisorOutput PrintSupervisor::step(const SupervisorInput& in)
{
  const double now = in.now_s;
  const double dt = have_time_ ? std::max(0.0, now - last_now_s_) : 0.0;
  last_now_s_ = now;
  have_time_ = true;

  // Order matters: the operator's stop first (it wins over every other request of the same
  // period), then the safety checks, then what the phase that results allows. A pause or a
  // resume never undoes a stop taken in the same period.
  applyOperatorStop(now);
  if (isActive(phase_))
  {
    const StopReason reason = checkSafety(in);
    if (reason != StopReason::kNone)
    {
      stop_text_.assign(safety_text_);
      enterStop(reason, now);
    }
  }
  if (phase_ == PrintPhase::kStopped)
  {
    stepStopped(in);
  }
  else
  {
    blocking_reason_ = StopReason::kNone;
  }
  if (pause_requested_)
  {
    pause_requested_ = false;
    if (isPausable(phase_))
    {
      resume_phase_ = phase_;
      enter(PrintPhase::kPaused, now);
    }
  }
  SupervisorOutput out = stepPhase(in, dt);
  out.phase = phase_;
  out.layer = layer_;
  out.layer_progress_m = layer_progress_m_;
  out.stop_reason = stop_reason_;
  out.last_stop_reason = last_stop_reason_;
  out.powder_kg = powder_kg_;
  // A transition in this period takes effect in this period's command.
  if (phase_ != PrintPhase::kPrinting)
  {
    out.valve_opening = 0.0;
  }
  if (phase_ != PrintPhase::kPrinting && phase_ != PrintPhase::kMovingToStart)
  {
    out.speed_m_s = 0.0;
  }
  if (phase_ == PrintPhase::kStopped || phase_ == PrintPhase::kFinished)
  {
    out.move = false;
  }
  return out;
}

bool PrintSupervisor::isActive(PrintPhase phase)
{
  return isPausable(phase) || phase == PrintPhase::kPaused;
}

bool PrintSupervisor::isPausable(PrintPhase phase)
{
  return phase == PrintPhase::kMovingToStart || phase == PrintPhase::kPrinting ||
         phase == PrintPhase::kBetweenLayers || phase == PrintPhase::kRefilling;
}

void PrintSupervisor::applyOperatorStop(double now_s)
{
  if (!stop_requested_)
  {
    return;
  }
  stop_requested_ = false;
  // Requests of the same period that the stop overrides.
  pause_requested_ = false;
  resume_requested_ = false;
  start_requested_ = false;
  if (phase_ != PrintPhase::kIdle && phase_ != PrintPhase::kFinished)
  {
    stop_text_.assign("stopped by the operator");
    enterStop(StopReason::kOperator, now_s);
  }
}

void PrintSupervisor::stepStopped(const SupervisorInput& in)
{
  const double now = in.now_s;
  // Stopped before the print began (waiting for the pose): nothing moved, so only the
  // operator's resume or start is needed; the pose wait checks the state itself.
  const bool before_print = resume_phase_ == PrintPhase::kWaitingForPose;
  const StopReason still = before_print ? StopReason::kNone : checkSafety(in);
  blocking_reason_ = still;
  if (still != StopReason::kNone)
  {
    blocking_text_.assign(safety_text_);
  }
  // Every cause of this stop must be satisfied: the barrier clear for its hold, the state
  // good for its hold, the operator's resume; an operator's resume overrides the holds.
  if (in.light_barrier_interrupted || barrierSilent(in))
  {
    barrier_clear_since_s_ = -1.0;
  }
  else if (barrier_clear_since_s_ < 0.0)
  {
    barrier_clear_since_s_ = now;
  }
  if (still != StopReason::kNone)
  {
    state_good_since_s_ = -1.0;
  }
  else if (state_good_since_s_ < 0.0)
  {
    state_good_since_s_ = now;
  }
  const bool barrier_held = !needs_barrier_hold_ || (barrier_clear_since_s_ >= 0.0 &&
                                                     now - barrier_clear_since_s_ >= config_.light_barrier_hold_s);
  const bool state_held = !needs_state_hold_ || (state_good_since_s_ >= 0.0 &&
                                                 now - state_good_since_s_ >= config_.state_fault_hold_s);
  const bool go = resume_requested_ || (!before_print && !needs_operator_ && barrier_held && state_held);
  if (go && still == StopReason::kNone)
  {
    resume_requested_ = false;
    stop_reason_ = StopReason::kNone;
    enter(resume_phase_, now);
    return;
  }
  if (still != StopReason::kNone && stop_reason_ != StopReason::kOperator)
  {
    // Keep the newest cause, so that the status says what is still wrong.
    stop_text_.assign(safety_text_);
    if (still != stop_reason_)
    {
      require(still);
      stop_reason_ = still;
      last_stop_reason_ = still;
    }
  }
  resume_requested_ = false;  // refused while a cause remains: resume() said why
}

SupervisorOutput PrintSupervisor::stepPhase(const SupervisorInput& in, double dt)
{
  const double now = in.now_s;
  SupervisorOutput out;
  const double height = trajectory_.layerHeight_m(std::max(1, layer_)) + in.fictive_height_m;
  out.height_m = height;
  switch (phase_)
  {
    case PrintPhase::kIdle:
      if (start_requested_)
      {
        start_requested_ = false;
        enter(PrintPhase::kWaitingForPose, now);
      }
      break;
    case PrintPhase::kWaitingForPose:
      if (in.pose_confirmed && in.have_state && in.state_valid && in.fk_certified && in.driver_enabled &&
          !in.driver_stopped)
      {
        layer_ = 1;
        enter(PrintPhase::kMovingToStart, now);
      }
      break;
    case PrintPhase::kMovingToStart:
      out.move = true;
      out.follow_curve = false;
      out.target_m = Eigen::Vector3d(start_xy_.x(), start_xy_.y(), height);
      out.speed_m_s = ramped(config_.approach_speed_m_s, now);
      if ((in.b_m - out.target_m).norm() < config_.start_tolerance_m)
      {
        out.start_curve = true;
        layer_start_s_m_ = 0.0;
        layer_progress_m_ = 0.0;
        enter(PrintPhase::kPrinting, now);
      }
      break;
    case PrintPhase::kPrinting:
      stepPrinting(in, dt, out);
      break;
    case PrintPhase::kBetweenLayers:
      out.move = true;
      out.follow_curve = true;
      if (now - phase_since_s_ >= config_.between_layers_s)
      {
        ++layer_;
        layer_start_s_m_ = in.s_m;
        layer_progress_m_ = 0.0;
        enter(PrintPhase::kPrinting, now);
      }
      break;
    case PrintPhase::kRefilling:
      out.move = true;
      out.follow_curve = true;
      if (refill_done_)
      {
        refill_done_ = false;
        enter(PrintPhase::kPrinting, now);
      }
      break;
    case PrintPhase::kPaused:
      out.move = true;
      out.follow_curve = resume_phase_ != PrintPhase::kMovingToStart;
      out.target_m = in.b_m;
      if (resume_requested_)
      {
        resume_requested_ = false;
        enter(resume_phase_, now);
      }
      break;
    case PrintPhase::kStopped:
    case PrintPhase::kFinished:
      break;
  }
  return out;
}

void PrintSupervisor::stepPrinting(const SupervisorInput& in, double dt, SupervisorOutput& out)
{
  const double now = in.now_s;
  out.move = true;
  out.follow_curve = true;
  out.speed_m_s = ramped(trajectory_.speed_m_s, now);
  out.valve_opening = 1.0;
  powder_kg_ = std::max(0.0, powder_kg_ - config_.powder_flow_kg_s * dt);
  layer_progress_m_ = in.s_m - layer_start_s_m_;
  if (layer_progress_m_ >= curve_length_m_)
  {
    enter(layer_ >= layers_ ? PrintPhase::kFinished : PrintPhase::kBetweenLayers, now);
  }
  else if (powder_kg_ < config_.refill_below_kg)
  {
    out.request_refill = true;
    refill_done_ = false;
    enter(PrintPhase::kRefilling, now);
  }
}

}  // namespace control
}  // namespace cdpr_printer
