#include "cdpr_printer/control/velocity_controller.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace control
{
double commandScale(const std::array<double, core::kNumCables>& desired,
                    const std::array<double, core::kNumCables>& previous, double max_speed,
                    double max_step)
{
  // Each motor bounds lambda to an interval; the command keeps its direction inside the
  // intersection of all of them.
  // A motor asked for zero speed puts no bound on lambda (its change does not depend on it).
  double speed_hi = 1.0;
  double lo = 0.0;
  double hi = 1.0;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    const double d = desired[i];
    if (std::abs(d) > 1e-12)
    {
      speed_hi = std::min(speed_hi, max_speed / std::abs(d));
      // |lambda d - p| <= step  <=>  lambda in [(p - step)/d, (p + step)/d] (ordered by sign).
      const double a = (previous[i] - max_step) / d;
      const double b = (previous[i] + max_step) / d;
      lo = std::max(lo, std::min(a, b));
      hi = std::min(hi, std::max(a, b));
    }
  }
  hi = std::min(hi, speed_hi);
  if (lo <= hi)
  {
    return std::max(0.0, hi);
  }
  // Infeasible (a reversal faster than the acceleration allows): the middle of the two
  // bounds that conflict, inside the speed bound.
  return std::max(0.0, std::min(speed_hi, 0.5 * (lo + hi)));
}

VelocityController::VelocityController(const VelocityControllerConfig& config,
                                       const core::Geometry& geometry, const Trajectory& trajectory)
  : config_(config)
  , reduction_(geometry.winch.reduction)
  , max_motor_rad_s_(config.max_motor_speed_fraction * geometry.motor.max_speed_rpm * 2.0 * M_PI /
                     60.0)
  , trajectory_(trajectory)
  , tracker_(trajectory, config.tracking_window_m)
{
}

void VelocityController::startAt(const Eigen::Vector3d& b_m)
{
  tracker_.resetGlobal(b_m.head<2>());
  resetMotion();
}

void VelocityController::resetMotion() { last_motor_rad_s_.fill(0.0); }

ControlOutput VelocityController::update(const ControlInput& input, double speed_m_s,
                                         double height_m, double dt_s)
{
  ControlOutput out;
  tracker_.update(input.b_m.head<2>());
  out.s_m = tracker_.unwrappedS_m();
  out.lateral_error_m = tracker_.lateralError_m();
  out.height_error_m = input.b_m.z() - height_m;

  const Eigen::Vector2d tangent = trajectory_.tangent(tracker_.s_m());
  const Eigen::Vector2d left(-tangent.y(), tangent.x());
  Eigen::Vector3d correction;
  correction.head<2>() = -config_.lateral_gain_per_s * out.lateral_error_m * left;
  correction.z() = -config_.vertical_gain_per_s * out.height_error_m;
  const double correction_norm = correction.norm();
  if (correction_norm > config_.max_correction_m_s)
  {
    correction *= config_.max_correction_m_s / correction_norm;
  }
  Eigen::Vector3d velocity = correction;
  velocity.head<2>() += speed_m_s * tangent;
  command(input, velocity, dt_s, out);
  return out;
}

ControlOutput VelocityController::updateToPoint(const ControlInput& input,
                                                const Eigen::Vector3d& target_m, double speed_m_s,
                                                double dt_s)
{
  ControlOutput out;
  const Eigen::Vector3d offset = target_m - input.b_m;
  out.height_error_m = -offset.z();
  out.lateral_error_m = offset.head<2>().norm();
  // Proportional near the target, at most the given speed further away.
  Eigen::Vector3d velocity = config_.lateral_gain_per_s * offset;
  if (velocity.norm() > speed_m_s)
  {
    velocity *= speed_m_s / velocity.norm();
  }
  command(input, velocity, dt_s, out);
  return out;
}

void VelocityController::command(const ControlInput& input, const Eigen::Vector3d& velocity,
                                 double dt_s, ControlOutput& out)
{

  const Eigen::Matrix<double, core::kNumCables, 1> l0_rate = input.inverse_jacobian * velocity;
  double slack_rate = 0.0;
  if (input.slack_cable >= 0 && input.slack_cable < core::kNumCables &&
      std::isfinite(input.slack_gamma_error_rad))
  {
    // A slacker cable sags more at B: gamma_m falls below gamma_t. Reel in beyond the target.
    slack_rate = -config_.slack_gain_m_s_per_rad *
                 (input.slack_gamma_error_rad - config_.slack_target_rad);
    slack_rate = std::max(-config_.max_slack_rate_m_s, std::min(config_.max_slack_rate_m_s, slack_rate));
  }
  std::array<double, core::kNumCables> desired{};
  for (int i = 0; i < core::kNumCables; ++i)
  {
    const double rate = l0_rate[i] + (i == input.slack_cable ? slack_rate : 0.0);
    out.l0_rate_m_s[i] = l0_rate[i];
    // Positive motor speed pays out; cable speed = motor speed x reduction x drum radius.
    const double radius = input.drum_radius_m[i];
    desired[i] = radius > 0.0 ? rate / (radius * reduction_) : 0.0;
  }
  out.slack_rate_m_s = slack_rate;
  const double max_step = config_.max_motor_accel_rad_s2 * std::max(dt_s, 1e-4);
  out.limit_scale = commandScale(desired, last_motor_rad_s_, max_motor_rad_s_, max_step);
  for (int i = 0; i < core::kNumCables; ++i)
  {
    out.motor_rad_s[i] =
        std::max(-max_motor_rad_s_, std::min(max_motor_rad_s_, out.limit_scale * desired[i]));
  }
  out.velocity_m_s = out.limit_scale * velocity;
  last_motor_rad_s_ = out.motor_rad_s;
}

}  // namespace control
}  // namespace cdpr_printer
