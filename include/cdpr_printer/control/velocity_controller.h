// The 10 ms velocity law (DESIGN.md "Control"): B's velocity V = feed-forward along the
// curve's tangent at the set speed + a correction towards the curve + a vertical term to
// the layer height; L0dot = J^-1 V; the slack cable gets an extra term that keeps it close
// to taut; cable rates become motor speeds through the estimated drum radii and the
// reduction, under speed and acceleration limits that keep the direction of the command.
// ROS-free, allocation-free in update().
#ifndef CDPR_PRINTER_CONTROL_VELOCITY_CONTROLLER_H
#define CDPR_PRINTER_CONTROL_VELOCITY_CONTROLLER_H

#include "cdpr_printer/control/closest_point_tracker.h"
#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/kinematics.h"

#include <Eigen/Core>

#include <array>

namespace cdpr_printer
{
namespace control
{
struct VelocityControllerConfig
{
  /// Correction towards the curve and to the height (1/s).
  double lateral_gain_per_s = 1.0;
  double vertical_gain_per_s = 0.5;
  /// Bound on the norm of the correction (m/s).
  double max_correction_m_s = 0.03;
  /// Slack cable: L0dot += -gain * (gamma_error - target) (m/s per rad). A 1 cm extra length
  /// of a 2.5 m cable gives ~12 deg; the target keeps it a few millimetres slack.
  double slack_gain_m_s_per_rad = 0.02;
  double slack_target_rad = 0.06;
  double max_slack_rate_m_s = 0.01;
  /// Motor limits: a fraction of the datasheet speed, and an acceleration (rad/s^2).
  double max_motor_speed_fraction = 0.9;
  double max_motor_accel_rad_s2 = 400.0;
  /// How far along the curve the closest point may move in one update (m).
  double tracking_window_m = 0.15;
  /// true: J^-1 from straight (massless, rigid) cables from B to their pulleys instead of the
  /// estimated state's Irvine tangents (an ablation of the method, never for the machine).
  bool ideal_cables = false;
};

/// What the law needs of the estimated state (one /cdpr/state).
struct ControlInput
{
  Eigen::Vector3d b_m = Eigen::Vector3d::Zero();
  Eigen::Matrix<double, core::kNumCables, 3> inverse_jacobian =
      Eigen::Matrix<double, core::kNumCables, 3>::Zero();
  core::CableArray drum_radius_m{};
  /// -1: unknown (no slack term).
  int slack_cable = -1;
  /// gamma_t - gamma_m of the slack cable (rad); NaN: not measured (no slack term).
  double slack_gamma_error_rad = 0.0;
};

struct ControlOutput
{
  std::array<double, core::kNumCables> motor_rad_s{};
  /// B's velocity asked for, after the limits (m/s).
  Eigen::Vector3d velocity_m_s = Eigen::Vector3d::Zero();
  /// The cable rates of V alone and the slack term (m/s).
  core::CableArray l0_rate_m_s{};
  double slack_rate_m_s = 0.0;
  /// Factor (0..1] the limits applied to the whole command; < 1: limited.
  double limit_scale = 1.0;
  /// Arc length (unwrapped) and signed distance to the curve (m), height error (m).
  double s_m = 0.0;
  double lateral_error_m = 0.0;
  double height_error_m = 0.0;
};

class VelocityController
{
public:
  VelocityController(const VelocityControllerConfig& config, const core::Geometry& geometry,
                     const Trajectory& trajectory);

  /// Before the first update: the closest point of the whole curve to B.
  void startAt(const Eigen::Vector3d& b_m);
  /// One period. `speed_m_s` along the curve (the set speed, or less while ramping or
  /// pausing), `height_m` the height B must hold, `dt_s` since the last command.
  ControlOutput update(const ControlInput& input, double speed_m_s, double height_m, double dt_s);
  /// Straight towards `target_m` at up to `speed_m_s` (moving to the start of the curve);
  /// the curve's tracker is not moved.
  ControlOutput updateToPoint(const ControlInput& input, const Eigen::Vector3d& target_m,
                              double speed_m_s, double dt_s);
  /// Zero speed now (a stop): the next update's acceleration limit starts from zero.
  void resetMotion();

  const ClosestPointTracker& tracker() const { return tracker_; }
  double maxMotorSpeed_rad_s() const { return max_motor_rad_s_; }

private:
  /// J^-1 V, the slack term, motor speeds and limits; fills `out`.
  void command(const ControlInput& input, const Eigen::Vector3d& velocity_m_s, double dt_s,
               ControlOutput& out);
  VelocityControllerConfig config_;
  double reduction_;
  double max_motor_rad_s_;
  const Trajectory& trajectory_;
  ClosestPointTracker tracker_;
  std::array<double, core::kNumCables> last_motor_rad_s_{};
};

/// Largest factor lambda in [0, 1] such that lambda * desired respects |w| <= max_speed and
/// |lambda * desired - previous| <= max_step for every motor (the direction of the command
/// is kept). When no such factor exists (a reversal faster than the acceleration allows),
/// the factor that violates the acceleration bound least.
double commandScale(const std::array<double, core::kNumCables>& desired,
                    const std::array<double, core::kNumCables>& previous, double max_speed,
                    double max_step);

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_VELOCITY_CONTROLLER_H
