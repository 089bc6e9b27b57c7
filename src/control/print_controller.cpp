#include "cdpr_printer/control/print_controller.h"

#include "cdpr_printer/core/pulley.h"
#include "cdpr_printer/core/yaml_reader.h"

#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace control
{
ControllerConfig loadControllerConfigFile(const std::string& path)
{
  const core::YamlReader root = core::YamlReader::fromFile(path);
  ControllerConfig c;
  if (root.has("velocity_controller"))
  {
    const core::YamlReader v = root.child("velocity_controller");
    VelocityControllerConfig& l = c.law;
    l.lateral_gain_per_s = v.inRange("lateral_gain_per_s", 0.0, 20.0, l.lateral_gain_per_s);
    l.vertical_gain_per_s = v.inRange("vertical_gain_per_s", 0.0, 20.0, l.vertical_gain_per_s);
    l.max_correction_m_s = v.inRange("max_correction_m_s", 0.0, 0.2, l.max_correction_m_s);
    l.slack_gain_m_s_per_rad =
        v.inRange("slack_gain_m_s_per_rad", 0.0, 1.0, l.slack_gain_m_s_per_rad);
    l.slack_target_rad = v.inRange("slack_target_rad", 0.0, 0.5, l.slack_target_rad);
    l.max_slack_rate_m_s = v.inRange("max_slack_rate_m_s", 0.0, 0.1, l.max_slack_rate_m_s);
    l.max_motor_speed_fraction =
        v.inRange("max_motor_speed_fraction", 0.05, 1.0, l.max_motor_speed_fraction);
    l.max_motor_accel_rad_s2 = v.inRange("max_motor_accel_rad_s2", 1.0, 1e5, l.max_motor_accel_rad_s2);
    l.tracking_window_m = v.inRange("tracking_window_m", 0.01, 2.0, l.tracking_window_m);
    l.ideal_cables = v.boolean("ideal_cables", l.ideal_cables);
  }
  if (root.has("supervisor"))
  {
    const core::YamlReader v = root.child("supervisor");
    SupervisorConfig& s = c.supervisor;
    s.stale_state_s = v.inRange("stale_state_s", 0.01, 1.0, s.stale_state_s);
    s.light_barrier_auto_resume = v.boolean("light_barrier_auto_resume", s.light_barrier_auto_resume);
    s.light_barrier_hold_s = v.inRange("light_barrier_hold_s", 0.0, 600.0, s.light_barrier_hold_s);
    s.light_barrier_timeout_s = v.inRange("light_barrier_timeout_s", 0.0, 10.0, s.light_barrier_timeout_s);
    s.state_fault_auto_resume = v.boolean("state_fault_auto_resume", s.state_fault_auto_resume);
    s.state_fault_hold_s = v.inRange("state_fault_hold_s", 0.0, 600.0, s.state_fault_hold_s);
    s.start_tolerance_m = v.inRange("start_tolerance_m", 1e-4, 0.1, s.start_tolerance_m);
    s.approach_speed_m_s = v.inRange("approach_speed_m_s", 1e-3, 0.2, s.approach_speed_m_s);
    s.between_layers_s = v.inRange("between_layers_s", 0.0, 3600.0, s.between_layers_s);
    s.ramp_s = v.inRange("ramp_s", 0.0, 60.0, s.ramp_s);
    s.powder_flow_kg_s = v.inRange("powder_flow_kg_s", 0.0, 1.0, s.powder_flow_kg_s);
    s.refill_below_kg = v.inRange("refill_below_kg", 0.0, 100.0, s.refill_below_kg);
    s.min_free_length_m = v.inRange("min_free_length_m", 0.0, 20.0, s.min_free_length_m);
    s.max_free_length_m = v.inRange("max_free_length_m", 0.1, 50.0, s.max_free_length_m);
    if (!(s.min_free_length_m < s.max_free_length_m))
    {
      v.fail("max_free_length_m", s.max_free_length_m, "must be > min_free_length_m");
    }
    s.workspace_margin_m = v.inRange("workspace_margin_m", 0.0, 0.5, s.workspace_margin_m);
    s.layers = static_cast<int>(v.integer("layers", 0, 100000, s.layers));
  }
  c.initial_powder_kg = root.inRange("initial_powder_kg", 0.0, 1000.0, c.initial_powder_kg);
  root.rejectUnknownKeys();
  return c;
}

PrintController::PrintController(const ControllerConfig& config, const core::Geometry& geometry,
                                 const TrajectoryConfig& trajectory)
  : trajectory_config_(trajectory)
  , trajectory_(trajectory.points)
  , law_(config.law, geometry, trajectory_)
  , supervisor_(config.supervisor, geometry, trajectory, trajectory_.length_m(),
                trajectory_.point(0.0), config.initial_powder_kg)
  , model_(core::KinematicsModel::fromGeometry(geometry))
  , ideal_cables_(config.law.ideal_cables)
{
  // The layer count may exceed the file's (the loader checked only its own top layer): the
  // top layer asked for must still be inside the workspace.
  const int top = supervisor_.layersToPrint();
  const double z_m = trajectory.layerHeight_m(top);
  const core::WorkspaceConfig& ws = geometry.workspace;
  if (!(z_m >= ws.min_m.z() && z_m <= ws.max_m.z()))
  {
    throw core::ConfigError("supervisor", "layers", std::to_string(top),
                            "layer " + std::to_string(top) + " of \"" + trajectory.name +
                                "\" would be at z = " + core::formatNumber(z_m) +
                                " m, outside workspace.z [" + core::formatNumber(ws.min_m.z()) +
                                ", " + core::formatNumber(ws.max_m.z()) + "]");
  }
}

Eigen::Matrix<double, core::kNumCables, 3> PrintController::idealInverseJacobian(
    const Eigen::Vector3d& b) const
{
  Eigen::Matrix<double, core::kNumCables, 3> j = state_.inverse_jacobian;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    const core::CablePlane plane = core::cablePlane(model_.axis_points[i], b);
    const core::IdealPulleyCable cable = core::idealPulleyCable(plane, model_.pulley_radius_m);
    if (cable.ok)
    {
      j.row(i) << cable.direction.x() * plane.cos_beta, cable.direction.x() * plane.sin_beta,
          cable.direction.y();
    }
  }
  return j;
}

void PrintController::setSlack(int slack_cable, double gamma_error_rad, bool confident)
{
  slack_cable_ = slack_cable;
  slack_gamma_error_rad_ = gamma_error_rad;
  slack_confident_ = confident;
}

void PrintController::setFictiveHeight(double height_m, bool valid)
{
  if (valid && std::isfinite(height_m))
  {
    input_.fictive_height_m = height_m;
  }
}

ControllerCommand PrintController::onState(const StateSample& state, double now_s)
{
  state_ = state;
  have_state_ = true;
  input_.have_state = true;
  input_.state_stamp_s = state.stamp_s;
  input_.state_valid = state.valid;
  input_.fk_certified = state.fk_certified;
  input_.b_m = state.b_m;
  input_.free_length_m = state.free_length_m;
  return run(now_s, true);
}

ControllerCommand PrintController::onTick(double now_s) { return run(now_s, false); }

ControllerCommand PrintController::run(double now_s, bool new_state)
{
  ControllerCommand command;
  input_.now_s = now_s;
  input_.s_m = law_.tracker().unwrappedS_m();
  command.status = supervisor_.step(input_);
  const SupervisorOutput& s = command.status;
  command.valve_opening = s.valve_opening;
  command.new_stop = s.stop_reason != StopReason::kNone && s.stop_reason != last_stop_;
  stops_ += command.new_stop ? 1 : 0;
  last_stop_ = s.stop_reason;
  command.stops = stops_;
  if (s.start_curve)
  {
    law_.startAt(state_.b_m);
  }
  if (!s.move || !have_state_)
  {
    // Zero speed, and the next motion starts from rest under the acceleration limit.
    law_.resetMotion();
    last_command_s_ = now_s;
    return command;
  }
  if (!new_state)
  {
    // Motion is only commanded from a fresh state; between states the last command stands
    // (the driver's own timeout stops the drives if states stop coming).
    command.publish = false;
    return command;
  }
  ControlInput in;
  in.b_m = state_.b_m;
  in.inverse_jacobian = ideal_cables_ ? idealInverseJacobian(state_.b_m) : state_.inverse_jacobian;
  in.drum_radius_m = state_.drum_radius_m;
  // The slack term only with a cable named with confidence, and only the state's own.
  const bool slack_ok = slack_confident_ && slack_cable_ >= 0 && slack_cable_ == state_.slack_cable;
  in.slack_cable = slack_ok ? slack_cable_ : -1;
  in.slack_gamma_error_rad =
      slack_ok ? slack_gamma_error_rad_ : std::numeric_limits<double>::quiet_NaN();
  const double dt = last_command_s_ >= 0.0 ? std::max(1e-3, std::min(0.1, now_s - last_command_s_))
                                           : 0.01;
  last_command_s_ = now_s;
  command.control = s.follow_curve ? law_.update(in, s.speed_m_s, s.height_m, dt)
                                   : law_.updateToPoint(in, s.target_m, s.speed_m_s, dt);
  command.motor_rad_s = command.control.motor_rad_s;
  command.enable = true;
  command.stamp_s = state_.stamp_s;
  return command;
}

}  // namespace control
}  // namespace cdpr_printer
