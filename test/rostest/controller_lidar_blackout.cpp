// rostest: the lidars go dark while printing. The estimated state runs on the encoders and
// turns degraded (the controller prints on), then invalid: the controller stops with
// "invalid state" and steers with no invalid state (every command computed from one is
// zero).
#include "controller_fixture.h"

#include <map>

using cdpr_printer::CdprState;
using cdpr_printer::ControllerStatus;
using cdpr_printer::test::ControllerWatch;

TEST(ControllerLidarBlackout, DegradedThenInvalidThenStopped)
{
  ControllerWatch w;
  ASSERT_TRUE(w.waitForPrinting(5.0, 90.0));
  ASSERT_EQ(w.lastState()->status, CdprState::STATUS_OK) << w.lastState()->status_text;
  const double blackout_s = ::ros::Time::now().toSec();
  ASSERT_TRUE(w.inject("lidar_blackout", "", 0.0, false));
  ASSERT_TRUE(w.waitUntil(
      [&w]
      {
        const auto s = w.lastStatus();
        return s && s->stop_reason == "invalid state";
      },
      60.0))
      << "no stop for an invalid state: " << w.lastState()->status_text;
  ASSERT_TRUE(w.waitSim(2.0, 30.0));

  // The state's course: OK, degraded, invalid (each first time after the blackout).
  double degraded_s = -1.0, invalid_s = -1.0;
  uint64_t invalid_order = 0;
  for (const auto& s : w.states())
  {
    const double t = s.msg->header.stamp.toSec();
    if (t < blackout_s)
    {
      continue;
    }
    if (s.msg->status == CdprState::STATUS_DEGRADED && degraded_s < 0.0)
    {
      degraded_s = t;
    }
    if (s.msg->status == CdprState::STATUS_INVALID && invalid_s < 0.0)
    {
      invalid_s = t;
      invalid_order = s.order;
      EXPECT_FALSE(s.msg->valid);
      ROS_INFO("first invalid state: %s", s.msg->status_text.c_str());
    }
  }
  ROS_INFO("blackout at %.2f s: degraded at %.2f s, invalid at %.2f s (simulated)", blackout_s,
           degraded_s, invalid_s);
  ASSERT_GT(degraded_s, blackout_s) << "never degraded";
  ASSERT_GT(invalid_s, degraded_s) << "never invalid after degraded";

  // The controller: printing on while the state is degraded (a stop there may only be a
  // stale one, which a loaded machine causes), stopped for the invalid state.
  int printing_degraded = 0;
  double invalid_stop_s = -1.0;
  for (const auto& s : w.statuses())
  {
    const double t = s.msg->header.stamp.toSec();
    if (t > degraded_s && s.order < invalid_order)
    {
      printing_degraded += s.msg->phase == ControllerStatus::PHASE_PRINTING ? 1 : 0;
      if (s.msg->phase == ControllerStatus::PHASE_STOPPED)
      {
        EXPECT_EQ(s.msg->stop_reason, "stale state") << "at " << t << " s: " << s.msg->stop_text;
      }
    }
    if (s.order > invalid_order && s.msg->stop_reason == "invalid state" && invalid_stop_s < 0.0)
    {
      invalid_stop_s = t;
      EXPECT_EQ(s.msg->phase, ControllerStatus::PHASE_STOPPED);
      ROS_INFO("stopped at %.3f s: %s (%s)", t, s.msg->stop_reason.c_str(), s.msg->stop_text.c_str());
    }
  }
  EXPECT_GT(printing_degraded, 100) << "the controller should print on with a degraded state";
  ASSERT_GE(invalid_stop_s, 0.0) << "no stop for the invalid state";
  EXPECT_LE(invalid_stop_s - invalid_s, 0.5) << "the stop came late";
  // No motion command computed from an invalid state (commands carry their state's stamp).
  std::map<double, uint8_t> status_at;
  for (const auto& s : w.states())
  {
    status_at[s.msg->header.stamp.toSec()] = s.msg->status;
  }
  int moving_from_invalid = 0, matched = 0;
  for (const auto& c : w.commands())
  {
    const auto it = status_at.find(c.msg->header.stamp.toSec());
    if (ControllerWatch::nonZero(*c.msg) && it != status_at.end())
    {
      ++matched;
      moving_from_invalid += it->second == CdprState::STATUS_INVALID ? 1 : 0;
    }
  }
  EXPECT_GT(matched, 100);
  EXPECT_EQ(moving_from_invalid, 0);
  EXPECT_TRUE(w.inject("lidar_blackout", "", 0.0, true));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "controller_lidar_blackout_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
