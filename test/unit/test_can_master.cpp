// The winch master and simulated drives over the virtual bus (hub, master, drives in
// threads of this process, each with its own bus connection: the same frame code as can0).
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <functional>
#include <thread>

#include "cdpr_printer/can/can_hub.h"
#include "cdpr_printer/can/canopen_winch_master.h"
#include "cdpr_printer/sim/drive_sim_runner.h"
#include "cdpr_printer/can/unix_can_bus.h"

using namespace cdpr_printer::can;
using namespace cdpr_printer::sim;
namespace cia = cdpr_printer::can::cia402;

namespace
{
double nowS()
{
  return detail::monotonicNowNs() * 1e-9;
}

class MasterTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    path_ = "/tmp/cdpr_test_master_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".sock";
    hub_ = std::make_unique<CanHub>(path_);
    hub_thread_ = std::thread([this] { hub_->run(); });
    config_.bus_url = "unix://" + path_;
    config_.boot_timeout_s = 0.3;
  }
  void TearDown() override
  {
    if (master_)
      master_->stop();
    if (drives_)
      drives_->stop();
    master_.reset();
    drives_.reset();
    if (hub_)
    {
      hub_->stop();
      hub_thread_.join();
    }
  }
  void start(std::vector<uint8_t> sim_nodes = {1, 2, 3, 4},
             DriveModelParams params = DriveModelParams())
  {
    startDrives(sim_nodes, params);
    master_ = std::make_unique<CanopenWinchMaster>(config_, std::make_unique<UnixCanBus>(path_));
    master_->setCycleCallback(
        [this](const CycleState& s)
        {
          cycles_++;
          if (!s.complete)
            incomplete_++;
          if (s.safety == SafetyState::kStopped)
            stopped_cycles_++;
          last_complete_ = s.complete;
        });
    master_->start();
  }
  void startDrives(std::vector<uint8_t> sim_nodes = {1, 2, 3, 4},
                   DriveModelParams params = DriveModelParams())
  {
    drives_ =
        std::make_unique<DriveSimRunner>(std::make_unique<UnixCanBus>(path_), sim_nodes, params);
    drives_->start();
  }
  bool waitFor(const std::function<bool()>& condition, double timeout_s)
  {
    const double end = nowS() + timeout_s;
    while (nowS() < end)
    {
      if (condition())
        return true;
      usleep(2000);
    }
    return condition();
  }
  bool waitSafety(SafetyState s, double timeout_s)
  {
    return waitFor([&] { return master_->latest().safety == s; }, timeout_s);
  }
  /// Boots, enables and waits for operation enabled on all drives.
  void enableAll()
  {
    ASSERT_TRUE(waitSafety(SafetyState::kReady, 3.0)) << describe();
    const ServiceResult r = master_->enable();
    ASSERT_TRUE(r.success) << r.message;
    ASSERT_TRUE(waitSafety(SafetyState::kEnabled, 1.0)) << describe();
  }
  /// Recover, then enable again (a stop always clears the enable request).
  void recoverAndEnable()
  {
    const ServiceResult r = master_->recover();
    ASSERT_TRUE(r.success) << r.message;
    ASSERT_TRUE(waitSafety(SafetyState::kReady, 3.0)) << describe();
    const ServiceResult e = master_->enable();
    ASSERT_TRUE(e.success) << e.message;
    ASSERT_TRUE(waitSafety(SafetyState::kEnabled, 1.0)) << describe();
  }
  /// Sends the same command every 10 ms for `duration_s`; returns the time of the first.
  double command(const std::array<double, 4>& v, double duration_s, bool enable = true)
  {
    const double t0 = nowS();
    while (nowS() - t0 < duration_s)
    {
      master_->setCommand(v.data(), 4, enable);
      usleep(10000);
    }
    return t0;
  }
  SimulatedDrive drive(uint8_t node)
  {
    SimulatedDrive copy(node);
    drives_->withSimulator([&](DriveSimulator& sim, double, const FrameSink&)
                           { copy = *sim.find(node); });
    return copy;
  }
  std::string describe()
  {
    const CycleState s = master_->latest();
    std::string text =
        std::string("safety ") + toString(s.safety) + " stop: " + s.stop_reason.data();
    for (int i = 0; i < s.drive_count; ++i)
      text += std::string("; drive ") + std::to_string(s.drives[i].node_id) + " " +
              toString(s.drives[i].link) + " " + cia::toString(s.drives[i].state) + " " +
              s.drives[i].fault_text.data();
    return text;
  }

  std::string path_;
  std::unique_ptr<CanHub> hub_;
  std::thread hub_thread_;
  WinchDriverConfig config_;
  std::unique_ptr<DriveSimRunner> drives_;
  std::unique_ptr<CanopenWinchMaster> master_;
  std::atomic<int> cycles_{0}, incomplete_{0}, stopped_cycles_{0};
  std::atomic<bool> last_complete_{false};
};
}  // namespace

TEST_F(MasterTest, BootsConfiguresAndEnables)
{
  start();
  enableAll();
  usleep(200000);
  for (uint8_t node = 1; node <= 4; ++node)
  {
    const SimulatedDrive d = drive(node);
    EXPECT_EQ(d.nmtState(), cdpr_printer::can::canopen::NmtState::kOperational);
    EXPECT_EQ(d.state(), cia::State::kOperationEnabled);
    EXPECT_EQ(d.modeOfOperation(), 3);
    uint32_t v;
    uint8_t size;
    d.readObject(0x1A00, 2, v, size);
    EXPECT_EQ(v, 0x60640020u);
    d.readObject(0x1600, 2, v, size);
    EXPECT_EQ(v, 0x60FF0020u);
    d.readObject(0x1016, 1, v, size);
    EXPECT_EQ(v, (127u << 16) | 250u);
  }
  const CycleState s = master_->latest();
  EXPECT_EQ(s.drive_count, 4);
  EXPECT_TRUE(s.complete);
  EXPECT_TRUE(s.command_timeout);  // no command yet: zero velocity
  EXPECT_GT(s.sync_jitter.samples, 10u);
  // The SYNC thread's own period average is the configured 10 ms (within 1 %: the mean of
  // absolute-deadline periods only drifts by skipped deadlines).
  EXPECT_NEAR(s.sync_jitter.mean_period_s, 0.01, 1e-4);
}

TEST_F(MasterTest, FollowsAVelocityProfileAndTheAngleIntegratesTheSpeed)
{
  start();
  enableAll();
  const std::array<double, 4> scale = {1.0, -1.0, 0.5, 2.0};
  std::array<double, 4> start_angle{};
  std::array<int32_t, 4> start_count{};
  for (int i = 0; i < 4; ++i)
  {
    start_angle[i] = drive(i + 1).motorAngleRad();
    start_count[i] = master_->latest().drives[i].encoder_count;
  }
  auto profile = [&](double v)
  {
    std::array<double, 4> c;
    for (int i = 0; i < 4; ++i)
      c[i] = v * scale[i];
    return c;
  };
  const double t1 = command(profile(100.0), 0.4);
  const double t2 = command(profile(-50.0), 0.4);
  const double t3 = command(profile(0.0), 0.3);
  // A first-order loop that starts and ends at rest turns exactly by the integral of its
  // input, so the expected angle is the commanded speed times the phase durations.
  const double expected = 100.0 * (t2 - t1) - 50.0 * (t3 - t2);
  ASSERT_TRUE(waitFor([&] { return master_->latest().drives[3].fresh; }, 0.1));
  const CycleState s = master_->latest();
  for (int i = 0; i < 4; ++i)
  {
    const SimulatedDrive d = drive(i + 1);
    // Tolerance: each of the 3 speed changes reaches the drive 0.05-2 ms after its
    // timestamp on this loaded machine: <= 2 ms * 150 rad/s * |scale| per change.
    EXPECT_NEAR(d.motorAngleRad() - start_angle[i], expected * scale[i], 0.6 * std::abs(scale[i]))
        << "drive " << i + 1;
    // The driver's view (encoder counts through TPDOs) matches the drive to one count.
    const int32_t counts = s.drives[i].encoder_count - start_count[i];
    EXPECT_NEAR(counts, static_cast<int32_t>(d.encoderCount()) - start_count[i], 1);
    EXPECT_NEAR(s.drives[i].motor_angle_rad, d.encoderCount() * 2 * M_PI / 4096, 2 * M_PI / 4096);
    EXPECT_NEAR(s.drives[i].velocity_rad_s, 0.0, 0.01);
  }
  EXPECT_EQ(stopped_cycles_, 0);
}

TEST_F(MasterTest, CommandTimeoutGivesZeroVelocityWithoutLatching)
{
  start();
  enableAll();
  command({50, 50, 50, 50}, 0.2);
  EXPECT_NEAR(drive(1).loopTargetRadS(), cia::centiRpmToRadPerSec(cia::radPerSecToCentiRpm(50)),
              1e-9);
  EXPECT_FALSE(master_->latest().command_timeout);
  // No more commands: after 50 ms (+ one 10 ms SYNC to send the zero, + margin) all stop.
  usleep(150000);
  for (uint8_t n = 1; n <= 4; ++n)
    EXPECT_EQ(drive(n).loopTargetRadS(), 0.0) << "drive " << int(n);
  const CycleState s = master_->latest();
  EXPECT_TRUE(s.command_timeout);
  EXPECT_EQ(s.safety, SafetyState::kEnabled);  // not a fault: a new command moves again
  command({20, 20, 20, 20}, 0.05);
  EXPECT_GT(drive(2).loopTargetRadS(), 19.9);
  // Non-finite commands are rejected and do not refresh the timeout.
  const std::array<double, 4> bad = {1.0, NAN, 1.0, 1.0};
  EXPECT_EQ(master_->setCommand(bad.data(), 4, true), CommandResult::kNonFinite);
  EXPECT_EQ(master_->setCommand(bad.data(), 3, true), CommandResult::kWrongCount);
}

TEST_F(MasterTest, DriveFaultStopsAllUntilRecover)
{
  start();
  enableAll();
  command({80, 80, 80, 80}, 0.2);
  drives_->withSimulator([](DriveSimulator& sim, double now, const FrameSink& sink)
                         { sim.find(2)->injectFault(InjectedFault::kDriveFault, 0.0, now, sink); });
  ASSERT_TRUE(waitSafety(SafetyState::kStopped, 0.5));
  CycleState s = master_->latest();
  EXPECT_NE(std::string(s.stop_reason.data()).find("drive 2 EMCY 0x2310"), std::string::npos)
      << s.stop_reason.data();
  EXPECT_EQ(s.drives[1].emcy_code, 0x2310);
  EXPECT_TRUE(s.drives[1].fault);
  // Commands are ignored while stopped; every drive holds zero speed.
  command({80, 80, 80, 80}, 0.3);
  for (uint8_t n = 1; n <= 4; ++n)
  {
    const SimulatedDrive d = drive(n);
    EXPECT_EQ(d.loopTargetRadS(), 0.0) << int(n);
    EXPECT_NEAR(d.motorVelocityRadS(), 0.0, 0.05) << int(n);
  }
  EXPECT_EQ(drive(1).state(), cia::State::kOperationEnabled);  // halted, still holding
  EXPECT_EQ(drive(2).state(), cia::State::kFault);
  EXPECT_FALSE(master_->enable().success);
  EXPECT_FALSE(master_->latest().enable_requested);  // the stop cleared it
  const ServiceResult r = master_->recover();
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_NE(r.message.find("fault reset of drives 2"), std::string::npos) << r.message;
  // Recovered, but motion needs an explicit enable: the old command does not come back.
  ASSERT_TRUE(waitSafety(SafetyState::kReady, 1.0)) << describe();
  command({80, 80, 80, 80}, 0.2);
  EXPECT_EQ(master_->latest().safety, SafetyState::kReady);
  EXPECT_EQ(drive(2).loopTargetRadS(), 0.0);
  ASSERT_TRUE(master_->enable().success);
  ASSERT_TRUE(waitSafety(SafetyState::kEnabled, 1.0)) << describe();
  EXPECT_EQ(drive(1).loopTargetRadS(), 0.0);  // no motion before a new command
  command({30, 30, 30, 30}, 0.05);
  EXPECT_GT(drive(2).loopTargetRadS(), 29.9);
}

TEST_F(MasterTest, LostFramesDoNotLatchAndTheAngleStaysRight)
{
  start();
  enableAll();
  const int32_t c0 = master_->latest().drives[0].encoder_count;
  const double a0 = drive(1).motorAngleRad();
  hubControl(path_, "drop_rate 0.05");
  const int incomplete_before = incomplete_;
  command({60, 60, 60, 60}, 1.0);
  hubControl(path_, "drop_rate 0");
  command({0, 0, 0, 0}, 0.3);
  // About 1 in 4 cycles loses one of its 13 frames at 5 %: many incomplete cycles, no stop.
  EXPECT_GT(incomplete_ - incomplete_before, 5);
  EXPECT_EQ(stopped_cycles_, 0) << describe();
  const CycleState s = master_->latest();
  const SimulatedDrive d = drive(1);
  EXPECT_GT(d.motorAngleRad() - a0, 50.0);  // ~60 rad/s for 1 s
  EXPECT_NEAR(s.drives[0].encoder_count - c0, d.encoderCount() - c0, 1);
}

TEST_F(MasterTest, CorruptedFramesAreRejectedNotIntegrated)
{
  start();
  enableAll();
  command({10, 10, 10, 10}, 0.1);
  const int32_t c0 = master_->latest().drives[0].encoder_count;
  // Inverted TPDO1 bytes of drive 1: statusword 0x1637 -> 0xE9C8 decodes as "not ready",
  // position jumps by ~2^31 counts; both must be rejected.
  hubControl(path_, "corrupt 3 0x181");
  command({10, 10, 10, 10}, 0.2);
  command({0, 0, 0, 0}, 0.2);
  const CycleState s = master_->latest();
  EXPECT_GE(s.drives[0].rejected_samples, 3u);
  EXPECT_NEAR(s.drives[0].encoder_count - c0, drive(1).encoderCount() - c0, 1);
  EXPECT_LT(std::abs(s.drives[0].motor_angle_rad - drive(1).encoderCount() * 2 * M_PI / 4096),
            0.01);
}

TEST_F(MasterTest, BusOffFromTheHubStopsAndRecovers)
{
  start();
  enableAll();
  command({40, 40, 40, 40}, 0.1);
  hubControl(path_, "busoff 100");
  ASSERT_TRUE(waitSafety(SafetyState::kStopped, 0.5));
  EXPECT_NE(std::string(master_->latest().stop_reason.data()).find("bus-off"), std::string::npos);
  ASSERT_TRUE(waitFor([&] { return !master_->latest().bus_off; }, 1.0));
  usleep(50000);
  recoverAndEnable();
  command({25, 25, 25, 25}, 0.05);
  EXPECT_GT(drive(4).loopTargetRadS(), 24.9);
}

TEST_F(MasterTest, HeartbeatLossStopsAllAndRecoverRestartsTheDrive)
{
  start();
  enableAll();
  drives_->withSimulator(
      [](DriveSimulator& sim, double now, const FrameSink& sink)
      { sim.find(3)->injectFault(InjectedFault::kHeartbeatLoss, 0.6, now, sink); });
  const double t0 = nowS();
  ASSERT_TRUE(waitSafety(SafetyState::kStopped, 1.0));
  const double detected = nowS() - t0;
  // Detected after heartbeat_timeout (0.35 s) from the last heartbeat: 0.25-0.5 s.
  EXPECT_GT(detected, 0.2);
  EXPECT_NE(std::string(master_->latest().stop_reason.data()).find("drive 3 heartbeat lost"),
            std::string::npos);
  EXPECT_EQ(master_->latest().drives[2].link, DriveLink::kFailed);
  usleep(static_cast<useconds_t>((0.7 - detected) * 1e6));
  const ServiceResult r = master_->recover();
  ASSERT_TRUE(r.success) << r.message;
  EXPECT_NE(r.message.find("restarting drives 3"), std::string::npos) << r.message;
  ASSERT_TRUE(waitSafety(SafetyState::kReady, 2.0)) << describe();
  ASSERT_TRUE(master_->enable().success);
  ASSERT_TRUE(waitSafety(SafetyState::kEnabled, 2.0)) << describe();
}

TEST_F(MasterTest, SilentDriveStopsAllAndFaultsItselfThenRecovers)
{
  start();
  enableAll();
  command({40, 40, 40, 40}, 0.1);
  drives_->withSimulator([](DriveSimulator& sim, double now, const FrameSink& sink)
                         { sim.find(4)->injectFault(InjectedFault::kSilence, 0.5, now, sink); });
  // Missing TPDOs (> 10 SYNCs) stop everything first.
  ASSERT_TRUE(waitSafety(SafetyState::kStopped, 0.5));
  EXPECT_NE(std::string(master_->latest().stop_reason.data()).find("drive 4"), std::string::npos)
      << master_->latest().stop_reason.data();
  // The silent drive does not hear the master's heartbeat: after 250 ms it faults and stops.
  ASSERT_TRUE(waitFor([&] { return drive(4).state() == cia::State::kFault; }, 1.0));
  EXPECT_NEAR(drive(4).motorVelocityRadS(), 0.0, 0.1);
  usleep(400000);  // silence over
  // Restarted, reconfigured and fault-reset by the same recover.
  recoverAndEnable();
  command({15, 15, 15, 15}, 0.05);
  EXPECT_GT(drive(4).loopTargetRadS(), 14.9);
}

TEST_F(MasterTest, SdoAbortIsReportedWithItsCode)
{
  DriveModelParams no_velocity_mode;
  no_velocity_mode.supported_modes = 1u << 0;  // profile position only
  start({1, 2, 3, 4}, no_velocity_mode);
  ASSERT_TRUE(waitSafety(SafetyState::kStopped, 2.0)) << describe();
  const CycleState s = master_->latest();
  const std::string text = s.drives[0].fault_text.data();
  EXPECT_NE(text.find("SDO abort 0x06090030 (invalid value for parameter) writing 0x6060:00"),
            std::string::npos)
      << text;
  EXPECT_EQ(s.drives[0].link, DriveLink::kFailed);
}

TEST_F(MasterTest, SdoTimeoutAfterRetries)
{
  hubControl(path_, "drop 100000 0x582");  // drive 2 never gets its SDO answers through
  start();
  ASSERT_TRUE(waitSafety(SafetyState::kStopped, 2.0)) << describe();
  const std::string text = master_->latest().drives[1].fault_text.data();
  EXPECT_NE(text.find("SDO timeout (3 attempts of 100 ms) reading 0x1000:00"), std::string::npos)
      << text;
  EXPECT_EQ(master_->latest().drives[0].link, DriveLink::kOperational);
}

TEST_F(MasterTest, MissingDriveBlocksEnable)
{
  start({1, 2, 3});
  usleep(500000);  // > boot_timeout (0.3 s): drive 4 was asked twice
  const CycleState s = master_->latest();
  EXPECT_EQ(s.safety, SafetyState::kStarting);
  EXPECT_EQ(s.drives[3].link, DriveLink::kWaitingBootUp);
  EXPECT_NE(std::string(s.drives[3].fault_text.data()).find("no boot-up"), std::string::npos);
  const ServiceResult r = master_->enable();
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("drive 4"), std::string::npos) << r.message;
}

TEST_F(MasterTest, DriveWithLostHeartbeatIsBroughtToZeroToo)
{
  start();
  enableAll();
  command({10, 10, 10, 10}, 0.2);
  drives_->withSimulator(
      [](DriveSimulator& sim, double now, const FrameSink& sink)
      { sim.find(2)->injectFault(InjectedFault::kHeartbeatLoss, 0.0, now, sink); });
  // The controller keeps commanding: the latched stop must win for every drive.
  command({10, 10, 10, 10}, 1.0);
  const CycleState s = master_->latest();
  ASSERT_EQ(s.safety, SafetyState::kStopped) << describe();
  EXPECT_NE(std::string(s.stop_reason.data()).find("drive 2 heartbeat lost"), std::string::npos)
      << s.stop_reason.data();
  for (uint8_t n = 1; n <= 4; ++n)
  {
    const SimulatedDrive d = drive(n);
    EXPECT_EQ(d.loopTargetRadS(), 0.0) << "drive " << int(n);
    EXPECT_NEAR(d.motorVelocityRadS(), 0.0, 0.05) << "drive " << int(n);
  }
  // Drive 2 still hears the bus and confirmed its halt: no need to silence the master.
  EXPECT_EQ(drive(2).state(), cia::State::kOperationEnabled);
  EXPECT_TRUE(s.master_heartbeat);
  EXPECT_FALSE(s.enable_requested);
}

TEST_F(MasterTest, DriveThatCannotTransmitIsStoppedByItsOwnWatchdog)
{
  start();
  enableAll();
  command({10, 10, 10, 10}, 0.2);
  drives_->withSimulator(
      [](DriveSimulator& sim, double now, const FrameSink& sink)
      { sim.find(2)->injectFault(InjectedFault::kTransmitLoss, 0.0, now, sink); });
  command({10, 10, 10, 10}, 0.8);
  const CycleState s = master_->latest();
  ASSERT_EQ(s.safety, SafetyState::kStopped) << describe();
  EXPECT_NE(std::string(s.stop_reason.data()).find("drive 2"), std::string::npos)
      << s.stop_reason.data();
  EXPECT_NEAR(drive(2).motorVelocityRadS(), 0.0, 0.05);
  // Its stop cannot be confirmed: the master stops its heartbeat, the drive's consumer
  // watchdog (0x1016, 250 ms) faults it.
  EXPECT_FALSE(s.master_heartbeat);
  ASSERT_TRUE(waitFor([&] { return drive(2).state() == cia::State::kFault; }, 1.0));
  EXPECT_EQ(drive(2).errorCode(), 0x8130);
}

TEST_F(MasterTest, StopClearsEnableAndRecoverWaitsForTheDrives)
{
  start();
  enableAll();
  command({40, 40, 40, 40}, 0.2);
  drives_->stop();
  drives_.reset();  // the drive process is gone
  ASSERT_TRUE(waitSafety(SafetyState::kStopped, 1.0)) << describe();
  EXPECT_FALSE(master_->latest().enable_requested);
  ServiceResult r = master_->recover();
  EXPECT_FALSE(r.success) << r.message;
  EXPECT_NE(r.message.find("drive 1"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("absent"), std::string::npos) << r.message;
  EXPECT_EQ(master_->latest().safety, SafetyState::kStopped);
  // The drives come back (a new process: power-on and boot-up).
  startDrives();
  ASSERT_TRUE(waitFor([&] { return (r = master_->recover()).success; }, 2.0)) << r.message;
  ASSERT_TRUE(waitSafety(SafetyState::kReady, 3.0)) << describe();
  // The last command does not resume by itself, and neither does a new one before enable.
  command({40, 40, 40, 40}, 0.3);
  EXPECT_EQ(master_->latest().safety, SafetyState::kReady);
  for (uint8_t n = 1; n <= 4; ++n)
    EXPECT_EQ(drive(n).loopTargetRadS(), 0.0) << "drive " << int(n);
  ASSERT_TRUE(master_->enable().success);
  ASSERT_TRUE(waitSafety(SafetyState::kEnabled, 1.0)) << describe();
  command({40, 40, 40, 40}, 0.05);
  EXPECT_GT(drive(1).loopTargetRadS(), 39.9);
}

TEST_F(MasterTest, CommandsBeyondTheMotorLimitAreRejectedAndTheDrivesHoldZero)
{
  start();
  enableAll();
  const double limit = 4000.0 * 2.0 * M_PI / 60.0;
  command({50, 50, 50, 50}, 0.1);
  ASSERT_GT(drive(1).loopTargetRadS(), 49.9);
  for (double bad : {1e308, 1e6, 500.0, -440.0})
  {
    const std::array<double, 4> v = {50.0, bad, 50.0, 50.0};
    EXPECT_EQ(master_->setCommand(v.data(), 4, true), CommandResult::kBeyondLimit) << bad;
  }
  usleep(15000);  // zero goes out at once, not after the command timeout
  for (uint8_t n = 1; n <= 4; ++n)
    EXPECT_EQ(drive(n).loopTargetRadS(), 0.0) << "drive " << int(n);
  CycleState s = master_->latest();
  EXPECT_EQ(s.rejected_commands, 4u);
  EXPECT_NE(std::string(s.last_rejection.data()).find("beyond"), std::string::npos)
      << s.last_rejection.data();
  EXPECT_EQ(s.safety, SafetyState::kEnabled);  // not a latched stop
  // Within the margin (5 %): accepted, limited to the motor's speed.
  const std::array<double, 4> near_limit = {430.0, 430.0, -430.0, 10.0};
  EXPECT_EQ(master_->setCommand(near_limit.data(), 4, true), CommandResult::kAccepted);
  usleep(15000);
  EXPECT_NEAR(drive(1).loopTargetRadS(), limit, 0.01);
  EXPECT_NEAR(drive(3).loopTargetRadS(), -limit, 0.01);
  // A stamp in the future beyond the clock tolerance (50 ms) is rejected as well.
  const std::array<double, 4> v = {20.0, 20.0, 20.0, 20.0};
  EXPECT_EQ(master_->setCommand(v.data(), 4, true, -0.2), CommandResult::kStampInFuture);
  usleep(15000);
  EXPECT_EQ(drive(1).loopTargetRadS(), 0.0);
  EXPECT_EQ(master_->setCommand(v.data(), 4, true, -0.01), CommandResult::kAccepted);
  EXPECT_EQ(master_->setCommand(v.data(), 4, true, 10.0), CommandResult::kStale);
  usleep(15000);  // the state of the next cycle carries the counts
  s = master_->latest();
  EXPECT_EQ(s.rejected_commands, 6u) << s.last_rejection.data();
}

TEST_F(MasterTest, StateKeepsComingAtTheSyncRateWhenTheBusIsLost)
{
  start();
  enableAll();
  command({20, 20, 20, 20}, 0.1);
  hub_->stop();
  hub_thread_.join();
  hub_.reset();  // the bus is gone (sockets closed, socket file removed)
  usleep(300000);
  const int c0 = cycles_;
  usleep(1000000);
  const int n = cycles_ - c0;
  EXPECT_GE(n, 80) << "state cycles in 1 s without a bus";
  EXPECT_LE(n, 110);
  const CycleState s = master_->latest();
  EXPECT_FALSE(last_complete_);
  EXPECT_EQ(s.safety, SafetyState::kStopped);
  EXPECT_NE(std::string(s.stop_reason.data()).find("bus"), std::string::npos)
      << s.stop_reason.data();
  const ServiceResult r = master_->recover();
  EXPECT_FALSE(r.success) << r.message;
}
