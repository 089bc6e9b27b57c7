// rostest: a failed cable accelerometer. On the slack cable the detector cannot tell any more:
// it falls back to the FK forces, says so and is not confident, and the state estimator
// reports slack detection lost. On a taut cable the three others still see the slack one.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/InjectFault.h>
#include <cdpr_printer/SlackState.h>
#include <gtest/gtest.h>
#include <ros/ros.h>

#include <cmath>
#include <functional>
#include <mutex>
#include <string>

namespace
{
std::mutex g_mutex;
cdpr_printer::SlackState::ConstPtr g_slack;
cdpr_printer::CdprState::ConstPtr g_state;

/// Waits (wall clock) until `done` holds on the latest messages.
bool waitFor(const std::function<bool()>& done, double wall_s)
{
  const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(wall_s);
  while (::ros::ok() && ::ros::WallTime::now() < deadline)
  {
    {
      std::lock_guard<std::mutex> lock(g_mutex);
      if (g_slack && g_state && done())
      {
        return true;
      }
    }
    ::ros::WallDuration(0.02).sleep();
  }
  return false;
}

bool inject(int cable, bool clear)
{
  cdpr_printer::InjectFault srv;
  srv.request.fault = "cable_sensor_failure";
  srv.request.target = std::to_string(cable);
  srv.request.clear = clear;
  return ::ros::service::call("/sim/inject_fault", srv) && srv.response.success;
}

bool confidentOnCable3()
{
  return g_slack->source == cdpr_printer::SlackState::SOURCE_ACCELEROMETERS &&
         g_slack->confident && g_slack->slack_cable == 3 && g_slack->sensor_ok[3];
}

TEST(SlackDetector, FailedSensorFallsBackToTheForcesAndIsReported)
{
  ::ros::NodeHandle nh;
  ::ros::Subscriber slack_sub = nh.subscribe<cdpr_printer::SlackState>(
      "/cdpr/slack", 10,
      [](const cdpr_printer::SlackState::ConstPtr& m)
      {
        std::lock_guard<std::mutex> lock(g_mutex);
        g_slack = m;
      },
      ::ros::VoidConstPtr(), ::ros::TransportHints());
  ::ros::Subscriber state_sub = nh.subscribe<cdpr_printer::CdprState>(
      "/cdpr/state", 10,
      [](const cdpr_printer::CdprState::ConstPtr& m)
      {
        std::lock_guard<std::mutex> lock(g_mutex);
        g_state = m;
      },
      ::ros::VoidConstPtr(), ::ros::TransportHints());
  ::ros::AsyncSpinner spinner(1);
  spinner.start();
  ASSERT_TRUE(::ros::service::waitForService("/sim/inject_fault", ::ros::Duration(30.0)));

  // All sensors working: cable 3 (2 cm of extra length at start) is seen and measured.
  ASSERT_TRUE(waitFor(
      [] { return confidentOnCable3() && g_state->status == cdpr_printer::CdprState::STATUS_OK; },
      40.0))
      << (g_slack ? g_slack->text : "no /cdpr/slack") << " / "
      << (g_state ? g_state->status_text : "no /cdpr/state");
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    EXPECT_NEAR(g_slack->slack_extra_length_m, 0.02, 0.006);
    EXPECT_TRUE(std::isfinite(g_slack->temperature_c));
    EXPECT_TRUE(std::isfinite(g_slack->humidity_percent));
    EXPECT_GT(g_slack->taut_fraction[0], 0.9);
    EXPECT_LT(g_slack->taut_fraction[3], 0.5);
    EXPECT_TRUE(g_state->slack_from_accelerometers);
  }
  ASSERT_TRUE(waitFor([] { return g_slack->vibration_frequency_hz[0] > 0.0; }, 10.0));

  // The slack cable's sensor fails: nothing confident, the FK's least loaded cable instead.
  ASSERT_TRUE(inject(3, false));
  ASSERT_TRUE(waitFor([] { return !g_slack->sensor_ok[3]; }, 10.0));
  ASSERT_TRUE(waitFor(
      [] { return g_state->status == cdpr_printer::CdprState::STATUS_DEGRADED; }, 10.0))
      << g_state->status_text;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    EXPECT_EQ(g_slack->source, cdpr_printer::SlackState::SOURCE_FK);
    EXPECT_FALSE(g_slack->confident);
    EXPECT_EQ(g_slack->slack_cable, 3);
    EXPECT_TRUE(std::isnan(g_slack->slack_extra_length_m));
    EXPECT_NE(g_slack->text.find("sensor failed"), std::string::npos) << g_slack->text;
    EXPECT_NE(g_state->status_text.find("slack detection lost"), std::string::npos)
        << g_state->status_text;
    EXPECT_FALSE(g_state->slack_from_accelerometers);
    EXPECT_EQ(g_state->slack_cable, 3);  // the least loaded cable of the FK
    EXPECT_TRUE(g_state->valid);
  }

  // Repaired: trusted again once its low-pass settled.
  ASSERT_TRUE(inject(3, true));
  ASSERT_TRUE(waitFor(
      [] { return confidentOnCable3() && g_state->status == cdpr_printer::CdprState::STATUS_OK; },
      20.0))
      << g_slack->text << " / " << g_state->status_text;

  // A taut cable's sensor fails: the three others still see cable 3 clearly.
  ASSERT_TRUE(inject(0, false));
  ASSERT_TRUE(waitFor([] { return !g_slack->sensor_ok[0]; }, 10.0));
  ::ros::WallDuration(1.0).sleep();
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    EXPECT_EQ(g_slack->source, cdpr_printer::SlackState::SOURCE_ACCELEROMETERS);
    EXPECT_TRUE(g_slack->confident);
    EXPECT_EQ(g_slack->slack_cable, 3);
    EXPECT_NE(g_slack->text.find("some sensors failed"), std::string::npos) << g_slack->text;
  }
  ASSERT_TRUE(inject(0, true));
}
}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ::ros::init(argc, argv, "slack_detector_test");
  return RUN_ALL_TESTS();
}
