// Simulated CiA 402 drive driven frame by frame on an external clock (as the plant
// simulator does), by SDO alone and by PDOs.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "cdpr_printer/sim/drive_simulator.h"
#include "cdpr_printer/core/config.h"

using namespace cdpr_printer::can;
using namespace cdpr_printer::sim;
using namespace cdpr_printer::can::canopen;
namespace cia = cdpr_printer::can::cia402;

namespace
{
struct Bench
{
  SimulatedDrive drive{1};
  std::vector<Frame> out;
  FrameSink sink = [this](const Frame& f) { out.push_back(f); };
  double t = 0.0;

  explicit Bench(const DriveModelParams& p = DriveModelParams()) : drive(1, p) {}

  void send(const Frame& f) { drive.handleFrame(f, t, sink); }
  /// One SDO exchange; returns the answer.
  SdoMessage sdo(const Frame& request)
  {
    out.clear();
    send(request);
    SdoMessage m;
    for (const auto& f : out)
      if (f.id == 0x581 && parseSdo(f, m))
        return m;
    ADD_FAILURE() << "no SDO answer";
    return m;
  }
  uint32_t write(uint16_t index, uint8_t sub, uint32_t value, uint8_t size)
  {
    const SdoMessage m = sdo(makeSdoDownload(1, index, sub, value, size));
    return m.type == SdoMessage::Type::kAbort ? m.value : 0;
  }
  uint32_t read(uint16_t index, uint8_t sub)
  {
    const SdoMessage m = sdo(makeSdoUpload(1, index, sub));
    EXPECT_EQ(m.type, SdoMessage::Type::kUploadResponse) << std::hex << index;
    return m.value;
  }
  /// Advances in 1 ms steps to time `until`.
  void runTo(double until)
  {
    const int steps = static_cast<int>(std::lround((until - t) / 0.001));
    const double start = t;
    for (int i = 1; i <= steps; ++i)
    {
      t = start + i * 0.001;
      drive.advanceTo(t, sink);
    }
  }
  int count(uint32_t id) const
  {
    int n = 0;
    for (const auto& f : out)
      n += f.id == id;
    return n;
  }
};
}  // namespace

TEST(DriveSim, BootUpAndObjectDictionary)
{
  Bench b;
  b.drive.powerOn(0.0, b.sink);
  ASSERT_EQ(b.out.size(), 1u);
  EXPECT_EQ(b.out[0], Frame::make(0x701, {0x00}));
  EXPECT_EQ(b.drive.nmtState(), NmtState::kPreOperational);
  EXPECT_EQ(b.drive.state(), cia::State::kSwitchOnDisabled);
  // Device type: the exact answer frame (CiA 301: 43 00 10 00 + value).
  b.out.clear();
  b.send(makeSdoUpload(1, 0x1000, 0));
  ASSERT_EQ(b.out.size(), 1u);
  EXPECT_EQ(b.out[0], Frame::make(0x581, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  EXPECT_EQ(b.read(0x1017, 0), 100u);
  EXPECT_EQ(b.read(cia::kStatusword, 0) & 0x6F, 0x40u);  // switch on disabled (bits 0-3, 5, 6)
  EXPECT_EQ(b.read(0x1A00, 1), 0x60410010u);             // factory TPDO1: statusword only
  EXPECT_EQ(b.read(cia::kModesOfOperationDisplay, 0), 0u);
}

TEST(DriveSim, SdoAbortCodes)
{
  Bench b;
  b.drive.powerOn(0.0, b.sink);
  EXPECT_EQ(b.sdo(makeSdoUpload(1, 0x2100, 0)).value, kAbortNoObject);
  EXPECT_EQ(b.sdo(makeSdoUpload(1, 0x1017, 5)).value, kAbortNoSubIndex);
  EXPECT_EQ(b.write(cia::kStatusword, 0, 0, 2), kAbortReadOnly);
  EXPECT_EQ(b.write(cia::kPositionActual, 0, 0, 4), kAbortReadOnly);
  EXPECT_EQ(b.write(0x1017, 0, 100, 4), kAbortTypeLengthHigh);
  EXPECT_EQ(b.write(cia::kTargetVelocity, 0, 100, 2), kAbortTypeLengthLow);
  EXPECT_EQ(b.write(cia::kModesOfOperation, 0, 1, 1), kAbortInvalidValue);  // profile position
  EXPECT_EQ(b.write(cia::kModesOfOperation, 0, 3, 1), 0u);
  // Mapping: only with the PDO invalid and sub 0 = 0; only mappable objects; <= 64 bits.
  EXPECT_EQ(b.write(0x1A00, 0, 0, 1), kAbortDeviceState);  // TPDO1 is valid
  EXPECT_EQ(b.write(0x1800, 1, 0x80000181, 4), 0u);
  EXPECT_EQ(b.write(0x1A00, 1, 0x60640020, 4), kAbortDeviceState);  // sub 0 still 1
  EXPECT_EQ(b.write(0x1A00, 0, 0, 1), 0u);
  EXPECT_EQ(b.write(0x1A00, 1, 0x10170010, 4), kAbortNotMappable);
  EXPECT_EQ(b.write(0x1A00, 1, 0x60400010, 4), kAbortNotMappable);  // controlword is RPDO-only
  EXPECT_EQ(b.write(0x1A00, 1, 0x60640020, 4), 0u);
  EXPECT_EQ(b.write(0x1A00, 2, 0x60640020, 4), 0u);
  EXPECT_EQ(b.write(0x1A00, 3, 0x60410010, 4), 0u);
  EXPECT_EQ(b.write(0x1A00, 0, 3, 1), kAbortPdoLength);  // 80 bits
  EXPECT_EQ(b.write(0x1A00, 0, 9, 1), kAbortValueHigh);
  EXPECT_EQ(b.write(0x1800, 2, 255, 1), kAbortInvalidValue);  // only SYNC TPDOs
  // Changing the COB-ID of a valid PDO needs an invalidation first.
  EXPECT_EQ(b.write(0x1400, 1, 0x00000222, 4), kAbortInvalidValue);
  // Segmented download request: not supported by this server.
  EXPECT_EQ(b.sdo(Frame::make(0x601, {0x21, 0x08, 0x10, 0x00, 20, 0, 0, 0})).value,
            kAbortCommandSpecifier);
}

TEST(DriveSim, SdoOnlyControlFollowsTheFirstOrderLoop)
{
  DriveModelParams p;
  p.velocity_time_constant_s = 0.05;
  Bench b(p);
  b.drive.powerOn(0.0, b.sink);
  b.send(makeNmt(NmtCommand::kStart, 1));
  EXPECT_EQ(b.write(cia::kModesOfOperation, 0, 3, 1), 0u);
  EXPECT_EQ(b.write(cia::kControlword, 0, cia::kCmdShutdown, 2), 0u);
  EXPECT_EQ(b.write(cia::kControlword, 0, cia::kCmdSwitchOn, 2), 0u);
  EXPECT_EQ(b.write(cia::kControlword, 0, cia::kCmdEnableOperation, 2), 0u);
  EXPECT_EQ(b.drive.state(), cia::State::kOperationEnabled);
  EXPECT_EQ(b.read(cia::kStatusword, 0) & 0x6F, 0x27u);
  EXPECT_EQ(b.write(cia::kTargetVelocity, 0, 100000, 4), 0u);  // 1000 rpm
  const double t0 = b.t;
  b.runTo(t0 + 0.2);
  // Independent expectation: w(t) = W (1 - e^{-t/tau}), angle = W (t - tau (1 - e^{-t/tau})).
  const double W = 1000.0 * 2.0 * M_PI / 60.0, tau = 0.05, T = 0.2;
  const double w = W * (1.0 - std::exp(-T / tau));
  const double angle = W * (T - tau * (1.0 - std::exp(-T / tau)));
  EXPECT_NEAR(b.drive.motorVelocityRadS(), w, 1e-9);
  EXPECT_NEAR(b.drive.motorAngleRad(), angle, 1e-9);
  // Bus values: 0x606C rounded to 0.01 rpm, 0x6064 = floor(angle / 2 pi * 4096).
  EXPECT_EQ(static_cast<int32_t>(b.read(cia::kVelocityActual, 0)),
            static_cast<int32_t>(std::lround(w * 60.0 / (2 * M_PI) * 100.0)));
  EXPECT_EQ(static_cast<int32_t>(b.read(cia::kPositionActual, 0)),
            static_cast<int32_t>(std::floor(angle / (2 * M_PI) * 4096)));
  // Halt bit: decelerates to zero while staying enabled.
  EXPECT_EQ(b.write(cia::kControlword, 0, cia::kCmdEnableOperation | cia::kCwHalt, 2), 0u);
  b.runTo(b.t + 0.2);
  EXPECT_NEAR(b.drive.motorVelocityRadS(), 0.0, 1e-3);
  EXPECT_EQ(b.drive.state(), cia::State::kOperationEnabled);
  EXPECT_TRUE(b.read(cia::kStatusword, 0) & cia::kSwSpeedZero);
}

TEST(DriveSim, SpeedLimitFromTheGeometry)
{
  const auto geometry =
      cdpr_printer::core::loadGeometryFile(CDPR_CONFIG_DIR "/geometry/reference.yaml");
  const DriveModelParams p = driveModelFromGeometry(geometry);
  EXPECT_DOUBLE_EQ(p.max_speed_rpm, 4000.0);
  EXPECT_EQ(p.encoder_counts_per_turn, 4096);
  Bench b(p);
  b.drive.powerOn(0.0, b.sink);
  b.send(makeNmt(NmtCommand::kStart, 1));
  b.write(cia::kModesOfOperation, 0, 3, 1);
  b.write(cia::kControlword, 0, cia::kCmdShutdown, 2);
  b.write(cia::kControlword, 0, cia::kCmdEnableOperation, 2);
  b.write(cia::kTargetVelocity, 0, static_cast<uint32_t>(-500000), 4);  // -5000 rpm
  b.runTo(1.0);
  EXPECT_NEAR(b.drive.motorVelocityRadS(), -4000.0 * 2 * M_PI / 60.0, 1e-6);
  EXPECT_TRUE(b.drive.statusword() & cia::kSwInternalLimit);
}

TEST(DriveSim, HeartbeatNmtAndSyncTpdos)
{
  Bench b;
  b.drive.powerOn(0.0, b.sink);
  b.out.clear();
  b.runTo(1.05);
  EXPECT_EQ(b.count(0x701), 10);  // 100 ms heartbeat: t = 0.1 ... 1.0
  EXPECT_EQ(b.out.back(), Frame::make(0x701, {0x7F}));
  b.out.clear();
  b.send(makeSync());
  EXPECT_EQ(b.count(0x181), 0);            // no PDOs in pre-operational
  b.send(makeNmt(NmtCommand::kStart, 0));  // broadcast start
  b.send(makeSync());
  ASSERT_EQ(b.count(0x181), 1);
  EXPECT_EQ(b.out.back().dlc, 2);  // factory mapping: statusword
  b.out.clear();
  b.runTo(b.t + 0.101);
  EXPECT_EQ(b.count(0x701), 1);
  EXPECT_EQ(b.out.back(), Frame::make(0x701, {0x05}));
  // NMT addressed to another node is ignored; reset communication reboots.
  b.send(makeNmt(NmtCommand::kStop, 2));
  EXPECT_EQ(b.drive.nmtState(), NmtState::kOperational);
  b.out.clear();
  b.send(makeNmt(NmtCommand::kResetCommunication, 1));
  ASSERT_EQ(b.out.size(), 1u);
  EXPECT_EQ(b.out[0], Frame::make(0x701, {0x00}));
  EXPECT_EQ(b.drive.nmtState(), NmtState::kPreOperational);
}

TEST(DriveSim, RpdoControlAndConfiguredTpdos)
{
  Bench b;
  b.drive.powerOn(0.0, b.sink);
  // The project mapping (doc/can_protocol.md), by SDO.
  ASSERT_EQ(b.write(0x1400, 1, 0x80000201, 4), 0u);
  ASSERT_EQ(b.write(0x1600, 0, 0, 1), 0u);
  ASSERT_EQ(b.write(0x1600, 1, 0x60400010, 4), 0u);
  ASSERT_EQ(b.write(0x1600, 2, 0x60FF0020, 4), 0u);
  ASSERT_EQ(b.write(0x1600, 0, 2, 1), 0u);
  ASSERT_EQ(b.write(0x1400, 1, 0x201, 4), 0u);
  ASSERT_EQ(b.write(0x1800, 1, 0x80000181, 4), 0u);
  ASSERT_EQ(b.write(0x1A00, 0, 0, 1), 0u);
  ASSERT_EQ(b.write(0x1A00, 1, 0x60410010, 4), 0u);
  ASSERT_EQ(b.write(0x1A00, 2, 0x60640020, 4), 0u);
  ASSERT_EQ(b.write(0x1A00, 0, 2, 1), 0u);
  ASSERT_EQ(b.write(0x1800, 1, 0x181, 4), 0u);
  ASSERT_EQ(b.write(cia::kModesOfOperation, 0, 3, 1), 0u);
  b.send(makeNmt(NmtCommand::kStart, 1));
  auto rpdo = [&](uint16_t cw, int32_t v)
  {
    Frame f;
    f.id = 0x201;
    f.dlc = 6;
    putLe(f.data, 0, cw, 2);
    putLe(f.data, 2, static_cast<uint32_t>(v), 4);
    b.send(f);
  };
  rpdo(cia::kCmdShutdown, 0);
  rpdo(cia::kCmdSwitchOn, 0);
  rpdo(cia::kCmdEnableOperation, -300000);  // -3000 rpm
  EXPECT_EQ(b.drive.state(), cia::State::kOperationEnabled);
  EXPECT_EQ(b.drive.targetVelocityCentiRpm(), -300000);
  b.runTo(1.0);
  b.out.clear();
  b.send(makeSync());
  ASSERT_EQ(b.count(0x181), 1);
  const Frame& t1 = b.out.back();
  ASSERT_EQ(t1.dlc, 6);
  EXPECT_EQ(getLe(t1.data, 0, 2) & 0x6F, 0x27u);
  EXPECT_EQ(static_cast<int32_t>(getLe(t1.data, 2, 4)), b.drive.encoderCount());
  EXPECT_LT(b.drive.encoderCount(), -4096 * 40);  // ~ -3000 rpm for ~1 s: about -48 turns
  // A too short RPDO is not processed: EMCY 0x8210.
  b.out.clear();
  b.send(Frame::make(0x201, {0x0F, 0x00}));
  EXPECT_EQ(b.drive.targetVelocityCentiRpm(), -300000);
  ASSERT_EQ(b.count(0x081), 1);
  EXPECT_EQ(getLe(b.out.back().data, 0, 2), 0x8210u);
}

TEST(DriveSim, InjectedDriveFaultAndReset)
{
  Bench b;
  b.drive.powerOn(0.0, b.sink);
  b.send(makeNmt(NmtCommand::kStart, 1));
  b.write(cia::kModesOfOperation, 0, 3, 1);
  b.write(cia::kControlword, 0, cia::kCmdShutdown, 2);
  b.write(cia::kControlword, 0, cia::kCmdEnableOperation, 2);
  b.write(cia::kTargetVelocity, 0, 200000, 4);
  b.runTo(0.5);
  b.out.clear();
  // Over the bus: 0x2000 = 1 (drive fault).
  EXPECT_EQ(b.write(kSimFaultObject, 0, 1, 1), 0u);
  ASSERT_GE(b.count(0x081), 1);
  EXPECT_EQ(b.out.front(), Frame::make(0x081, {0x10, 0x23, 0x03, 0, 0, 0, 0, 0}));
  EXPECT_EQ(b.drive.state(), cia::State::kFaultReactionActive);
  b.runTo(1.0);
  EXPECT_EQ(b.drive.state(), cia::State::kFault);
  EXPECT_NEAR(b.drive.motorVelocityRadS(), 0.0, 0.1);
  EXPECT_EQ(b.read(cia::kErrorCode, 0), 0x2310u);
  b.out.clear();
  b.write(cia::kControlword, 0, 0x0000, 2);
  b.write(cia::kControlword, 0, cia::kCmdFaultReset, 2);
  EXPECT_EQ(b.drive.state(), cia::State::kSwitchOnDisabled);
  // The EMCY "error reset" comes before the SDO answer of the controlword write.
  ASSERT_EQ(b.count(0x081), 1);
  EXPECT_EQ(b.out[0], Frame::make(0x081, {0, 0, 0, 0, 0, 0, 0, 0}));
  EXPECT_EQ(b.read(cia::kErrorCode, 0), 0u);
}

TEST(DriveSim, SilenceAndHeartbeatLossAndMasterMonitoring)
{
  Bench b;
  b.drive.powerOn(0.0, b.sink);
  b.send(makeNmt(NmtCommand::kStart, 1));
  // Monitor the master (node 127) with 250 ms.
  ASSERT_EQ(b.write(0x1016, 1, (127u << 16) | 250u, 4), 0u);
  b.write(cia::kModesOfOperation, 0, 3, 1);
  b.write(cia::kControlword, 0, cia::kCmdShutdown, 2);
  b.write(cia::kControlword, 0, cia::kCmdEnableOperation, 2);
  b.send(makeHeartbeat(127, NmtState::kOperational));  // monitoring starts
  b.out.clear();
  b.drive.injectFault(InjectedFault::kHeartbeatLoss, 0.5, b.t, b.sink);
  b.runTo(b.t + 0.2);
  EXPECT_EQ(b.count(0x701), 0);
  b.send(makeHeartbeat(127, NmtState::kOperational));
  EXPECT_EQ(b.sdo(makeSdoUpload(1, 0x1017, 0)).value, 100u);  // SDO still answered
  b.runTo(b.t + 0.5);  // heartbeat loss over (0.5 s) -> heartbeats again
  EXPECT_GE(b.count(0x701), 2);
  EXPECT_EQ(b.drive.state(), cia::State::kFault);  // but master heartbeat was missing > 250 ms
  // The consumer timeout produced EMCY 0x8130.
  bool emcy = false;
  for (const auto& f : b.out)
    emcy = emcy || (f.id == 0x081 && getLe(f.data, 0, 2) == 0x8130);
  EXPECT_TRUE(emcy);

  Bench s;
  s.drive.powerOn(0.0, s.sink);
  s.out.clear();
  s.drive.injectFault(InjectedFault::kSilence, 0.0, 0.0, s.sink);
  s.send(makeSdoUpload(1, 0x1000, 0));
  s.runTo(1.0);
  EXPECT_TRUE(s.out.empty());  // nothing at all: no SDO answer, no heartbeat
  s.drive.clearInjectedFault();
  s.runTo(1.2);
  EXPECT_GE(s.count(0x701), 1);
}

TEST(DriveSim, SteppedBySimulatedTimeLikeThePlant)
{
  // Two drives stepped by dt from outside; angles integrate the speed exactly as the
  // closed form of the first-order loop (tau = 20 ms default) whatever the step size.
  DriveSimulator sim({1, 2});
  std::vector<Frame> out;
  const FrameSink sink = [&](const Frame& f) { out.push_back(f); };
  sim.powerOn(0.0, sink);
  for (uint8_t id : {1, 2})
  {
    SimulatedDrive& d = *sim.find(id);
    d.handleFrame(makeNmt(NmtCommand::kStart, id), 0.0, sink);
    d.writeObject(cia::kModesOfOperation, 0, 3, 1, 0.0, sink);
    d.writeObject(cia::kControlword, 0, cia::kCmdShutdown, 2, 0.0, sink);
    d.writeObject(cia::kControlword, 0, cia::kCmdEnableOperation, 2, 0.0, sink);
    d.writeObject(cia::kTargetVelocity, 0, id == 1 ? 300000 : static_cast<uint32_t>(-150000), 4,
                  0.0, sink);
  }
  for (int i = 0; i < 250; ++i)
    sim.step(0.004, sink);  // 1 s in 4 ms steps (the plant's step)
  const double tau = 0.02, T = 1.0;
  const double W1 = 3000.0 * 2 * M_PI / 60.0;
  EXPECT_NEAR(sim.find(1)->timeS(), 1.0, 1e-9);
  EXPECT_NEAR(sim.find(1)->motorAngleRad(), W1 * (T - tau * (1 - std::exp(-T / tau))), 1e-6);
  EXPECT_NEAR(sim.find(2)->motorAngleRad(), -0.5 * W1 * (T - tau * (1 - std::exp(-T / tau))), 1e-6);
  EXPECT_EQ(sim.find(3), nullptr);
}

TEST(DriveSim, RestrictedCobIdsAreRefusedForPdos)
{
  // CiA 301 7.3.5: NMT, SYNC, SDO, NMT error control and reserved IDs never carry a PDO.
  Bench b;
  b.drive.powerOn(0.0, b.sink);
  for (uint32_t id : {0x000u, 0x001u, 0x07Fu, 0x080u, 0x101u, 0x180u, 0x581u, 0x5FFu, 0x601u,
                      0x67Fu, 0x6E0u, 0x6FFu, 0x701u, 0x77Fu, 0x780u, 0x7FFu})
  {
    for (uint16_t index : {0x1800, 0x1801, 0x1400})
    {
      ASSERT_EQ(b.write(index, 1, 0x80000000u | (0x180u + 1u + ((index & 0x3) << 8)), 4), 0u);
      EXPECT_EQ(b.write(index, 1, id, 4), kAbortInvalidValue)
          << std::hex << "0x" << index << " COB-ID 0x" << id;
    }
  }
  ASSERT_EQ(b.write(0x1801, 1, 0x80000281u, 4), 0u);
  EXPECT_EQ(b.write(0x1801, 1, 0x00000281u, 4), 0u);  // the default is fine
  // Nothing on the restricted IDs after a SYNC.
  b.send(makeNmt(NmtCommand::kStart, 1));
  b.out.clear();
  b.send(makeSync());
  for (const auto& f : b.out)
    EXPECT_TRUE(f.id != 0x000 && f.id != 0x080 && f.id != 0x701) << std::hex << f.id;
}

namespace
{
/// A drive started by SDO in profile velocity at `rad_s`, watching the master (node 127).
void enableAt(Bench& b, double rad_s)
{
  b.drive.powerOn(0.0, b.sink);
  b.send(makeNmt(NmtCommand::kStart, 1));
  ASSERT_EQ(b.write(0x1016, 1, (127u << 16) | 250u, 4), 0u);
  b.write(cia::kModesOfOperation, 0, 3, 1);
  b.write(cia::kControlword, 0, cia::kCmdShutdown, 2);
  b.write(cia::kControlword, 0, cia::kCmdEnableOperation, 2);
  b.write(cia::kTargetVelocity, 0, static_cast<uint32_t>(cia::radPerSecToCentiRpm(rad_s)), 4);
  b.send(makeHeartbeat(127, NmtState::kOperational));
}
}  // namespace

TEST(DriveSim, HeartbeatLossLeavesTheDriveRunningUntilTheMasterActs)
{
  // What a master must handle: a drive whose heartbeat stops keeps turning as commanded
  // while it still hears the master's heartbeat; only a command (halt) or the loss of the
  // master's heartbeat stops it.
  Bench b;
  enableAt(b, 10.0);
  b.drive.injectFault(InjectedFault::kHeartbeatLoss, 0.0, b.t, b.sink);
  for (int i = 0; i < 10; ++i)
  {
    b.runTo(b.t + 0.1);
    b.send(makeHeartbeat(127, NmtState::kOperational));
  }
  EXPECT_EQ(b.drive.state(), cia::State::kOperationEnabled);
  EXPECT_NEAR(b.drive.motorVelocityRadS(), 10.0, 0.01);
  b.write(cia::kControlword, 0, cia::kCmdEnableOperation | cia::kCwHalt, 2);
  b.runTo(b.t + 0.1);
  EXPECT_NEAR(b.drive.motorVelocityRadS(), 0.0, 0.01);
  EXPECT_EQ(b.drive.state(), cia::State::kOperationEnabled);  // halted, holding
}

TEST(DriveSim, TransmitLossHearsAndActsButSendsNothing)
{
  Bench b;
  enableAt(b, 10.0);
  // Injected over the bus, as any SDO client would: the SDO answer is the last frame.
  b.out.clear();
  b.send(makeSdoDownload(1, kSimFaultObject, 0, static_cast<uint32_t>(InjectedFault::kTransmitLoss),
                         1));
  EXPECT_TRUE(b.out.empty());
  EXPECT_EQ(b.drive.activeFault(), InjectedFault::kTransmitLoss);
  b.send(makeSdoDownload(1, cia::kControlword, 0, cia::kCmdEnableOperation | cia::kCwHalt, 2));
  b.send(makeSync());
  b.runTo(b.t + 0.1);
  EXPECT_TRUE(b.out.empty()) << b.out.size() << " frames sent";
  EXPECT_NEAR(b.drive.motorVelocityRadS(), 0.0, 0.01);  // but the halt was applied
  // Its consumer watchdog still works: no master heartbeat for 250 ms -> fault.
  b.runTo(b.t + 0.3);
  EXPECT_EQ(b.drive.state(), cia::State::kFault);
  b.drive.clearInjectedFault();
  b.runTo(b.t + 0.2);
  EXPECT_GE(b.count(0x701), 1);
}
