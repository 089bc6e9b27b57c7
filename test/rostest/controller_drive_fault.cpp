// rostest: a drive faults while printing. The winch driver latches its stop (every drive to
// zero); the controller stops with "winch driver stopped", says so in its status, commands
// zero from then on and does not resume by itself while the driver's stop stands.
#include "controller_fixture.h"

using cdpr_printer::ControllerStatus;
using cdpr_printer::WinchState;
using cdpr_printer::test::ControllerWatch;

namespace
{
constexpr double kAtRest_rad_s = 0.05;
}

TEST(ControllerDriveFault, TheDriverLatchesAndTheControllerStopsAndSaysWhy)
{
  ControllerWatch w;
  ASSERT_TRUE(w.waitForPrinting(5.0, 90.0));
  ASSERT_EQ(w.lastWinch()->safety, WinchState::SAFETY_ENABLED);
  ASSERT_GT(ControllerWatch::maxAbsMotorSpeed(*w.lastWinch()), 1.0) << "the winches should turn";
  ASSERT_TRUE(w.inject("drive_fault", "2", 0.0, false));
  ASSERT_TRUE(w.waitUntil(
      [&w]
      {
        const auto s = w.lastStatus();
        return s && s->stop_reason == "winch driver stopped";
      },
      60.0));
  ASSERT_TRUE(w.waitSim(3.0, 30.0));

  // The driver: latched, with its reason, from the first stopped state on.
  double latched_s = -1.0;
  uint64_t latched_order = 0;
  double at_rest_since_s = -1.0;
  for (const auto& s : w.winchStates())
  {
    const double t = s.msg->header.stamp.toSec();
    if (s.msg->safety == WinchState::SAFETY_STOPPED && latched_s < 0.0)
    {
      latched_s = t;
      latched_order = s.order;
      ROS_INFO("winch driver stopped at %.3f s: %s", t, s.msg->stop_reason.c_str());
      EXPECT_FALSE(s.msg->stop_reason.empty());
    }
    if (latched_s >= 0.0)
    {
      EXPECT_EQ(s.msg->safety, WinchState::SAFETY_STOPPED) << "the latch let go at " << t << " s";
      const double v = ControllerWatch::maxAbsMotorSpeed(*s.msg);
      if (v < kAtRest_rad_s && at_rest_since_s < 0.0)
      {
        at_rest_since_s = t;
      }
      if (at_rest_since_s >= 0.0)
      {
        EXPECT_LT(v, kAtRest_rad_s) << "a motor turned again at " << t << " s";
      }
    }
  }
  ASSERT_GE(latched_s, 0.0) << "the winch driver did not latch";
  ASSERT_GE(at_rest_since_s, 0.0) << "the motors never came to rest";
  ROS_INFO("motors at rest %.3f s after the latch", at_rest_since_s - latched_s);
  EXPECT_LE(at_rest_since_s - latched_s, 1.0);

  // The controller: stopped for the driver, saying so, and staying stopped.
  bool stopped = false;
  for (const auto& s : w.statuses())
  {
    if (s.order < latched_order)
    {
      continue;
    }
    if (s.msg->stop_reason == "winch driver stopped" && !stopped)
    {
      stopped = true;
      ROS_INFO("controller stopped %.3f s after the latch: %s (%s)",
               s.msg->header.stamp.toSec() - latched_s, s.msg->stop_reason.c_str(),
               s.msg->stop_text.c_str());
      EXPECT_LE(s.msg->header.stamp.toSec() - latched_s, 0.5);
    }
    if (stopped)
    {
      EXPECT_EQ(s.msg->phase, ControllerStatus::PHASE_STOPPED);
      EXPECT_EQ(s.msg->stop_reason, "winch driver stopped");
      EXPECT_NE(s.msg->stop_text.find("winch driver"), std::string::npos) << s.msg->stop_text;
      EXPECT_EQ(s.msg->valve_opening, 0.0);
    }
  }
  EXPECT_TRUE(stopped);
  // Its commands: none computed from a state of the latch's SYNC or later moves (the driver
  // publishes the latch before the estimator can turn that SYNC into a state).
  int moving_after_message = 0, moving_from_later_state = 0, zero = 0;
  for (const auto& c : w.commands())
  {
    if (c.order < latched_order)
    {
      continue;
    }
    const bool moving = ControllerWatch::nonZero(*c.msg);
    moving_after_message += moving ? 1 : 0;
    moving_from_later_state += moving && c.msg->header.stamp.toSec() >= latched_s - 1e-6 ? 1 : 0;
    zero += moving ? 0 : 1;
  }
  ROS_INFO("after the latch: %d non-zero commands received, %d computed from a later state, %d zero",
           moving_after_message, moving_from_later_state, zero);
  EXPECT_EQ(moving_from_later_state, 0);
  EXPECT_GT(zero, 10);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "controller_drive_fault_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
