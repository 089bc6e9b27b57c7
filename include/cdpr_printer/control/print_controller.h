// The controller of the printer as one ROS-free object: the print supervisor decides what
// to do, the velocity law turns it into motor speeds, from the estimated state and the
// facts the other nodes publish. The velocity_controller node only wires topics to it.
#ifndef CDPR_PRINTER_CONTROL_PRINT_CONTROLLER_H
#define CDPR_PRINTER_CONTROL_PRINT_CONTROLLER_H

#include "cdpr_printer/control/print_supervisor.h"
#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/control/velocity_controller.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/kinematics.h"

#include <array>
#include <cstdint>
#include <string>

namespace cdpr_printer
{
namespace control
{
/// config/controller.yaml: `velocity_controller:` and `supervisor:` sections.
struct ControllerConfig
{
  VelocityControllerConfig law;
  SupervisorConfig supervisor;
  /// Powder in the drum when the print starts (kg).
  double initial_powder_kg = 50.0;
};
/// Every key optional (the defaults above); present keys are checked (ConfigError).
ControllerConfig loadControllerConfigFile(const std::string& path);

/// One /cdpr/state, as the controller needs it.
struct StateSample
{
  double stamp_s = 0.0;
  bool valid = false;
  bool fk_certified = false;
  Eigen::Vector3d b_m = Eigen::Vector3d::Zero();
  core::CableArray free_length_m{};
  core::CableArray drum_radius_m{};
  Eigen::Matrix<double, core::kNumCables, 3> inverse_jacobian =
      Eigen::Matrix<double, core::kNumCables, 3>::Zero();
  int slack_cable = -1;
};

/// What goes out after a period.
struct ControllerCommand
{
  std::array<double, core::kNumCables> motor_rad_s{};
  /// false: the drives hold zero speed (not moving: stopped, finished, not started).
  bool enable = false;
  /// false: nothing new to send (between two states while moving).
  bool publish = true;
  /// Stamp of the state a motion command was computed from (the driver ages it against its
  /// own clock); 0 for a zero-speed command, which is never too old to apply.
  double stamp_s = 0.0;
  double valve_opening = 0.0;
  /// This period entered a stop, or a stop changed its reason (to be reported once).
  bool new_stop = false;
  /// Stops (and changes of a stop's reason) since the start.
  uint32_t stops = 0;
  SupervisorOutput status;
  ControlOutput control;
};

class PrintController
{
public:
  PrintController(const ControllerConfig& config, const core::Geometry& geometry,
                  const TrajectoryConfig& trajectory);

  // Facts from the other nodes (latest value wins).
  void setSlack(int slack_cable, double gamma_error_rad, bool confident);
  void setFictiveHeight(double height_m, bool valid);
  /// A message of the light barrier at `now_s` (its silence beyond the timeout stops too).
  void setLightBarrier(bool interrupted, double now_s)
  {
    input_.light_barrier_interrupted = interrupted;
    input_.light_barrier_stamp_s = now_s;
  }
  void setPoseConfirmed(bool confirmed) { input_.pose_confirmed = confirmed; }
  /// The winch driver's safety state: `stopped` (its latch), `enabled` (commands applied).
  void setDriver(bool stopped, bool enabled)
  {
    input_.driver_stopped = stopped;
    input_.driver_enabled = enabled;
  }

  /// A new estimated state: one period of the law.
  ControllerCommand onState(const StateSample& state, double now_s);
  /// No new state (a timer, or a safety fact such as the light barrier): re-checks the
  /// safety with the last state's age and commands zero speed when that stops the print.
  ControllerCommand onTick(double now_s);

  PrintSupervisor& supervisor() { return supervisor_; }
  const PrintSupervisor& supervisor() const { return supervisor_; }
  const Trajectory& trajectory() const { return trajectory_; }
  const TrajectoryConfig& trajectoryConfig() const { return trajectory_config_; }

private:
  ControllerCommand run(double now_s, bool new_state);
  /// J^-1 of straight cables at b (the ideal-cable ablation).
  Eigen::Matrix<double, core::kNumCables, 3> idealInverseJacobian(const Eigen::Vector3d& b) const;

  TrajectoryConfig trajectory_config_;
  Trajectory trajectory_;
  VelocityController law_;
  PrintSupervisor supervisor_;
  SupervisorInput input_;
  StateSample state_;
  bool have_state_ = false;
  double last_command_s_ = -1.0;
  int slack_cable_ = -1;
  double slack_gamma_error_rad_ = 0.0;
  bool slack_confident_ = false;
  StopReason last_stop_ = StopReason::kNone;
  uint32_t stops_ = 0;
  core::KinematicsModel model_;
  bool ideal_cables_ = false;
};

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_PRINT_CONTROLLER_H
