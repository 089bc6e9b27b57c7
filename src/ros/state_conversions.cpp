#include "cdpr_printer/ros/state_conversions.h"

#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace ros_io
{
namespace
{
bool finite3(double a, double b, double c)
{
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}

double yawOf(const geometry_msgs::Quaternion& q)
{
  return std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
}
}  // namespace

bool fromMsg(const WinchState& msg, estimation::WinchSample* out, std::string* error)
{
  if (msg.drives.size() != static_cast<std::size_t>(core::kNumCables))
  {
    *error = "winch state with " + std::to_string(msg.drives.size()) + " drives (need " +
             std::to_string(core::kNumCables) + ")";
    return false;
  }
  out->stamp_s = msg.header.stamp.toSec();
  out->sequence = msg.sync_sequence;
  out->fresh = msg.complete;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    out->motor_angle_rad[k] = msg.drives[k].motor_angle_rad;
    out->fresh = out->fresh && msg.drives[k].fresh;
  }
  return true;
}

bool fromMsg(const geometry_msgs::PoseWithCovarianceStamped& msg, estimation::PoseFix* out,
             std::string* error)
{
  const auto& p = msg.pose.pose.position;
  const auto& c = msg.pose.covariance;
  if (!finite3(p.x, p.y, msg.header.stamp.toSec()) || !finite3(c[0], c[7], 0.0) || c[0] < 0.0 ||
      c[7] < 0.0)
  {
    *error = "lidar pose with non-finite position or covariance";
    return false;
  }
  out->stamp_s = msg.header.stamp.toSec();
  out->x_m = p.x;
  out->y_m = p.y;
  out->var_x_m2 = c[0];
  out->var_y_m2 = c[7];
  out->yaw_rad = yawOf(msg.pose.pose.orientation);
  return true;
}

bool fromMsg(const HeightEstimate& msg, estimation::HeightFix* out, std::string* error)
{
  if (!msg.valid)
  {
    *error = "height estimate flagged invalid: " + msg.text;
    return false;
  }
  if (!finite3(msg.height_m, msg.variance_m2, msg.header.stamp.toSec()) || msg.variance_m2 < 0.0)
  {
    *error = "height estimate with non-finite height or variance";
    return false;
  }
  out->stamp_s = msg.header.stamp.toSec();
  out->z_m = msg.height_m;
  out->var_m2 = msg.variance_m2;
  return true;
}

estimation::SlackInput fromMsg(const SlackState& msg)
{
  estimation::SlackInput in;
  in.stamp_s = msg.header.stamp.toSec();
  in.slack_cable = msg.slack_cable;
  in.confident = msg.confident;
  in.from_accelerometers = msg.source == SlackState::SOURCE_ACCELEROMETERS;
  in.extra_length_m = msg.slack_extra_length_m;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    in.gamma_m_rad[k] = msg.gamma_m_rad[k];
    in.sensor_ok[k] = msg.sensor_ok[k];
  }
  return in;
}

void toMsg(const estimation::EstimatedState& s, const std::string& frame_id, CdprState* msg)
{
  msg->header.stamp.fromSec(s.stamp_s);
  msg->header.frame_id = frame_id;
  msg->status = s.status == estimation::StateStatus::kOk         ? CdprState::STATUS_OK
                : s.status == estimation::StateStatus::kDegraded ? CdprState::STATUS_DEGRADED
                                                                 : CdprState::STATUS_INVALID;
  msg->status_text = s.text.data();
  msg->valid = s.valid();
  msg->sequence = s.sequence;
  msg->b.x = s.robot.b_m.x();
  msg->b.y = s.robot.b_m.y();
  msg->b.z = s.robot.b_m.z();
  msg->b_velocity.x = s.b_velocity_m_s.x();
  msg->b_velocity.y = s.b_velocity_m_s.y();
  msg->b_velocity.z = s.b_velocity_m_s.z();
  msg->anchor_offset.x = s.anchor_offset_m.x();
  msg->anchor_offset.y = s.anchor_offset_m.y();
  msg->anchor_offset.z = s.anchor_offset_m.z();
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
    {
      msg->b_covariance[3 * r + c] = s.b_covariance_m2(r, c);
    }
  }
  msg->yaw_rad = s.yaw_rad;
  msg->load_mass_kg = s.load_mass_kg;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    msg->free_length_m[k] = s.free_length_m[k];
    msg->payout_m[k] = s.payout_m[k];
    msg->drum_radius_m[k] = s.drum_radius_m[k];
    msg->fx_n[k] = s.robot.fx_n[k];
    msg->fz_n[k] = s.robot.fz_n[k];
    msg->tension_n[k] = s.tension_n[k];
    for (int c = 0; c < 3; ++c)
    {
      msg->inverse_jacobian[3 * k + c] = s.inverse_jacobian(k, c);
    }
  }
  msg->slack_cable = static_cast<int8_t>(s.slack_cable);
  msg->slack_from_accelerometers = s.slack_from_accelerometers;
  msg->fk_certified = s.fk_certified;
  msg->fk_radius_m = s.fk_radius_m;
  msg->fk_time_us = s.fk_time_us;
  msg->fk_cpu_time_us = s.fk_cpu_time_us;
  msg->fk_uncertified_count = s.fk_uncertified_count;
  msg->lidar_fix_age_s = s.lidar_fix_age_s;
  msg->height_fix_age_s = s.height_fix_age_s;
}

void toTransform(const estimation::EstimatedState& s, const std::string& frame_id,
                 const std::string& child_frame_id, geometry_msgs::TransformStamped* tf)
{
  tf->header.stamp.fromSec(s.stamp_s);
  tf->header.frame_id = frame_id;
  tf->child_frame_id = child_frame_id;
  tf->transform.translation.x = s.robot.b_m.x();
  tf->transform.translation.y = s.robot.b_m.y();
  tf->transform.translation.z = s.robot.b_m.z();
  tf->transform.rotation.x = 0.0;
  tf->transform.rotation.y = 0.0;
  tf->transform.rotation.z = std::sin(0.5 * s.yaw_rad);
  tf->transform.rotation.w = std::cos(0.5 * s.yaw_rad);
}

void fromMsg(const CableAccelerations& msg,
             std::array<Eigen::Vector3d, core::kNumCables>* specific_force,
             estimation::CableFlags* valid)
{
  for (int k = 0; k < core::kNumCables; ++k)
  {
    const auto& f = msg.specific_force[k];
    (*specific_force)[k] = Eigen::Vector3d(f.x, f.y, f.z);
    (*valid)[k] = msg.valid[k];
  }
}

RobotStateForSlack fromMsg(const CdprState& msg)
{
  RobotStateForSlack s;
  s.stamp_s = msg.header.stamp.toSec();
  s.b = Eigen::Vector3d(msg.b.x, msg.b.y, msg.b.z);
  s.mass_kg = msg.load_mass_kg;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    s.tension_n[k] = msg.tension_n[k];
  }
  s.valid = msg.valid && msg.status != CdprState::STATUS_INVALID;
  return s;
}

void toMsg(const estimation::SlackEstimate& e, double temperature_c, double humidity_percent,
           SlackState* msg)
{
  msg->header.stamp.fromSec(e.stamp_s);
  using estimation::SlackSource;
  msg->source = e.source == SlackSource::kAccelerometers ? SlackState::SOURCE_ACCELEROMETERS
                : e.source == SlackSource::kFk           ? SlackState::SOURCE_FK
                                                         : SlackState::SOURCE_NONE;
  msg->slack_cable = static_cast<int8_t>(e.slack_cable);
  msg->confident = e.confident;
  msg->text = e.text;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    msg->gamma_t_rad[k] = e.gamma_t_rad[k];
    msg->gamma_m_rad[k] = e.gamma_m_rad[k];
    msg->gamma_error_rad[k] = e.gamma_error_rad[k];
    msg->sensor_ok[k] = e.sensor_ok[k];
    msg->vibration_rms_m_s2[k] = e.vibration[k].rms_m_s2;
    msg->vibration_frequency_hz[k] = e.vibration[k].dominant_frequency_hz;
    msg->taut_fraction[k] = e.taut_fraction[k];
  }
  msg->slack_extra_length_m = e.extra_length_m;
  msg->temperature_c = temperature_c;
  msg->humidity_percent = humidity_percent;
}

void toMsg(const core::IkResult& ik, std::vector<IkSolution>* solutions)
{
  solutions->clear();
  for (int s = 0; s < ik.count; ++s)
  {
    IkSolution out;
    const core::TripletIkSolution& sol = ik.solutions[s];
    for (int j = 0; j < 3; ++j)
    {
      out.taut[j] = static_cast<uint8_t>(sol.taut[j]);
      out.free_length_m[j] = sol.cables[j].l0_m;
      out.fx_n[j] = sol.cables[j].fx_n;
      out.fz_n[j] = sol.cables[j].fz_n;
      out.alpha_rad[j] = sol.cables[j].alpha_rad;
      out.gamma_sensor_rad[j] = sol.cables[j].gamma_sensor_rad;
      out.payout_m[j] = sol.cables[j].payout_m;
    }
    solutions->push_back(out);
  }
}

void toMsg(const core::FkResult& fk, SolveFk::Response* response)
{
  const bool converged = fk.status == core::KinematicsStatus::kOk ||
                         fk.status == core::KinematicsStatus::kNotCertified ||
                         fk.status == core::KinematicsStatus::kOutsideWorkspace;
  response->success = fk.ok();
  response->message = fk.ok() ? "ok" : std::string(core::toString(fk.status)) + ": " + fk.message;
  response->certified = fk.certificate.certified;
  response->radius_m = fk.certificate.radius_m;
  response->iterations = fk.iterations;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  response->b.x = converged ? fk.state.b_m.x() : nan;
  response->b.y = converged ? fk.state.b_m.y() : nan;
  response->b.z = converged ? fk.state.b_m.z() : nan;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    // A result that did not converge carries no forces.
    response->fx_n[k] = converged ? fk.state.fx_n[k] : nan;
    response->fz_n[k] = converged ? fk.state.fz_n[k] : nan;
  }
}

}  // namespace ros_io
}  // namespace cdpr_printer
