// velocity_controller messages <-> the ROS-free control types.
#ifndef CDPR_PRINTER_ROS_CONTROL_CONVERSIONS_H
#define CDPR_PRINTER_ROS_CONTROL_CONVERSIONS_H

#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <cdpr_printer/SimTruth.h>
#include <cdpr_printer/WinchCommand.h>
#include <geometry_msgs/Quaternion.h>
#include <ros/time.h>

#include "cdpr_printer/control/print_controller.h"
#include "cdpr_printer/control/run_scorer.h"

namespace cdpr_printer
{
namespace ros_io
{
/// The controller's view of a /cdpr/state (stamp in seconds of the ROS clock).
control::StateSample fromMessage(const CdprState& msg);
/// PrintPhase -> ControllerStatus::PHASE_*.
uint8_t toPhaseConstant(control::PrintPhase phase);
/// Status of one period; `layers` and `curve_length_m` from the controller.
void toMessage(const control::ControllerCommand& command, int layers, double curve_length_m,
               const std::string& stop_text, ControllerStatus& msg);
/// Stamped with the state it comes from; a zero-speed command carries a zero stamp.
void toMessage(const control::ControllerCommand& command, WinchCommand& msg);

/// For scoring only: the simulator's truth and the estimate, as the run scorer takes them.
control::TruthSample toTruthSample(const SimTruth& msg);
control::EstimateSample toEstimateSample(const CdprState& msg);
/// Yaw of a drum orientation: angle about world z from world x to the horizontal
/// projection of the drum's x axis.
double drumYaw(const geometry_msgs::Quaternion& q);

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_CONTROL_CONVERSIONS_H
