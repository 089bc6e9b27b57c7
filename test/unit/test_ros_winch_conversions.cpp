// winch_driver messages <-> ROS-free drive types: every field of a cycle survives
// toMessage -> fromMessage, messages that cannot be a cycle are refused with a reason, and the
// command check accepts exactly the finite, fresh commands. No master needed.
#include "cdpr_printer/ros/winch_conversions.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace cdpr_printer
{
namespace ros_io
{
namespace
{
/// A cycle whose every field that the message carries differs from its default and between
/// drives, so that a swapped or dropped field shows.
can::CycleState sampleCycle(int drive_count)
{
  can::CycleState s;
  s.sync_sequence = 123456789012ull;
  s.complete = true;
  s.reply_delay_s = 0.00125;
  s.safety = can::SafetyState::kStopped;
  s.enable_requested = true;
  s.command_timeout = false;
  s.bus_off = true;
  s.bus_error_passive = true;
  std::snprintf(s.stop_reason.data(), s.stop_reason.size(), "drive 2 heartbeat lost");
  s.drive_count = drive_count;
  const can::DriveLink links[] = {can::DriveLink::kOperational, can::DriveLink::kFailed,
                                  can::DriveLink::kConfiguring, can::DriveLink::kStarting};
  const can::canopen::NmtState nmts[] = {
      can::canopen::NmtState::kOperational, can::canopen::NmtState::kPreOperational,
      can::canopen::NmtState::kStopped, can::canopen::NmtState::kBootUp};
  const can::cia402::State states[] = {
      can::cia402::State::kOperationEnabled, can::cia402::State::kFault,
      can::cia402::State::kQuickStopActive, can::cia402::State::kSwitchOnDisabled};
  for (int i = 0; i < drive_count; ++i)
  {
    can::DriveStatus& d = s.drives[i];
    d.node_id = static_cast<uint8_t>(i + 1);
    d.link = links[i % 4];
    d.nmt = nmts[i % 4];
    d.state = states[i % 4];
    d.statusword = static_cast<uint16_t>(0x0637 + i);
    d.encoder_count = -1000000 * (i + 1) + 7;
    d.motor_angle_rad = -123.456 + 10.0 * i;
    d.velocity_rad_s = 41.5 - i;
    d.commanded_rad_s = 40.0 + 0.25 * i;
    d.fresh = i % 2 == 0;
    d.fault = i % 2 == 1;
    d.emcy_code = static_cast<uint16_t>(0x7300 + i);
    std::snprintf(d.fault_text.data(), d.fault_text.size(), "fault text of drive %d", i + 1);
    d.missed_syncs = 3u * i + 1u;
    d.rx_frames = 1000000007ull + i;
    d.rejected_samples = 5ull + i;
  }
  return s;
}

void expectSameDrive(const can::DriveStatus& a, const can::DriveStatus& b, int i)
{
  EXPECT_EQ(a.node_id, b.node_id) << "drive " << i;
  EXPECT_EQ(a.link, b.link) << "drive " << i;
  EXPECT_EQ(a.nmt, b.nmt) << "drive " << i;
  EXPECT_EQ(a.state, b.state) << "drive " << i;
  EXPECT_EQ(a.statusword, b.statusword) << "drive " << i;
  EXPECT_EQ(a.encoder_count, b.encoder_count) << "drive " << i;
  EXPECT_EQ(a.motor_angle_rad, b.motor_angle_rad) << "drive " << i;
  EXPECT_EQ(a.velocity_rad_s, b.velocity_rad_s) << "drive " << i;
  EXPECT_EQ(a.commanded_rad_s, b.commanded_rad_s) << "drive " << i;
  EXPECT_EQ(a.fresh, b.fresh) << "drive " << i;
  EXPECT_EQ(a.fault, b.fault) << "drive " << i;
  EXPECT_EQ(a.emcy_code, b.emcy_code) << "drive " << i;
  EXPECT_STREQ(a.fault_text.data(), b.fault_text.data()) << "drive " << i;
  EXPECT_EQ(a.missed_syncs, b.missed_syncs) << "drive " << i;
  EXPECT_EQ(a.rx_frames, b.rx_frames) << "drive " << i;
  EXPECT_EQ(a.rejected_samples, b.rejected_samples) << "drive " << i;
}

TEST(RosWinchConversions, CycleRoundTripKeepsEveryField)
{
  for (int count : {0, 1, 4, can::kMaxDrives})
  {
    const can::CycleState in = sampleCycle(count);
    const ::ros::Time stamp(1700000000, 123456789);
    WinchState msg;
    toMessage(in, stamp, msg);
    EXPECT_EQ(msg.header.stamp, stamp);
    ASSERT_EQ(msg.drives.size(), static_cast<std::size_t>(count));
    EXPECT_EQ(msg.safety_text, can::toString(in.safety));
    for (int i = 0; i < count; ++i)
    {
      EXPECT_EQ(msg.drives[i].link_text, can::toString(in.drives[i].link));
      EXPECT_EQ(msg.drives[i].cia402_state_text, can::cia402::toString(in.drives[i].state));
    }

    can::CycleState out;
    std::string error;
    ASSERT_TRUE(fromMessage(msg, out, &error)) << error;
    EXPECT_EQ(out.sync_stamp_ns, static_cast<int64_t>(stamp.toNSec()));
    EXPECT_EQ(out.sync_sequence, in.sync_sequence);
    EXPECT_EQ(out.complete, in.complete);
    EXPECT_EQ(out.reply_delay_s, in.reply_delay_s);
    EXPECT_EQ(out.safety, in.safety);
    EXPECT_EQ(out.enable_requested, in.enable_requested);
    EXPECT_EQ(out.command_timeout, in.command_timeout);
    EXPECT_EQ(out.bus_off, in.bus_off);
    EXPECT_EQ(out.bus_error_passive, in.bus_error_passive);
    EXPECT_STREQ(out.stop_reason.data(), in.stop_reason.data());
    ASSERT_EQ(out.drive_count, count);
    for (int i = 0; i < count; ++i)
    {
      expectSameDrive(out.drives[i], in.drives[i], i);
    }
  }
}

TEST(RosWinchConversions, EverySafetyStateRoundTrips)
{
  for (can::SafetyState safety : {can::SafetyState::kStarting, can::SafetyState::kReady,
                                  can::SafetyState::kEnabled, can::SafetyState::kStopped})
  {
    can::CycleState in = sampleCycle(4);
    in.safety = safety;
    WinchState msg;
    toMessage(in, ::ros::Time(5.0), msg);
    can::CycleState out;
    ASSERT_TRUE(fromMessage(msg, out));
    EXPECT_EQ(out.safety, safety);
  }
}

TEST(RosWinchConversions, ReusedMessageShrinksToTheCycle)
{
  WinchState msg;
  toMessage(sampleCycle(can::kMaxDrives), ::ros::Time(1.0), msg);
  toMessage(sampleCycle(2), ::ros::Time(2.0), msg);
  EXPECT_EQ(msg.drives.size(), 2u);
  can::CycleState out;
  ASSERT_TRUE(fromMessage(msg, out));
  EXPECT_EQ(out.drive_count, 2);
}

TEST(RosWinchConversions, TextsLongerThanTheFixedBuffersAreCutNotOverrun)
{
  WinchState msg;
  toMessage(sampleCycle(1), ::ros::Time(1.0), msg);
  msg.stop_reason = std::string(1000, 'x');
  msg.drives[0].fault_text = std::string(1000, 'y');
  can::CycleState out;
  ASSERT_TRUE(fromMessage(msg, out));
  EXPECT_EQ(std::string(out.stop_reason.data()), std::string(out.stop_reason.size() - 1, 'x'));
  EXPECT_EQ(std::string(out.drives[0].fault_text.data()),
            std::string(out.drives[0].fault_text.size() - 1, 'y'));
}

TEST(RosWinchConversions, MessagesThatCannotBeACycleAreRefusedWithAReason)
{
  WinchState msg;
  toMessage(sampleCycle(4), ::ros::Time(1.0), msg);

  WinchState too_many = msg;
  too_many.drives.resize(can::kMaxDrives + 1);
  can::CycleState out;
  std::string error;
  EXPECT_FALSE(fromMessage(too_many, out, &error));
  EXPECT_NE(error.find(std::to_string(can::kMaxDrives + 1)), std::string::npos) << error;

  WinchState bad_safety = msg;
  bad_safety.safety = 4;
  error.clear();
  EXPECT_FALSE(fromMessage(bad_safety, out, &error));
  EXPECT_NE(error.find("safety 4"), std::string::npos) << error;
  // Without an error string the refusal is the same.
  EXPECT_FALSE(fromMessage(bad_safety, out));
}

TEST(RosWinchConversions, OutOfRangeDriveEnumsBecomeTheSafeValue)
{
  WinchState msg;
  toMessage(sampleCycle(2), ::ros::Time(1.0), msg);
  msg.drives[0].link = 200;
  msg.drives[1].cia402_state = 99;
  msg.drives[1].nmt_state = 3;  // no NMT state of CiA 301
  can::CycleState out;
  ASSERT_TRUE(fromMessage(msg, out));
  EXPECT_EQ(out.drives[0].link, can::DriveLink::kFailed);
  EXPECT_EQ(out.drives[1].state, can::cia402::State::kUnknown);
  EXPECT_EQ(out.drives[1].nmt, can::canopen::NmtState::kUnknown);
}

WinchCommand command(double v0, double v1, double v2, double v3, bool enable)
{
  WinchCommand c;
  c.motor_velocity_rad_s = {{v0, v1, v2, v3}};
  c.enable = enable;
  return c;
}

TEST(RosWinchConversions, ACommandReachesTheMasterAsSentWithItsAge)
{
  const ::ros::Time now(100.0);
  WinchCommand c = command(1.5, -2.5, 0.0, 300.0, true);
  c.header.stamp = ::ros::Time(99.95);
  MotorCommand r;
  fromMessage(c, now, r);
  EXPECT_TRUE(r.enable);
  EXPECT_NEAR(r.age_s, 0.05, 1e-9);
  for (int i = 0; i < core::kNumCables; ++i)
  {
    EXPECT_EQ(r.velocities_rad_s[i], c.motor_velocity_rad_s[i]);
  }
  // Unstamped commands are not aged.
  c.header.stamp = ::ros::Time();
  c.enable = false;
  fromMessage(c, now, r);
  EXPECT_EQ(r.age_s, 0.0);
  EXPECT_FALSE(r.enable);
}

TEST(RosWinchConversions, NonFiniteAndOldCommandsAreLeftToTheMastersValidator)
{
  const ::ros::Time now(100.0);
  WinchCommand c = command(1.0, std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity(), 1.0, true);
  c.header.stamp = ::ros::Time(99.0);  // 1 s old
  MotorCommand r;
  fromMessage(c, now, r);
  EXPECT_TRUE(std::isnan(r.velocities_rad_s[1]));
  EXPECT_TRUE(std::isinf(r.velocities_rad_s[2]));
  EXPECT_NEAR(r.age_s, 1.0, 1e-9);
}

}  // namespace
}  // namespace ros_io
}  // namespace cdpr_printer
