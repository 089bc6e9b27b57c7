#include "cdpr_printer/ros/control_conversions.h"

#include "cdpr_printer/ros/parameters.h"

#include <Eigen/Geometry>

#include <ros/service.h>

#include <cmath>
#include <thread>

namespace cdpr_printer
{
namespace ros_io
{
control::ControllerConfig loadControllerParams(const ::ros::NodeHandle& pnh)
{
  control::ControllerConfig c = control::loadControllerConfigFile(
      stringParam(pnh, "config", core::configPath("controller.yaml")));
  c.supervisor.layers = static_cast<int>(doubleParam(pnh, "layers", c.supervisor.layers, 0, 100000));
  const double time_scale = doubleParam(pnh, "time_scale", 1.0, 1.0, 100.0);
  c.supervisor.stale_state_s *= time_scale;
  c.supervisor.light_barrier_timeout_s *= time_scale;
  return c;
}

control::ControllerTiming controllerTimingParams(const ::ros::NodeHandle& pnh)
{
  const double period_s = doubleParam(pnh, "state_period", 0.01, 1e-3, 1.0);
  const double time_scale = doubleParam(pnh, "time_scale", 1.0, 1.0, 100.0);
  const double window = doubleParam(pnh, "timing_window", 1000, 10, 1e6);
  return control::ControllerTiming(period_s / time_scale, static_cast<std::size_t>(window));
}

control::TrajectoryChecks trajectoryChecksParams(const ::ros::NodeHandle& pnh)
{
  control::TrajectoryChecks checks;
  checks.min_self_intersections = static_cast<int>(
      doubleParam(pnh, "min_self_intersections", checks.min_self_intersections, 0, 1000));
  return checks;
}

control::StateSample fromMessage(const CdprState& msg)
{
  control::StateSample s;
  s.stamp_s = msg.header.stamp.toSec();
  s.valid = msg.valid && msg.status != CdprState::STATUS_INVALID;
  s.fk_certified = msg.fk_certified;
  s.b_m = Eigen::Vector3d(msg.b.x, msg.b.y, msg.b.z);
  for (int i = 0; i < core::kNumCables; ++i)
  {
    s.free_length_m[i] = msg.free_length_m[i];
    s.drum_radius_m[i] = msg.drum_radius_m[i];
    for (int k = 0; k < 3; ++k)
    {
      s.inverse_jacobian(i, k) = msg.inverse_jacobian[3 * i + k];
    }
  }
  s.slack_cable = msg.slack_cable;
  return s;
}

void callTriggerAsync(const std::string& name,
                      std::function<void(bool success, const std::string& message)> done)
{
  std::thread(
      [name, done]
      {
        std_srvs::Trigger trigger;
        const bool ok = ::ros::service::call(name, trigger) && trigger.response.success;
        if (done)
        {
          done(ok, trigger.response.message);
        }
      })
      .detach();
}

void addTimingDiagnostics(const control::ControllerTiming& timing,
                          diagnostic_updater::DiagnosticStatusWrapper& stat)
{
  const control::WindowStatistics::Summary l = timing.latency().summary();
  const control::WindowStatistics::Summary j = timing.jitter().summary();
  stat.addf("winch state -> command latency p50/p99/max (ms)", "%.3f / %.3f / %.3f", 1e3 * l.p50,
            1e3 * l.p99, 1e3 * l.max);
  stat.addf("period jitter p50/p99/max (ms)", "%.3f / %.3f / %.3f", 1e3 * j.p50, 1e3 * j.p99,
            1e3 * j.max);
  stat.addf("nominal period (ms)", "%.3f", 1e3 * timing.nominalPeriod_s());
  stat.add("timing samples", static_cast<int>(l.count));
  stat.addf("winch state -> command latency max since start (ms)", "%.3f", 1e3 * timing.maxLatency_s());
}

uint8_t toPhaseConstant(control::PrintPhase phase)
{
  switch (phase)
  {
    case control::PrintPhase::kIdle:
      return ControllerStatus::PHASE_IDLE;
    case control::PrintPhase::kWaitingForPose:
      return ControllerStatus::PHASE_WAITING_FOR_POSE;
    case control::PrintPhase::kMovingToStart:
      return ControllerStatus::PHASE_MOVING_TO_START;
    case control::PrintPhase::kPrinting:
      return ControllerStatus::PHASE_PRINTING;
    case control::PrintPhase::kBetweenLayers:
      return ControllerStatus::PHASE_BETWEEN_LAYERS;
    case control::PrintPhase::kRefilling:
      return ControllerStatus::PHASE_REFILLING;
    case control::PrintPhase::kPaused:
      return ControllerStatus::PHASE_PAUSED;
    case control::PrintPhase::kStopped:
      return ControllerStatus::PHASE_STOPPED;
    case control::PrintPhase::kFinished:
      return ControllerStatus::PHASE_FINISHED;
  }
  return ControllerStatus::PHASE_IDLE;
}

void toMessage(const control::ControllerCommand& command, int layers, double curve_length_m,
               const std::string& stop_text, ControllerStatus& msg)
{
  const control::SupervisorOutput& s = command.status;
  msg.phase = toPhaseConstant(s.phase);
  msg.state = control::toString(s.phase);
  msg.layer = s.layer;
  msg.layers = layers;
  msg.arc_length_m = s.layer_progress_m;
  msg.curve_length_m = curve_length_m;
  msg.distance_to_curve_m = command.control.lateral_error_m;
  msg.height_error_m = command.control.height_error_m;
  msg.speed_m_s = s.speed_m_s;
  msg.limit_scale = command.control.limit_scale;
  msg.valve_opening = command.valve_opening;
  msg.powder_kg = s.powder_kg;
  msg.stop_reason = s.stop_reason == control::StopReason::kNone ? "" : control::toString(s.stop_reason);
  msg.last_stop_reason =
      s.last_stop_reason == control::StopReason::kNone ? "" : control::toString(s.last_stop_reason);
  msg.stop_text = s.last_stop_reason == control::StopReason::kNone ? "" : stop_text;
}

void toMessage(const control::ControllerCommand& command, WinchCommand& msg)
{
  msg.header.stamp = command.enable && command.stamp_s > 0.0 ? ::ros::Time(command.stamp_s)
                                                              : ::ros::Time(0, 0);
  msg.enable = command.enable;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    msg.motor_velocity_rad_s[i] = command.enable ? command.motor_rad_s[i] : 0.0;
  }
}

double drumYaw(const geometry_msgs::Quaternion& q)
{
  const Eigen::Quaterniond r(q.w, q.x, q.y, q.z);
  const Eigen::Vector3d x_axis = r.normalized() * Eigen::Vector3d::UnitX();
  return std::atan2(x_axis.y(), x_axis.x());
}

referee::TruthSample toTruthSample(const SimTruth& msg)
{
  referee::TruthSample t;
  t.stamp_s = msg.header.stamp.toSec();
  t.b_m = Eigen::Vector3d(msg.b.x, msg.b.y, msg.b.z);
  t.yaw_rad = drumYaw(msg.drum_orientation);
  for (int i = 0; i < core::kNumCables; ++i)
  {
    t.free_length_m[i] = msg.free_length_m[i];
    t.drum_radius_m[i] = msg.drum_radius_m[i];
  }
  t.slack_cable = msg.slack_cable;
  t.load_mass_kg = msg.load_mass_kg;
  t.deposited_kg = msg.deposited_mass_kg;
  return t;
}

referee::EstimateSample toEstimateSample(const CdprState& msg)
{
  referee::EstimateSample e;
  e.stamp_s = msg.header.stamp.toSec();
  e.valid = msg.valid && msg.status != CdprState::STATUS_INVALID;
  e.b_m = Eigen::Vector3d(msg.b.x, msg.b.y, msg.b.z);
  for (int i = 0; i < core::kNumCables; ++i)
  {
    e.drum_radius_m[i] = msg.drum_radius_m[i];
  }
  e.slack_cable = msg.slack_cable;
  e.fk_certified = msg.fk_certified;
  e.fk_time_us = msg.fk_time_us;
  e.fk_cpu_time_us = msg.fk_cpu_time_us;
  return e;
}

}  // namespace ros_io
}  // namespace cdpr_printer
