// rostest: lidar blackout. While the lidars see nothing the state runs on the encoders: it is
// degraded after fix_degraded_age with a growing covariance, invalid after fix_invalid_age,
// never silently OK; once the lidars return the next fixes make it OK again.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/InjectFault.h>
#include <cdpr_printer/SimTruth.h>
#include <gtest/gtest.h>
#include <ros/ros.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <string>
#include <vector>

namespace
{
std::mutex g_mutex;
std::vector<cdpr_printer::CdprState::ConstPtr> g_states;
cdpr_printer::SimTruth::ConstPtr g_truth;

bool blackout(bool clear)
{
  cdpr_printer::InjectFault srv;
  srv.request.fault = "lidar_blackout";
  srv.request.target = "";  // all three lidars
  srv.request.clear = clear;
  return ::ros::service::call("/sim/inject_fault", srv) && srv.response.success;
}

cdpr_printer::CdprState::ConstPtr latest()
{
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_states.empty() ? nullptr : g_states.back();
}

double trace(const cdpr_printer::CdprState& s)
{
  return s.b_covariance[0] + s.b_covariance[4] + s.b_covariance[8];
}

TEST(KinematicsBlackout, EncodersOnlyThenDegradedThenInvalidThenBack)
{
  ::ros::NodeHandle nh;
  ::ros::Subscriber state_sub = nh.subscribe<cdpr_printer::CdprState>(
      "/cdpr/state", 100,
      [](const cdpr_printer::CdprState::ConstPtr& m)
      {
        std::lock_guard<std::mutex> lock(g_mutex);
        g_states.push_back(m);
      },
      ::ros::VoidConstPtr(), ::ros::TransportHints());
  ::ros::Subscriber truth_sub = nh.subscribe<cdpr_printer::SimTruth>(
      "/sim/truth", 10,
      [](const cdpr_printer::SimTruth::ConstPtr& m)
      {
        std::lock_guard<std::mutex> lock(g_mutex);
        g_truth = m;
      },
      ::ros::VoidConstPtr(), ::ros::TransportHints());
  ::ros::AsyncSpinner spinner(1);
  spinner.start();
  ASSERT_TRUE(::ros::service::waitForService("/sim/inject_fault", ::ros::Duration(30.0)));

  // Moving and OK for a while (radii updated, slack known).
  const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(60.0);
  while (::ros::ok() && ::ros::WallTime::now() < deadline)
  {
    const auto s = latest();
    if (s && s->status == cdpr_printer::CdprState::STATUS_OK && s->header.stamp.toSec() > 15.0)
    {
      break;
    }
    ::ros::WallDuration(0.05).sleep();
  }
  ASSERT_TRUE(latest() && latest()->status == cdpr_printer::CdprState::STATUS_OK)
      << (latest() ? latest()->status_text : "no state");
  ASSERT_TRUE(blackout(false));
  const double t_blackout = latest()->header.stamp.toSec();
  std::size_t first = 0;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    first = g_states.size();
  }
  // 13 s of simulated time without fixes (2.6 s of wall clock at 5x, with margin).
  const ::ros::WallTime end = ::ros::WallTime::now() + ::ros::WallDuration(20.0);
  while (::ros::ok() && ::ros::WallTime::now() < end &&
         latest()->header.stamp.toSec() < t_blackout + 13.0)
  {
    ::ros::WallDuration(0.05).sleep();
  }
  double degraded_at = NAN, invalid_at = NAN, cov_degraded = NAN, cov_invalid = NAN;
  double error_at_invalid = NAN;
  bool ok_after_degraded = false;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    for (std::size_t i = first; i < g_states.size(); ++i)
    {
      const auto& s = *g_states[i];
      // x-y and z fixes come from different lidars: the older decides.
      const double age = std::max(s.lidar_fix_age_s, s.height_fix_age_s);
      if (std::isnan(degraded_at) && s.status == cdpr_printer::CdprState::STATUS_DEGRADED &&
          s.status_text.find("silent") != std::string::npos)
      {
        degraded_at = age;
        cov_degraded = trace(s);
      }
      if (!std::isnan(degraded_at) && std::isnan(invalid_at) &&
          s.status == cdpr_printer::CdprState::STATUS_OK)
      {
        ok_after_degraded = true;
      }
      if (std::isnan(invalid_at) && s.status == cdpr_printer::CdprState::STATUS_INVALID)
      {
        invalid_at = age;
        cov_invalid = trace(s);
        EXPECT_NE(s.status_text.find("lost"), std::string::npos) << s.status_text;
        EXPECT_FALSE(s.valid);
      }
    }
    if (g_truth && !g_states.empty())
    {
      const auto& s = *g_states.back();
      error_at_invalid = std::sqrt(std::pow(s.b.x - g_truth->b.x, 2) +
                                   std::pow(s.b.y - g_truth->b.y, 2) +
                                   std::pow(s.b.z - g_truth->b.z, 2));
    }
  }
  std::printf("blackout: degraded at fix age %.2f s, invalid at %.2f s; sigma(B) %.1f -> %.1f mm; "
              "B off truth by %.1f mm after %.0f s on encoders\n",
              degraded_at, invalid_at, 1e3 * std::sqrt(cov_degraded), 1e3 * std::sqrt(cov_invalid),
              1e3 * error_at_invalid, latest()->lidar_fix_age_s);
  EXPECT_GT(degraded_at, 3.0);  // fix_degraded_age of config/estimation.yaml
  EXPECT_LT(degraded_at, 3.5);
  EXPECT_GT(invalid_at, 10.0);
  EXPECT_LT(invalid_at, 10.5);
  EXPECT_GT(cov_invalid, cov_degraded);
  EXPECT_FALSE(ok_after_degraded);

  // The lidars return: fixes re-anchor the state.
  ASSERT_TRUE(blackout(true));
  const double t_back = latest()->header.stamp.toSec();
  const ::ros::WallTime back_deadline = ::ros::WallTime::now() + ::ros::WallDuration(20.0);
  while (::ros::ok() && ::ros::WallTime::now() < back_deadline &&
         latest()->status != cdpr_printer::CdprState::STATUS_OK)
  {
    ::ros::WallDuration(0.05).sleep();
  }
  EXPECT_EQ(latest()->status, cdpr_printer::CdprState::STATUS_OK) << latest()->status_text;
  EXPECT_LT(latest()->header.stamp.toSec() - t_back, 5.0);
}
}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ::ros::init(argc, argv, "kinematics_blackout_test");
  return RUN_ALL_TESTS();
}
