// velocity_controller messages <-> the ROS-free control types.
#ifndef CDPR_PRINTER_ROS_CONTROL_CONVERSIONS_H
#define CDPR_PRINTER_ROS_CONTROL_CONVERSIONS_H

#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <cdpr_printer/SimTruth.h>
#include <cdpr_printer/WinchCommand.h>
#include <diagnostic_updater/DiagnosticStatusWrapper.h>
#include <geometry_msgs/Quaternion.h>
#include <ros/node_handle.h>
#include <std_srvs/Trigger.h>
#include <ros/time.h>

#include "cdpr_printer/control/print_controller.h"
#include "cdpr_printer/referee/run_scorer.h"
#include "cdpr_printer/control/controller_timing.h"

#include <functional>
#include <string>

namespace cdpr_printer
{
namespace ros_io
{
/// The controller's configuration: the file of ~config (default config/controller.yaml),
/// ~layers (0: the file's) over it, and the stale-state and light-barrier limits stretched by ~time_scale
/// (machine s per wall s) so that it keeps its wall-clock length against an accelerated
/// simulator, as the winch driver's loss detection does.
control::ControllerConfig loadControllerParams(const ::ros::NodeHandle& pnh);
/// The controller's timing: the states come every ~state_period (default 0.01 s, the SYNC
/// period) of machine time, so every state_period / ~time_scale of wall time; statistics
/// over the last ~timing_window commands.
control::ControllerTiming controllerTimingParams(const ::ros::NodeHandle& pnh);
/// The trajectory checks, ~min_self_intersections relaxing the artist's constraint (tests).
control::TrajectoryChecks trajectoryChecksParams(const ::ros::NodeHandle& pnh);
/// The controller's view of a /cdpr/state (stamp in seconds of the ROS clock).
control::StateSample fromMessage(const CdprState& msg);
/// Calls the std_srvs/Trigger service `name` on a thread of its own, so that a callback never
/// waits for another node; `done(success, message)`, if given, runs on that thread.
void callTriggerAsync(const std::string& name,
                      std::function<void(bool success, const std::string& message)> done = nullptr);
/// PrintPhase -> ControllerStatus::PHASE_*.
uint8_t toPhaseConstant(control::PrintPhase phase);
/// Status of one period; `layers` and `curve_length_m` from the controller.
void toMessage(const control::ControllerCommand& command, int layers, double curve_length_m,
               const std::string& stop_text, ControllerStatus& msg);
/// The controller's timing as diagnostics values (ms): latency and period jitter over the
/// window (p50 / p99 / max), samples in it, the largest latency since the start.
void addTimingDiagnostics(const control::ControllerTiming& timing,
                          diagnostic_updater::DiagnosticStatusWrapper& stat);
/// Stamped with the state it comes from; a zero-speed command carries a zero stamp.
void toMessage(const control::ControllerCommand& command, WinchCommand& msg);

/// For scoring only: the simulator's truth and the estimate, as the run scorer takes them.
referee::TruthSample toTruthSample(const SimTruth& msg);
referee::EstimateSample toEstimateSample(const CdprState& msg);
/// Yaw of a drum orientation: angle about world z from world x to the horizontal
/// projection of the drum's x axis.
double drumYaw(const geometry_msgs::Quaternion& q);

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_CONTROL_CONVERSIONS_H
