// rostest: winch_driver with cdpr_drive_sim on cdpr_can_hub, all separate processes.
// One sequence (the processes keep their state between steps): boot -> enable -> follow a
// command -> command timeout -> drive fault -> stop -> recover -> enable -> bus-off -> recover
// -> enable -> a nonsense command rejected -> disable.
#include <diagnostic_msgs/DiagnosticArray.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <cstdlib>
#include <functional>
#include <limits>
#include <mutex>

#include "cdpr_printer/WinchCommand.h"
#include "cdpr_printer/WinchState.h"
#include "cdpr_printer/can/can_hub.h"
#include "cdpr_printer/can/canopen.h"
#include "cdpr_printer/sim/drive_simulator.h"
#include "cdpr_printer/can/unix_can_bus.h"

using cdpr_printer::WinchCommand;
using cdpr_printer::WinchState;
namespace can = cdpr_printer::can;

namespace
{
std::mutex g_mutex;
WinchState g_state;
int g_states = 0;
bool g_diagnostics = false;
uint64_t g_rejected_commands = 0;
std::string g_last_rejection;

void onState(const WinchState::ConstPtr& msg)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_state = *msg;
  g_states++;
}

void onDiagnostics(const diagnostic_msgs::DiagnosticArray::ConstPtr& msg)
{
  for (const auto& s : msg->status)
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    if (s.name.find("drive 1") != std::string::npos)
      g_diagnostics = true;
    if (s.name.find("bus") != std::string::npos)
      for (const auto& kv : s.values)
      {
        if (kv.key == "rejected commands")
          g_rejected_commands = std::strtoull(kv.value.c_str(), nullptr, 10);
        if (kv.key == "last rejected command")
          g_last_rejection = kv.value;
      }
  }
}

WinchState state()
{
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_state;
}

bool waitFor(const std::function<bool()>& condition, double timeout_s)
{
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (ros::WallTime::now() < end && ros::ok())
  {
    {
      if (condition())
        return true;
    }
    ros::WallDuration(0.005).sleep();
  }
  return condition();
}

bool waitSafety(uint8_t safety, double timeout_s)
{
  return waitFor([&] { return state().safety == safety && !state().drives.empty(); }, timeout_s);
}

bool call(const std::string& name, std::string* message = nullptr)
{
  std_srvs::Trigger t;
  if (!ros::service::waitForService(name, ros::Duration(5.0)) || !ros::service::call(name, t))
    return false;
  if (message)
    *message = t.response.message;
  return t.response.success;
}

/// Publishes the same command at 100 Hz for duration_s.
void command(ros::Publisher& pub, double v, double duration_s, bool enable = true)
{
  WinchCommand c;
  for (auto& x : c.motor_velocity_rad_s)
    x = v;
  c.enable = enable;
  const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(duration_s);
  while (ros::WallTime::now() < end)
  {
    c.header.stamp = ros::Time::now();
    pub.publish(c);
    ros::WallDuration(0.01).sleep();
  }
}
}  // namespace

TEST(WinchDriverRostest, BootEnableFollowTimeoutFaultRecoverBusOff)
{
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  std::string bus_path;
  ASSERT_TRUE(pnh.getParam("bus_path", bus_path));
  ros::Subscriber sub = nh.subscribe("winch/state", 50, onState);
  ros::Subscriber diag = nh.subscribe("/diagnostics", 10, onDiagnostics);
  ros::Publisher pub = nh.advertise<WinchCommand>("winch/command", 10);

  // 1. Boot and configuration of the four drives.
  ASSERT_TRUE(waitSafety(WinchState::SAFETY_READY, 10.0)) << state().safety_text;
  WinchState s = state();
  ASSERT_EQ(s.drives.size(), 4u);
  for (const auto& d : s.drives)
  {
    EXPECT_EQ(d.link, cdpr_printer::WinchDriveState::LINK_OPERATIONAL);
    EXPECT_EQ(d.nmt_state, 5);
  }
  EXPECT_TRUE(s.command_timeout);

  // 2. Enable; motion at 50 rad/s: the motor angles advance by about 50 rad/s.
  std::string message;
  ASSERT_TRUE(call("winch/enable", &message)) << message;
  ASSERT_TRUE(waitSafety(WinchState::SAFETY_ENABLED, 2.0));
  const double a0 = state().drives[0].motor_angle_rad;
  const ros::WallTime t0 = ros::WallTime::now();
  command(pub, 50.0, 1.0);
  s = state();
  const double elapsed = (ros::WallTime::now() - t0).toSec();
  EXPECT_NEAR(s.drives[0].motor_velocity_rad_s, 50.0, 0.5);
  // Angle over the window: 50 rad/s minus the first-order lag (tau = 20 ms -> 1 rad) and
  // the subscription start-up (< 0.1 s): between 50 (elapsed - 0.12) and 50 elapsed.
  const double moved = s.drives[0].motor_angle_rad - a0;
  EXPECT_GT(moved, 50.0 * (elapsed - 0.12));
  EXPECT_LT(moved, 50.0 * elapsed + 0.1);
  EXPECT_FALSE(s.command_timeout);
  EXPECT_TRUE(s.complete);
  EXPECT_EQ(s.safety, WinchState::SAFETY_ENABLED);

  // 3. No more commands: zero velocity after the 50 ms timeout, no latch.
  ASSERT_TRUE(waitFor([] { return state().command_timeout; }, 0.5));
  ASSERT_TRUE(waitFor([] { return std::abs(state().drives[0].motor_velocity_rad_s) < 0.1; }, 0.5));
  EXPECT_EQ(state().safety, WinchState::SAFETY_ENABLED);

  // 4. Drive fault on drive 2, injected over the bus by SDO (object 0x2000 = 1).
  can::UnixCanBus injector(bus_path);
  command(pub, 20.0, 0.2);
  ASSERT_TRUE(injector.send(can::canopen::makeSdoDownload(2, cdpr_printer::sim::kSimFaultObject, 0, 1, 1)).ok());
  command(pub, 20.0, 0.3);
  s = state();
  EXPECT_EQ(s.safety, WinchState::SAFETY_STOPPED);
  EXPECT_NE(s.stop_reason.find("drive 2 EMCY 0x2310"), std::string::npos) << s.stop_reason;
  for (const auto& d : s.drives)
    EXPECT_NEAR(d.motor_velocity_rad_s, 0.0, 0.1) << "drive " << int(d.node_id);
  EXPECT_EQ(s.drives[1].cia402_state, cdpr_printer::WinchDriveState::CIA402_FAULT);
  EXPECT_FALSE(call("winch/enable", &message));
  EXPECT_NE(message.find("recover"), std::string::npos) << message;

  // 5. Recover: ready, not enabled (the stop cleared the enable request), so that commands
  // move nothing; motion again after an explicit enable and with a new command.
  EXPECT_FALSE(state().enable_requested);
  ASSERT_TRUE(call("winch/recover", &message)) << message;
  ASSERT_TRUE(waitSafety(WinchState::SAFETY_READY, 2.0)) << state().stop_reason;
  command(pub, 30.0, 0.3);
  EXPECT_EQ(state().safety, WinchState::SAFETY_READY);
  EXPECT_NEAR(state().drives[1].motor_velocity_rad_s, 0.0, 0.01);
  ASSERT_TRUE(call("winch/enable", &message)) << message;
  ASSERT_TRUE(waitSafety(WinchState::SAFETY_ENABLED, 2.0)) << state().stop_reason;
  command(pub, 30.0, 0.3);
  EXPECT_NEAR(state().drives[1].motor_velocity_rad_s, 30.0, 0.5);

  // 6. Bus-off from the hub: stop, then recover after the controller restart.
  EXPECT_EQ(can::hubControl(bus_path, "busoff 100").substr(0, 2), "ok");
  ASSERT_TRUE(waitSafety(WinchState::SAFETY_STOPPED, 1.0));
  EXPECT_NE(state().stop_reason.find("bus-off"), std::string::npos) << state().stop_reason;
  ASSERT_TRUE(waitFor([] { return !state().bus_off; }, 2.0));
  ros::WallDuration(0.2).sleep();
  ASSERT_TRUE(call("winch/recover", &message)) << message;
  ASSERT_TRUE(waitSafety(WinchState::SAFETY_READY, 3.0)) << state().stop_reason;
  ASSERT_TRUE(call("winch/enable", &message)) << message;
  ASSERT_TRUE(waitSafety(WinchState::SAFETY_ENABLED, 3.0)) << state().stop_reason;
  command(pub, -10.0, 0.3);
  EXPECT_NEAR(state().drives[3].motor_velocity_rad_s, -10.0, 0.3);

  // 7. A NaN command reaches the master's validator (not dropped on the way, which would
  // leave the previous speed in force until the command timeout): zero at once.
  {
    WinchCommand nan_command;
    for (auto& x : nan_command.motor_velocity_rad_s)
      x = 30.0;
    nan_command.motor_velocity_rad_s[2] = std::numeric_limits<double>::quiet_NaN();
    nan_command.enable = true;
    nan_command.header.stamp = ros::Time::now();
    pub.publish(nan_command);
  }
  ASSERT_TRUE(waitFor(
      []
      {
        std::lock_guard<std::mutex> l(g_mutex);
        return g_last_rejection.find("nan") != std::string::npos;
      },
      3.0))
      << g_last_rejection;
  ASSERT_TRUE(waitFor([] { return std::abs(state().drives[2].commanded_velocity_rad_s) < 1e-9; }, 0.5));
  EXPECT_EQ(state().safety, WinchState::SAFETY_ENABLED);

  // 8. A nonsense speed is rejected whole: the drives hold zero, the count is published.
  command(pub, 1e6, 0.2);
  EXPECT_NEAR(state().drives[0].motor_velocity_rad_s, 0.0, 0.1);
  EXPECT_EQ(state().safety, WinchState::SAFETY_ENABLED);
  ASSERT_TRUE(waitFor(
      []
      {
        std::lock_guard<std::mutex> l(g_mutex);
        return g_rejected_commands > 0;
      },
      3.0));

  // 9. Disable, and diagnostics were published.
  EXPECT_TRUE(call("winch/disable"));
  ASSERT_TRUE(waitSafety(WinchState::SAFETY_READY, 1.0));
  ASSERT_TRUE(waitFor(
      []
      {
        std::lock_guard<std::mutex> l(g_mutex);
        return g_diagnostics;
      },
      3.0));
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "winch_driver_rostest");
  ros::AsyncSpinner spinner(1);
  spinner.start();
  return RUN_ALL_TESTS();
}
