// The layers under the winch master, each on its own: the PDO table and the configuration
// it produces (run against a simulated drive), the CANopen node (boot, SDO configurator,
// heartbeat consumer, EMCY) and the CiA 402 profile (process data, fault reset, stop).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "cdpr_printer/can/remote_node.h"
#include "cdpr_printer/can/cia402_drive.h"
#include "cdpr_printer/can/pdo_mapping.h"
#include "cdpr_printer/sim/drive_simulator.h"

using namespace cdpr_printer::can;
using namespace cdpr_printer::can::canopen;
namespace cia = cdpr_printer::can::cia402;

TEST(PdoTable, ConfigurationSetsUpExactlyTheTableOnADrive)
{
  WinchDriverConfig config;
  const std::vector<SdoStep> steps = makeConfigurationSteps(3, config);
  ASSERT_FALSE(steps.empty());
  EXPECT_FALSE(steps.front().write);
  EXPECT_EQ(steps.front().index, 0x1000);
  EXPECT_EQ(steps.back().index, cia::kModesOfOperationDisplay);
  // Every step is accepted by a simulated drive, in order, and leaves the table's mapping.
  cdpr_printer::sim::SimulatedDrive drive(3);
  std::vector<Frame> out;
  const FrameSink sink = [&](const Frame& f) { out.push_back(f); };
  drive.powerOn(0.0, sink);
  for (const SdoStep& s : steps)
  {
    if (s.write)
    {
      EXPECT_EQ(drive.writeObject(s.index, s.subindex, s.value, s.size, 0.0, sink), 0u)
          << std::hex << s.index << ":" << int(s.subindex);
    }
    else
    {
      uint32_t value = 0;
      uint8_t size = 0;
      ASSERT_EQ(drive.readObject(s.index, s.subindex, value, size), 0u);
      EXPECT_EQ(value & s.mask, s.value & s.mask);
    }
  }
  for (const PdoMap& p : kWinchPdos)
  {
    const uint16_t parameter = static_cast<uint16_t>((p.transmit ? 0x1800 : 0x1400) + p.number);
    const uint16_t mapping = static_cast<uint16_t>((p.transmit ? 0x1A00 : 0x1600) + p.number);
    uint32_t v = 0;
    uint8_t size = 0;
    drive.readObject(parameter, 1, v, size);
    EXPECT_EQ(v, p.cobId(3));  // valid
    drive.readObject(parameter, 2, v, size);
    EXPECT_EQ(v, p.transmission_type);
    drive.readObject(mapping, 0, v, size);
    ASSERT_EQ(v, static_cast<uint32_t>(p.count));
    for (int i = 0; i < p.count; ++i)
    {
      drive.readObject(mapping, static_cast<uint8_t>(i + 1), v, size);
      EXPECT_EQ(v, p.entries[i].encode());
    }
  }
  uint32_t v = 0;
  uint8_t size = 0;
  drive.readObject(0x1802, 1, v, size);
  EXPECT_NE(v & 0x80000000u, 0u);  // unused PDOs invalid
  drive.readObject(0x1401, 1, v, size);
  EXPECT_NE(v & 0x80000000u, 0u);
  EXPECT_EQ(makeCommandRpdo(3, 0x010F, -1234), Frame::make(0x203, {0x0F, 0x01, 0x2E, 0xFB, 0xFF, 0xFF}));
}

namespace
{
Frame sdoAnswerTo(const Frame& request)
{
  SdoMessage m;
  EXPECT_TRUE(parseSdo(request, m));
  if (m.type == SdoMessage::Type::kUploadRequest)
    return makeSdoUploadResponse(m.node_id, m.index, m.subindex, 0x00020192, 4);
  return makeSdoDownloadResponse(m.node_id, m.index, m.subindex);
}
}  // namespace

TEST(RemoteNodeLayer, BootConfiguresStartsAndLosesTheHeartbeat)
{
  std::vector<SdoStep> steps = {{false, 0x1000, 0, 0x0192, 4, 0xFFFF},
                                {true, 0x1017, 0, 100, 2, 0}};
  NodeTiming timing;
  RemoteNode node(5, steps, timing);
  FrameBatch out;
  node.restartBoot(0, out);
  ASSERT_EQ(out.count, 1);
  EXPECT_EQ(out.frames[0], makeNmt(NmtCommand::kResetCommunication, 5));
  out.count = 0;
  EXPECT_FALSE(node.onHeartbeat(makeBootUp(5), 1000, out));
  EXPECT_EQ(node.link(), DriveLink::kConfiguring);
  ASSERT_EQ(out.count, 1);
  const Frame first = out.frames[0];
  out.count = 0;
  EXPECT_FALSE(node.onSdo(sdoAnswerTo(first), 2000, out));
  ASSERT_EQ(out.count, 1);
  const Frame second = out.frames[0];
  out.count = 0;
  EXPECT_FALSE(node.onSdo(sdoAnswerTo(second), 3000, out));
  ASSERT_EQ(out.count, 1);
  EXPECT_EQ(out.frames[0], makeNmt(NmtCommand::kStart, 5));
  EXPECT_EQ(node.link(), DriveLink::kStarting);
  EXPECT_FALSE(node.onHeartbeat(makeHeartbeat(5, NmtState::kOperational), 4000, out));
  EXPECT_EQ(node.link(), DriveLink::kOperational);
  // Heartbeat consumer.
  EXPECT_FALSE(node.runTimers(4000 + timing.heartbeat_timeout_ns, out));
  EXPECT_TRUE(node.runTimers(4001 + timing.heartbeat_timeout_ns, out));
  EXPECT_EQ(node.link(), DriveLink::kFailed);
  EXPECT_EQ(std::string(node.failure()), "drive 5 heartbeat lost");
  // EMCY.
  EXPECT_TRUE(node.onEmcy(makeEmcy(5, 0x2310, 0x03)));
  EXPECT_EQ(node.emcyCode(), 0x2310);
  EXPECT_NE(std::string(node.failure()).find("EMCY 0x2310"), std::string::npos);
  node.clearFault();
  EXPECT_EQ(node.emcyCode(), 0);
}

TEST(RemoteNodeLayer, SdoAbortAndTimeoutFailTheConfiguration)
{
  NodeTiming timing;
  timing.sdo_retries = 1;
  RemoteNode node(2, {{true, 0x6060, 0, 3, 1, 0}}, timing);
  FrameBatch out;
  node.restartBoot(0, out);
  node.onHeartbeat(makeBootUp(2), 0, out);
  EXPECT_TRUE(node.onSdo(makeSdoAbort(2, 0x6060, 0, kAbortInvalidValue), 10, out));
  EXPECT_NE(std::string(node.faultText().data()).find("SDO abort 0x06090030"), std::string::npos);
  node.restartBoot(100, out);
  node.onHeartbeat(makeBootUp(2), 100, out);
  EXPECT_FALSE(node.runTimers(100 + timing.sdo_timeout_ns + 1, out));  // retry
  EXPECT_TRUE(node.runTimers(100 + 2 * timing.sdo_timeout_ns + 2, out));
  EXPECT_NE(std::string(node.faultText().data()).find("SDO timeout (2 attempts"),
            std::string::npos)
      << node.faultText().data();
}

namespace
{
Frame statusPosition(uint16_t statusword, int32_t count)
{
  Frame f;
  f.id = 0x181;
  f.dlc = 6;
  putLe(f.data, 0, statusword, 2);
  putLe(f.data, 2, static_cast<uint32_t>(count), 4);
  return f;
}
}  // namespace

TEST(Cia402Layer, PositionUnwrapsAndRejectsJumps)
{
  Cia402Drive drive(4000.0, 4096);
  const uint16_t enabled = cia::statusBits(cia::State::kOperationEnabled);
  EXPECT_EQ(drive.onStatusPosition(statusPosition(enabled, 2147483000), 0),
            Cia402Drive::Sample::kAccepted);
  // 10 ms later across the INTEGER32 wrap: +1296 counts.
  EXPECT_EQ(drive.onStatusPosition(statusPosition(enabled, -2147483000), 10000000),
            Cia402Drive::Sample::kAccepted);
  EXPECT_EQ(drive.totalCounts(), 2147483000LL + 1296);
  // 4000 rpm for 10 ms is 2731 counts: a jump of 100000 is a corrupted frame.
  EXPECT_EQ(drive.onStatusPosition(statusPosition(enabled, -2147383000), 20000000),
            Cia402Drive::Sample::kRejected);
  EXPECT_EQ(drive.rejected(), 1u);
  Frame short_frame = statusPosition(enabled, 0);
  short_frame.dlc = 4;
  EXPECT_EQ(drive.onStatusPosition(short_frame, 30000000), Cia402Drive::Sample::kRejected);
}

TEST(Cia402Layer, FaultResetHandshakeAndStopEscalation)
{
  Cia402Drive drive(4000.0, 4096);
  const uint16_t fault = cia::statusBits(cia::State::kFault);
  EXPECT_EQ(drive.onStatusPosition(statusPosition(fault, 0), 0), Cia402Drive::Sample::kFault);
  drive.requestFaultReset(0);
  EXPECT_EQ(drive.onStatusPosition(statusPosition(fault, 0), 1), Cia402Drive::Sample::kAccepted);
  EXPECT_EQ(drive.controlword(true, true), cia::kCmdDisableVoltage);
  EXPECT_EQ(drive.controlword(true, true), cia::kCmdFaultReset);  // the rising edge
  EXPECT_FALSE(drive.faultResetFailed(500000000));
  EXPECT_TRUE(drive.faultResetFailed(1000000001));  // still in fault after 1 s
  // Stop escalation from operation enabled.
  const uint16_t moving = cia::statusBits(cia::State::kOperationEnabled);
  drive.onStatusPosition(statusPosition(moving, 0), 2000000000);
  EXPECT_EQ(drive.stopControlword(StopStep::kHalt), cia::kCmdEnableOperation | cia::kCwHalt);
  EXPECT_EQ(drive.stopControlword(StopStep::kQuickStop), cia::kCmdQuickStop);
  EXPECT_EQ(drive.stopControlword(StopStep::kDisableVoltage), cia::kCmdDisableVoltage);
  EXPECT_FALSE(drive.standstillSince(2000000000));  // moving: no speed-zero bit
  drive.onStatusPosition(statusPosition(moving | cia::kSwSpeedZero, 0), 2010000000);
  EXPECT_TRUE(drive.standstillSince(2000000000));
  EXPECT_FALSE(drive.standstillSince(2010000001));  // only statuswords after the stop count
}
