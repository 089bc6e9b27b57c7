// rostest: the light barrier stops the printer within one period and printing resumes after
// the hold time. Measured on what the controller publishes: after the barrier goes up, at
// most one non-zero /winch/command (one computed before the controller heard the barrier)
// and none computed from a state at or after the barrier's step; the stop reason in the
// status; the motors' measured speeds at zero while the barrier is interrupted; printing
// again once it has been clear for the hold time, not before.
#include "controller_fixture.h"

#include "cdpr_printer/control/print_controller.h"
#include "cdpr_printer/core/config.h"

using cdpr_printer::ControllerStatus;
using cdpr_printer::test::ControllerWatch;

namespace
{
// Speed of a motor at rest: the drives report 0.01 rpm steps, the motor's first-order loop
// has decayed from printing speed (~50 rad/s) in 0.15 s.
constexpr double kAtRest_rad_s = 0.05;
}  // namespace

TEST(ControllerLightBarrier, StopsWithinOnePeriodThenResumesAfterTheHold)
{
  const cdpr_printer::control::SupervisorConfig config =
      cdpr_printer::control::loadControllerConfigFile(cdpr_printer::core::configPath("controller.yaml"))
          .supervisor;
  const double hold_s = config.light_barrier_hold_s;
  ControllerWatch w;
  ASSERT_TRUE(w.waitForPrinting(5.0, 90.0));
  ASSERT_GT(ControllerWatch::maxAbsMotorSpeed(*w.lastWinch()), 1.0) << "the winches should turn";

  ASSERT_TRUE(w.inject("light_barrier", "", 0.0, false));
  ASSERT_TRUE(w.waitUntil(
      [&w]
      {
        const auto s = w.lastStatus();
        return s && s->stop_reason == "light barrier";
      },
      30.0));
  ASSERT_TRUE(w.waitSim(3.0, 30.0));
  ASSERT_TRUE(w.inject("light_barrier", "", 0.0, true));
  ASSERT_TRUE(w.waitUntil(
      [&w]
      {
        const auto s = w.lastStatus();
        return s && s->phase == ControllerStatus::PHASE_PRINTING;
      },
      60.0))
      << "printing did not resume: " << w.lastStatus()->state << " / " << w.lastStatus()->stop_text;
  ASSERT_TRUE(w.waitSim(3.0, 30.0));

  // The barrier's messages as received, and its step in simulated time from the truth.
  const auto barrier = w.barrier();
  std::size_t on = 0;
  while (on < barrier.size() && !barrier[on].msg->data)
  {
    ++on;
  }
  ASSERT_LT(on, barrier.size());
  std::size_t off = on;
  while (off < barrier.size() && barrier[off].msg->data)
  {
    ++off;
  }
  ASSERT_LT(off, barrier.size()) << "the barrier never cleared";
  double barrier_stamp_s = -1.0, clear_stamp_s = -1.0;
  for (const auto& t : w.truth())
  {
    if (t.msg->light_barrier_interrupted && barrier_stamp_s < 0.0)
    {
      barrier_stamp_s = t.msg->header.stamp.toSec();
    }
    if (!t.msg->light_barrier_interrupted && barrier_stamp_s >= 0.0 && clear_stamp_s < 0.0)
    {
      clear_stamp_s = t.msg->header.stamp.toSec();
    }
  }
  ASSERT_GE(barrier_stamp_s, 0.0);
  ASSERT_GT(clear_stamp_s, barrier_stamp_s);

  // Commands: non-zero ones received after the barrier message, and non-zero ones computed
  // from a state of the barrier's step or later, until it cleared.
  int after_message = 0, from_later_state = 0, zero_after = 0;
  for (const auto& c : w.commands())
  {
    if (c.order < barrier[on].order || c.order > barrier[off].order)
    {
      continue;
    }
    const bool moving = ControllerWatch::nonZero(*c.msg);
    after_message += moving ? 1 : 0;
    zero_after += moving ? 0 : 1;
    from_later_state += moving && c.msg->header.stamp.toSec() >= barrier_stamp_s - 1e-6 ? 1 : 0;
  }
  ROS_INFO("light barrier at %.3f s (simulated): %d non-zero commands received after its message, "
           "%d computed from a later state, %d zero commands",
           barrier_stamp_s, after_message, from_later_state, zero_after);
  EXPECT_LE(after_message, 1) << "zero speed must follow within one period";
  EXPECT_EQ(from_later_state, 0) << "a state after the barrier was steered with";
  EXPECT_GT(zero_after, 10);

  // The status says why, from the first stop on and for as long as the barrier is up.
  bool stopped = false;
  double resumed_s = -1.0;
  for (const auto& s : w.statuses())
  {
    if (s.order > barrier[on].order && s.order < barrier[off].order &&
        s.msg->phase == ControllerStatus::PHASE_STOPPED)
    {
      stopped = true;
      EXPECT_EQ(s.msg->stop_reason, "light barrier");
    }
    if (stopped && s.order < barrier[off].order)
    {
      EXPECT_EQ(s.msg->phase, ControllerStatus::PHASE_STOPPED) << "moved with the barrier up";
    }
    if (s.order > barrier[off].order && s.msg->phase == ControllerStatus::PHASE_PRINTING && resumed_s < 0.0)
    {
      resumed_s = s.msg->header.stamp.toSec();
      EXPECT_EQ(s.msg->last_stop_reason, "light barrier");
    }
    if (s.order > barrier[off].order && resumed_s < 0.0)
    {
      EXPECT_EQ(s.msg->phase, ControllerStatus::PHASE_STOPPED) << "resumed before the hold";
    }
  }
  EXPECT_TRUE(stopped);
  ASSERT_GT(resumed_s, 0.0);
  ROS_INFO("barrier cleared at %.3f s, printing again at %.3f s (hold %.1f s)", clear_stamp_s,
           resumed_s, hold_s);
  EXPECT_GE(resumed_s - clear_stamp_s, hold_s - 0.02);
  // Later only if a stale state (a loaded machine) stopped it again at the end of the hold.
  EXPECT_LE(resumed_s - clear_stamp_s, hold_s + config.state_fault_hold_s + 1.0);

  // The motors: at rest from shortly after the barrier until it cleared, turning again after.
  int at_rest = 0;
  double max_at_rest = 0.0, max_after = 0.0;
  for (const auto& s : w.winchStates())
  {
    const double t = s.msg->header.stamp.toSec();
    const double v = ControllerWatch::maxAbsMotorSpeed(*s.msg);
    if (t >= barrier_stamp_s + 0.5 && t < clear_stamp_s)
    {
      ++at_rest;
      max_at_rest = std::max(max_at_rest, v);
    }
    if (t > resumed_s + 2.0)
    {
      max_after = std::max(max_after, v);
    }
  }
  ROS_INFO("motor speeds: max %.4f rad/s over %d states with the barrier up, max %.2f rad/s after",
           max_at_rest, at_rest, max_after);
  EXPECT_GT(at_rest, 100);
  EXPECT_LT(max_at_rest, kAtRest_rad_s);
  EXPECT_GT(max_after, 1.0);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "controller_light_barrier_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
