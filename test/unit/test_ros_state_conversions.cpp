// Conversions of the estimation chain's messages: every field, round trips where both
// directions exist, and the refusals (wrong drive count, non-finite fixes, invalid heights).
#include "cdpr_printer/ros/state_conversions.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cdpr_printer;
namespace est = cdpr_printer::estimation;

TEST(StateConversions, WinchStateToSample)
{
  WinchState msg;
  std::string error;
  est::WinchSample sample;
  msg.drives.resize(3);
  EXPECT_FALSE(ros_io::fromMsg(msg, &sample, &error));
  EXPECT_NE(error.find("3 drives"), std::string::npos) << error;
  msg.drives.resize(4);
  msg.header.stamp.fromSec(12.34);
  msg.sync_sequence = 1234;
  msg.complete = true;
  for (int k = 0; k < 4; ++k)
  {
    msg.drives[k].motor_angle_rad = 10.0 * k + 0.5;
    msg.drives[k].fresh = true;
  }
  ASSERT_TRUE(ros_io::fromMsg(msg, &sample, &error));
  EXPECT_DOUBLE_EQ(sample.stamp_s, 12.34);
  EXPECT_EQ(sample.sequence, 1234u);
  EXPECT_TRUE(sample.fresh);
  EXPECT_DOUBLE_EQ(sample.motor_angle_rad[3], 30.5);
  msg.drives[2].fresh = false;
  ASSERT_TRUE(ros_io::fromMsg(msg, &sample, &error));
  EXPECT_FALSE(sample.fresh);
  msg.drives[2].fresh = true;
  msg.complete = false;
  ASSERT_TRUE(ros_io::fromMsg(msg, &sample, &error));
  EXPECT_FALSE(sample.fresh);
}

TEST(StateConversions, LidarPoseAndHeight)
{
  geometry_msgs::PoseWithCovarianceStamped pose;
  pose.header.stamp.fromSec(5.0);
  pose.pose.pose.position.x = 0.25;
  pose.pose.pose.position.y = -0.5;
  const double yaw = 0.3;
  pose.pose.pose.orientation.z = std::sin(yaw / 2);
  pose.pose.pose.orientation.w = std::cos(yaw / 2);
  pose.pose.covariance[0] = 4e-6;
  pose.pose.covariance[7] = 9e-6;
  est::PoseFix fix;
  std::string error;
  ASSERT_TRUE(ros_io::fromMsg(pose, &fix, &error)) << error;
  EXPECT_DOUBLE_EQ(fix.stamp_s, 5.0);
  EXPECT_DOUBLE_EQ(fix.x_m, 0.25);
  EXPECT_DOUBLE_EQ(fix.y_m, -0.5);
  EXPECT_DOUBLE_EQ(fix.var_x_m2, 4e-6);
  EXPECT_DOUBLE_EQ(fix.var_y_m2, 9e-6);
  EXPECT_NEAR(fix.yaw_rad, yaw, 1e-12);
  pose.pose.pose.position.x = NAN;
  EXPECT_FALSE(ros_io::fromMsg(pose, &fix, &error));
  pose.pose.pose.position.x = 0.25;
  pose.pose.covariance[7] = -1.0;
  EXPECT_FALSE(ros_io::fromMsg(pose, &fix, &error));

  HeightEstimate h;
  h.header.stamp.fromSec(6.0);
  h.height_m = 1.1;
  h.variance_m2 = 4e-6;
  h.valid = true;
  est::HeightFix hf;
  ASSERT_TRUE(ros_io::fromMsg(h, &hf, &error));
  EXPECT_DOUBLE_EQ(hf.stamp_s, 6.0);
  EXPECT_DOUBLE_EQ(hf.z_m, 1.1);
  EXPECT_DOUBLE_EQ(hf.var_m2, 4e-6);
  h.valid = false;
  h.text = "no floor";
  EXPECT_FALSE(ros_io::fromMsg(h, &hf, &error));
  EXPECT_NE(error.find("no floor"), std::string::npos);
  h.valid = true;
  h.height_m = INFINITY;
  EXPECT_FALSE(ros_io::fromMsg(h, &hf, &error));
}

TEST(StateConversions, SlackEstimateRoundTripsThroughTheMessage)
{
  est::SlackEstimate e;
  e.stamp_s = 7.5;
  e.source = est::SlackSource::kAccelerometers;
  e.slack_cable = 2;
  e.confident = true;
  e.text = "slack cable from the accelerometers";
  for (int k = 0; k < 4; ++k)
  {
    e.gamma_t_rad[k] = 0.7 + 0.01 * k;
    e.gamma_m_rad[k] = 0.69 + 0.01 * k;
    e.gamma_error_rad[k] = 0.01;
    e.sensor_ok[k] = k != 1;
    e.vibration[k].rms_m_s2 = 0.1 * k;
    e.vibration[k].dominant_frequency_hz = 30.0 + k;
    e.taut_fraction[k] = 0.25 * k;
  }
  e.extra_length_m = 0.012;
  SlackState msg;
  ros_io::toMsg(e, 21.5, 40.0, &msg);
  EXPECT_EQ(msg.source, SlackState::SOURCE_ACCELEROMETERS);
  EXPECT_EQ(msg.slack_cable, 2);
  EXPECT_TRUE(msg.confident);
  EXPECT_EQ(msg.text, e.text);
  EXPECT_DOUBLE_EQ(msg.slack_extra_length_m, 0.012);
  EXPECT_DOUBLE_EQ(msg.temperature_c, 21.5);
  EXPECT_DOUBLE_EQ(msg.humidity_percent, 40.0);
  EXPECT_DOUBLE_EQ(msg.vibration_frequency_hz[3], 33.0);
  EXPECT_DOUBLE_EQ(msg.taut_fraction[2], 0.5);
  EXPECT_FALSE(msg.sensor_ok[1]);
  const est::SlackInput in = ros_io::fromMsg(msg);
  EXPECT_DOUBLE_EQ(in.stamp_s, 7.5);
  EXPECT_EQ(in.slack_cable, 2);
  EXPECT_TRUE(in.confident);
  EXPECT_TRUE(in.from_accelerometers);
  EXPECT_DOUBLE_EQ(in.extra_length_m, 0.012);
  for (int k = 0; k < 4; ++k)
  {
    EXPECT_DOUBLE_EQ(in.gamma_m_rad[k], e.gamma_m_rad[k]);
    EXPECT_EQ(in.sensor_ok[k], e.sensor_ok[k]);
  }
  e.source = est::SlackSource::kFk;
  ros_io::toMsg(e, 0, 0, &msg);
  EXPECT_EQ(msg.source, SlackState::SOURCE_FK);
  EXPECT_FALSE(ros_io::fromMsg(msg).from_accelerometers);
  e.source = est::SlackSource::kNone;
  ros_io::toMsg(e, 0, 0, &msg);
  EXPECT_EQ(msg.source, SlackState::SOURCE_NONE);
}

TEST(StateConversions, EstimatedStateToCdprStateAndBack)
{
  est::EstimatedState s;
  s.stamp_s = 9.25;
  s.sequence = 925;
  s.status = est::StateStatus::kDegraded;
  std::snprintf(s.text.data(), s.text.size(), "lidar x-y silent for 3.0 s (encoders only)");
  s.robot.b_m = Eigen::Vector3d(0.1, 0.2, 1.3);
  s.b_velocity_m_s = Eigen::Vector3d(0.03, 0.0, -0.001);
  s.b_covariance_m2 << 1, 2, 3, 4, 5, 6, 7, 8, 9;
  s.yaw_rad = 0.02;
  s.load_mass_kg = 55.0;
  for (int k = 0; k < 4; ++k)
  {
    s.free_length_m[k] = 4.0 + k;
    s.payout_m[k] = 8.0 + k;
    s.drum_radius_m[k] = 0.06 + 0.001 * k;
    s.robot.fx_n[k] = 300.0 + k;
    s.robot.fz_n[k] = -200.0 - k;
    s.tension_n[k] = 360.0 + k;
    s.inverse_jacobian.row(k) = Eigen::Vector3d(k, k + 0.5, -k);
  }
  s.slack_cable = 1;
  s.slack_from_accelerometers = true;
  s.fk_certified = true;
  s.fk_radius_m = 1e-12;
  s.fk_time_us = 9.0;
  s.fk_uncertified_count = 0;
  s.lidar_fix_age_s = 3.0;
  s.height_fix_age_s = 2.0;
  CdprState msg;
  ros_io::toMsg(s, "world", &msg);
  EXPECT_EQ(msg.header.frame_id, "world");
  EXPECT_DOUBLE_EQ(msg.header.stamp.toSec(), 9.25);
  EXPECT_EQ(msg.status, CdprState::STATUS_DEGRADED);
  EXPECT_TRUE(msg.valid);
  EXPECT_EQ(msg.status_text, s.text.data());
  EXPECT_EQ(msg.sequence, 925u);
  EXPECT_DOUBLE_EQ(msg.b.z, 1.3);
  EXPECT_DOUBLE_EQ(msg.b_velocity.x, 0.03);
  EXPECT_DOUBLE_EQ(msg.b_covariance[5], 6.0);  // row-major
  EXPECT_DOUBLE_EQ(msg.inverse_jacobian[3 * 2 + 1], 2.5);
  EXPECT_DOUBLE_EQ(msg.drum_radius_m[3], 0.063);
  EXPECT_DOUBLE_EQ(msg.fz_n[2], -202.0);
  EXPECT_EQ(msg.slack_cable, 1);
  EXPECT_TRUE(msg.slack_from_accelerometers);
  EXPECT_TRUE(msg.fk_certified);
  EXPECT_DOUBLE_EQ(msg.lidar_fix_age_s, 3.0);
  // What the slack detector takes back from it.
  const ros_io::RobotStateForSlack r = ros_io::fromMsg(msg);
  EXPECT_DOUBLE_EQ(r.stamp_s, 9.25);
  EXPECT_EQ(r.b, s.robot.b_m);
  EXPECT_DOUBLE_EQ(r.mass_kg, 55.0);
  EXPECT_DOUBLE_EQ(r.tension_n[3], 363.0);
  EXPECT_TRUE(r.valid);
  s.status = est::StateStatus::kInvalid;
  ros_io::toMsg(s, "world", &msg);
  EXPECT_FALSE(msg.valid);
  EXPECT_FALSE(ros_io::fromMsg(msg).valid);
  // tf: B and the yaw.
  geometry_msgs::TransformStamped tf;
  ros_io::toTransform(s, "world", "drum", &tf);
  EXPECT_EQ(tf.child_frame_id, "drum");
  EXPECT_DOUBLE_EQ(tf.transform.translation.y, 0.2);
  EXPECT_NEAR(2.0 * std::atan2(tf.transform.rotation.z, tf.transform.rotation.w), 0.02, 1e-12);
}

TEST(StateConversions, CableAccelerationsAndServiceAnswers)
{
  CableAccelerations a;
  for (int k = 0; k < 4; ++k)
  {
    a.specific_force[k].x = k;
    a.specific_force[k].y = 2 * k;
    a.specific_force[k].z = 9.81;
    a.valid[k] = k != 2;
  }
  std::array<Eigen::Vector3d, 4> f;
  est::CableFlags valid;
  ros_io::fromMsg(a, &f, &valid);
  EXPECT_EQ(f[3], Eigen::Vector3d(3, 6, 9.81));
  EXPECT_FALSE(valid[2]);
  EXPECT_TRUE(valid[1]);

  core::IkResult ik;
  ik.count = 1;
  ik.solutions[0].taut = {0, 1, 3};
  ik.solutions[0].cables[2].l0_m = 4.2;
  ik.solutions[0].cables[2].payout_m = 8.1;
  std::vector<IkSolution> out;
  ros_io::toMsg(ik, &out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].taut[2], 3);
  EXPECT_DOUBLE_EQ(out[0].free_length_m[2], 4.2);
  EXPECT_DOUBLE_EQ(out[0].payout_m[2], 8.1);

  core::FkResult fk;
  fk.status = core::KinematicsStatus::kNoConvergence;
  fk.message = "diverged";
  fk.state.fx_n[0] = 123.0;
  SolveFk::Response res;
  ros_io::toMsg(fk, &res);
  EXPECT_FALSE(res.success);
  EXPECT_NE(res.message.find("diverged"), std::string::npos);
  EXPECT_TRUE(std::isnan(res.fx_n[0]));  // no forces from a start guess
  fk.status = core::KinematicsStatus::kOk;
  fk.certificate.certified = true;
  fk.certificate.radius_m = 1e-9;
  fk.state.b_m = Eigen::Vector3d(0.1, 0.2, 0.3);
  ros_io::toMsg(fk, &res);
  EXPECT_TRUE(res.success);
  EXPECT_TRUE(res.certified);
  EXPECT_DOUBLE_EQ(res.fx_n[0], 123.0);
  EXPECT_DOUBLE_EQ(res.b.z, 0.3);
}
