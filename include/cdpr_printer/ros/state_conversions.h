// Messages of the estimation chain <-> the ROS-free estimation types (estimation/), in one
// place: /winch/state, /cdpr/lidar_pose, /cdpr/lidar_height, /cdpr/slack, /cdpr/state,
// /drum/cable_accel and the IK/FK services.
#ifndef CDPR_PRINTER_ROS_STATE_CONVERSIONS_H
#define CDPR_PRINTER_ROS_STATE_CONVERSIONS_H

#include <cdpr_printer/CableAccelerations.h>
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/HeightEstimate.h>
#include <cdpr_printer/IkSolution.h>
#include <cdpr_printer/SlackState.h>
#include <cdpr_printer/SolveFk.h>
#include <cdpr_printer/WinchState.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <geometry_msgs/TransformStamped.h>

#include <array>
#include <string>

#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/estimation/slack_detector.h"
#include "cdpr_printer/estimation/state_estimator.h"

namespace cdpr_printer
{
namespace ros_io
{
/// /winch/state -> encoder sample (motor angles in cable order; fresh when the SYNC was
/// complete and every drive answered). False, with a reason, unless it has 4 drives.
bool fromMsg(const WinchState& msg, estimation::WinchSample* out, std::string* error);

/// /cdpr/lidar_pose (x, y and the yaw of the drum; variances from the covariance's
/// diagonal). False, with a reason, for non-finite values.
bool fromMsg(const geometry_msgs::PoseWithCovarianceStamped& msg, estimation::PoseFix* out,
             std::string* error);
/// /cdpr/lidar_height (z of B). False for valid = false or non-finite values.
bool fromMsg(const HeightEstimate& msg, estimation::HeightFix* out, std::string* error);
/// /cdpr/slack -> what the state estimator uses.
estimation::SlackInput fromMsg(const SlackState& msg);

/// The state estimator's state -> /cdpr/state (arrays sized by the message, no allocation
/// beyond status_text).
void toMsg(const estimation::EstimatedState& state, const std::string& frame_id, CdprState* msg);
/// world -> drum: B and the yaw of the last lidar fix (the tilt is the IMU's business).
void toTransform(const estimation::EstimatedState& state, const std::string& frame_id,
                 const std::string& child_frame_id, geometry_msgs::TransformStamped* tf);

/// /drum/cable_accel -> the slack detector's sample.
void fromMsg(const CableAccelerations& msg,
             std::array<Eigen::Vector3d, core::kNumCables>* specific_force,
             estimation::CableFlags* valid);
/// What the slack detector needs of /cdpr/state: B, load, tensions, valid.
struct RobotStateForSlack
{
  double stamp_s = 0.0;
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double mass_kg = 0.0;
  core::CableArray tension_n{};
  bool valid = false;
};
RobotStateForSlack fromMsg(const CdprState& msg);
/// The slack detector's estimate -> /cdpr/slack, with the drum's environment.
void toMsg(const estimation::SlackEstimate& estimate, double temperature_c,
           double humidity_percent, SlackState* msg);

/// IK of every feasible triplet -> service answer.
void toMsg(const core::IkResult& ik, std::vector<IkSolution>* solutions);
/// FK -> service answer (forces only when converged).
void toMsg(const core::FkResult& fk, SolveFk::Response* response);

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_STATE_CONVERSIONS_H
