// rostest: a drive's heartbeat stops while printing (sim/inject_fault heartbeat_loss). The
// winch driver's heartbeat consumer must latch the stop ("drive 2 heartbeat lost") at its
// machine-time latency: the heartbeat timeout (its wall length kept: x speed-up) after the
// last heartbeat, whatever the computer running the simulation is doing besides.
#include "controller_fixture.h"

#include "cdpr_printer/can/winch_driver_config.h"
#include "cdpr_printer/core/config.h"

using cdpr_printer::WinchState;
using cdpr_printer::test::ControllerWatch;

TEST(ControllerHeartbeatLoss, TheDriverLatchesAtTheHeartbeatTimeout)
{
  ::ros::NodeHandle pnh("~");
  double speedup = 1.0;
  std::string config_path;
  ASSERT_TRUE(pnh.getParam("speedup", speedup));
  ASSERT_TRUE(pnh.getParam("winch_driver_config", config_path));
  const cdpr_printer::can::WinchDriverConfig config = cdpr_printer::can::loadWinchDriverConfig(
      config_path,
      cdpr_printer::core::loadGeometryFile(cdpr_printer::core::configPath("geometry/reference.yaml")));
  const double timeout_s = config.heartbeat_timeout_s * std::max(1.0, speedup);

  ControllerWatch w;
  ASSERT_TRUE(w.waitForPrinting(5.0, 90.0));
  ASSERT_EQ(w.lastWinch()->safety, WinchState::SAFETY_ENABLED);
  const double injected_s = ::ros::Time::now().toSec();
  ASSERT_TRUE(w.inject("heartbeat_loss", "2", 0.0, false));
  ASSERT_TRUE(w.waitUntil([&w] { return w.lastWinch()->safety == WinchState::SAFETY_STOPPED; }, 60.0));
  ASSERT_TRUE(w.waitSim(1.0, 30.0));

  double latched_s = -1.0;
  for (const auto& s : w.winchStates())
  {
    if (s.msg->safety == WinchState::SAFETY_STOPPED && latched_s < 0.0)
    {
      latched_s = s.msg->header.stamp.toSec();
      EXPECT_EQ(s.msg->stop_reason, "drive 2 heartbeat lost");
    }
    if (latched_s >= 0.0)
    {
      EXPECT_EQ(s.msg->safety, WinchState::SAFETY_STOPPED) << "the latch let go";
    }
  }
  ASSERT_GE(latched_s, 0.0);
  ROS_INFO("heartbeat loss injected at %.3f s, driver latched at %.3f s (+%.3f s; timeout %.3f s, "
           "heartbeat period %.3f s)",
           injected_s, latched_s, latched_s - injected_s, timeout_s, config.drive_heartbeat_period_s);
  // Not before the timeout counted from the last heartbeat (at most one period before the
  // injection), not later than the timeout plus that period and a few SYNCs.
  EXPECT_GE(latched_s - injected_s, timeout_s - config.drive_heartbeat_period_s - 2 * config.sync_period_s);
  EXPECT_LE(latched_s - injected_s, timeout_s + config.drive_heartbeat_period_s + 5 * config.sync_period_s);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "controller_heartbeat_loss_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
