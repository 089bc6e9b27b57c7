// winch_driver messages <-> the ROS-free winch drive types, and the driver's parameters.
#ifndef CDPR_PRINTER_ROS_WINCH_CONVERSIONS_H
#define CDPR_PRINTER_ROS_WINCH_CONVERSIONS_H

#include <cdpr_printer/WinchCommand.h>
#include <cdpr_printer/WinchState.h>
#include <ros/node_handle.h>
#include <ros/time.h>

#include <array>
#include <string>

#include "cdpr_printer/can/winch_driver_config.h"
#include "cdpr_printer/can/winch_drives.h"
#include "cdpr_printer/core/config.h"

namespace cdpr_printer
{
namespace ros_io
{
/// Fills `msg` (reusing its drive array: no allocation once sized) from a cycle.
void toMessage(const can::CycleState& state, const ::ros::Time& stamp, WinchState& msg);

/// Drive states of a message back into core types (for consumers of /winch/state).
/// Returns false (with a reason) when the message has more drives than kMaxDrives.
bool fromMessage(const WinchState& msg, can::CycleState& state, std::string* error = nullptr);

/// A /winch/command as the master takes it. The velocities are passed as sent, NaN
/// included: the master's validator is the only one (it zeroes the drives at once on a bad
/// or stale command, the same in the lockstep run), so nothing is dropped before it sees it.
struct MotorCommand
{
  std::array<double, core::kNumCables> velocities_rad_s{};
  bool enable = false;
  /// Age at `now` in ROS time (simulated time under a simulator); 0 when unstamped.
  double age_s = 0.0;
};
void fromMessage(const WinchCommand& msg, const ::ros::Time& now, MotorCommand& command);

/// The driver's configuration: ~config (YAML, required) with the machine numbers of
/// ~geometry (default: the shipped reference geometry), overridden by ~bus and
/// ~enable_on_start when set. Validated; throws core::ConfigError.
can::WinchDriverConfig loadWinchDriverParameters(const ::ros::NodeHandle& private_nh);

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_WINCH_CONVERSIONS_H
