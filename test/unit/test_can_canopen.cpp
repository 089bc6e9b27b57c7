// CANopen codec against frames written out by hand from CiA 301 (NMT 7.2.8.3.1, SYNC
// 7.2.5, EMCY 7.2.7, heartbeat 7.2.8.3.2, SDO 7.2.4.3) and CiA 402 state tables.
#include <gtest/gtest.h>

#include "cdpr_printer/can/canopen.h"
#include "cdpr_printer/can/cia402.h"
#include "cdpr_printer/can/cia402_state_machine.h"

using namespace cdpr_printer::can;
using namespace cdpr_printer::can::canopen;
namespace cia = cdpr_printer::can::cia402;

namespace
{
void expectFrame(const Frame& f, uint32_t id, std::initializer_list<uint8_t> bytes)
{
  EXPECT_EQ(f.id, id);
  ASSERT_EQ(f.dlc, bytes.size());
  int i = 0;
  for (uint8_t b : bytes)
  {
    EXPECT_EQ(f.data[i], b) << "byte " << i << " of 0x" << std::hex << id;
    ++i;
  }
  EXPECT_FALSE(f.extended);
  EXPECT_FALSE(f.rtr);
}
}  // namespace

TEST(CanopenCodec, Nmt)
{
  expectFrame(makeNmt(NmtCommand::kStart, 5), 0x000, {0x01, 0x05});
  expectFrame(makeNmt(NmtCommand::kStop, 1), 0x000, {0x02, 0x01});
  expectFrame(makeNmt(NmtCommand::kEnterPreOperational, 0), 0x000, {0x80, 0x00});
  expectFrame(makeNmt(NmtCommand::kResetNode, 3), 0x000, {0x81, 0x03});
  expectFrame(makeNmt(NmtCommand::kResetCommunication, 0), 0x000, {0x82, 0x00});
  NmtMessage m;
  ASSERT_TRUE(parseNmt(Frame::make(0x000, {0x82, 0x04}), m));
  EXPECT_EQ(m.command, NmtCommand::kResetCommunication);
  EXPECT_EQ(m.node_id, 4);
  EXPECT_FALSE(parseNmt(Frame::make(0x000, {0x03, 0x04}), m));  // no such command
  EXPECT_FALSE(parseNmt(Frame::make(0x000, {0x01}), m));        // NMT has 2 bytes
}

TEST(CanopenCodec, SyncHeartbeatBootUp)
{
  expectFrame(makeSync(), 0x080, {});
  expectFrame(makeSync(7), 0x080, {0x07});
  expectFrame(makeBootUp(3), 0x703, {0x00});
  expectFrame(makeHeartbeat(3, NmtState::kOperational), 0x703, {0x05});
  expectFrame(makeHeartbeat(127, NmtState::kPreOperational), 0x77F, {0x7F});
  expectFrame(makeHeartbeat(9, NmtState::kStopped), 0x709, {0x04});
  uint8_t node = 0;
  NmtState state;
  ASSERT_TRUE(parseHeartbeat(Frame::make(0x702, {0x85}), node, state));  // toggle bit set
  EXPECT_EQ(node, 2);
  EXPECT_EQ(state, NmtState::kOperational);
  EXPECT_FALSE(parseHeartbeat(Frame::make(0x702, {0x06}), node, state));
  EXPECT_FALSE(parseHeartbeat(Frame::make(0x702, {0x05, 0x00}), node, state));
  EXPECT_FALSE(parseHeartbeat(Frame::make(0x700, {0x05}), node, state));  // node 0
}

TEST(CanopenCodec, Emcy)
{
  expectFrame(makeEmcy(2, 0x2310, 0x03), 0x082, {0x10, 0x23, 0x03, 0, 0, 0, 0, 0});
  expectFrame(makeEmcy(4, 0x8130, 0x11, {1, 2, 3, 4, 5}), 0x084, {0x30, 0x81, 0x11, 1, 2, 3, 4, 5});
  Emcy e;
  ASSERT_TRUE(parseEmcy(Frame::make(0x081, {0x10, 0x32, 0x05, 0, 0, 0, 0, 0xAB}), e));
  EXPECT_EQ(e.node_id, 1);
  EXPECT_EQ(e.error_code, 0x3210);
  EXPECT_EQ(e.error_register, 0x05);
  EXPECT_EQ(e.manufacturer[4], 0xAB);
  EXPECT_STREQ(emcyText(0x3210), "DC link over-voltage");
  EXPECT_STREQ(emcyText(0x3299), "voltage");
  EXPECT_FALSE(parseEmcy(makeSync(), e));  // 0x080 is SYNC, not an EMCY
}

TEST(CanopenCodec, SdoExpeditedRequests)
{
  // Write 0x1017:00 (UNSIGNED16) = 100 ms: ccs=1, n=2, e=1, s=1 -> 0x2B.
  expectFrame(makeSdoDownload(1, 0x1017, 0x00, 100, 2), 0x601,
              {0x2B, 0x17, 0x10, 0x00, 0x64, 0, 0, 0});
  // Write 0x6060:00 (INTEGER8) = 3 -> 0x2F.
  expectFrame(makeSdoDownload(1, 0x6060, 0x00, 3, 1), 0x601,
              {0x2F, 0x60, 0x60, 0x00, 0x03, 0, 0, 0});
  // Write 0x1400:01 (UNSIGNED32) = 0x80000201 -> 0x23.
  expectFrame(makeSdoDownload(1, 0x1400, 0x01, 0x80000201, 4), 0x601,
              {0x23, 0x00, 0x14, 0x01, 0x01, 0x02, 0x00, 0x80});
  // Write 0x60FF:00 (INTEGER32) = -100000 (-1000 rpm in 0.01 rpm).
  expectFrame(makeSdoDownload(4, 0x60FF, 0x00, static_cast<uint32_t>(-100000), 4), 0x604,
              {0x23, 0xFF, 0x60, 0x00, 0x60, 0x79, 0xFE, 0xFF});
  // Read 0x6041:00.
  expectFrame(makeSdoUpload(1, 0x6041, 0x00), 0x601, {0x40, 0x41, 0x60, 0x00, 0, 0, 0, 0});
}

TEST(CanopenCodec, SdoServerAnswers)
{
  expectFrame(makeSdoDownloadResponse(1, 0x1017, 0), 0x581, {0x60, 0x17, 0x10, 0x00, 0, 0, 0, 0});
  expectFrame(makeSdoUploadResponse(1, 0x6041, 0, 0x0237, 2), 0x581,
              {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0});
  expectFrame(makeSdoUploadResponse(2, 0x1000, 0, 0x00020192, 4), 0x582,
              {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00});
  expectFrame(makeSdoUploadResponse(2, 0x6061, 0, 3, 1), 0x582,
              {0x4F, 0x61, 0x60, 0x00, 3, 0, 0, 0});
  expectFrame(makeSdoAbort(1, 0x2100, 0, kAbortNoObject), 0x581,
              {0x80, 0x00, 0x21, 0x00, 0x00, 0x00, 0x02, 0x06});
  expectFrame(makeSdoAbort(1, 0x1017, 0, kAbortTimeout, false), 0x601,
              {0x80, 0x17, 0x10, 0x00, 0x00, 0x00, 0x04, 0x05});
}

TEST(CanopenCodec, SdoParsing)
{
  SdoMessage m;
  ASSERT_TRUE(parseSdo(Frame::make(0x581, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0xEE, 0xEE}), m));
  EXPECT_EQ(m.type, SdoMessage::Type::kUploadResponse);
  EXPECT_EQ(m.index, 0x6041);
  EXPECT_EQ(m.size, 2);
  EXPECT_EQ(m.value, 0x0237u);  // bytes beyond the size are not data
  ASSERT_TRUE(parseSdo(Frame::make(0x585, {0x80, 0x60, 0x60, 0x00, 0x30, 0x00, 0x09, 0x06}), m));
  EXPECT_EQ(m.type, SdoMessage::Type::kAbort);
  EXPECT_EQ(m.node_id, 5);
  EXPECT_EQ(m.value, 0x06090030u);
  EXPECT_STREQ(sdoAbortText(m.value), "invalid value for parameter");
  ASSERT_TRUE(parseSdo(Frame::make(0x603, {0x22, 0x17, 0x10, 0x00, 0x64, 0, 0, 0}), m));
  EXPECT_EQ(m.type, SdoMessage::Type::kDownloadRequest);
  EXPECT_EQ(m.size, 0);  // expedited, size not indicated
  EXPECT_EQ(m.value, 100u);
  ASSERT_TRUE(parseSdo(Frame::make(0x603, {0x40, 0x64, 0x60, 0x00, 0, 0, 0, 0}), m));
  EXPECT_EQ(m.type, SdoMessage::Type::kUploadRequest);
  EXPECT_EQ(m.index, 0x6064);
  // Segmented initiate (0x21: e = 0, s = 1) is not expedited.
  ASSERT_TRUE(parseSdo(Frame::make(0x603, {0x21, 0x08, 0x10, 0x00, 20, 0, 0, 0}), m));
  EXPECT_EQ(m.type, SdoMessage::Type::kUnsupported);
  ASSERT_TRUE(parseSdo(Frame::make(0x581, {0x60, 0x17, 0x10, 0x00}), m));  // 4 bytes
  EXPECT_EQ(m.type, SdoMessage::Type::kUnsupported);
  EXPECT_FALSE(parseSdo(Frame::make(0x181, {0, 0, 0, 0, 0, 0, 0, 0}), m));
}

TEST(CanopenCodec, PdoHelpers)
{
  EXPECT_EQ((PdoEntry{0x60FF, 0x00, 32}.encode()), 0x60FF0020u);
  EXPECT_EQ((PdoEntry{0x6041, 0x00, 16}.encode()), 0x60410010u);
  const PdoEntry e = PdoEntry::decode(0x606C0020);
  EXPECT_EQ(e.index, 0x606C);
  EXPECT_EQ(e.bits, 32);
  // RPDO1 of this project: controlword 0x000F, target 1000 rpm = 100000 (0x000186A0).
  std::array<uint8_t, 8> d{};
  putLe(d, 0, 0x000F, 2);
  putLe(d, 2, 100000, 4);
  const std::array<uint8_t, 8> expected = {0x0F, 0x00, 0xA0, 0x86, 0x01, 0x00, 0, 0};
  EXPECT_EQ(d, expected);
  EXPECT_EQ(signExtend(0xFF, 1), -1);
  EXPECT_EQ(signExtend(0x7F, 1), 127);
  EXPECT_EQ(signExtend(0x8000, 2), -32768);
  EXPECT_EQ(static_cast<int32_t>(getLe(d, 2, 4)), 100000);
}

TEST(Cia402, StatuswordDecoding)
{
  // CiA 402 table: xxxx xxxx x0xx 0000 etc., with remote (bit 9) and other bits set.
  EXPECT_EQ(cia::decodeStatusword(0x0000), cia::State::kNotReadyToSwitchOn);
  EXPECT_EQ(cia::decodeStatusword(0x0250), cia::State::kSwitchOnDisabled);
  EXPECT_EQ(cia::decodeStatusword(0x0231), cia::State::kReadyToSwitchOn);
  EXPECT_EQ(cia::decodeStatusword(0x0233), cia::State::kSwitchedOn);
  EXPECT_EQ(cia::decodeStatusword(0x1637), cia::State::kOperationEnabled);
  EXPECT_EQ(cia::decodeStatusword(0x0217), cia::State::kQuickStopActive);
  EXPECT_EQ(cia::decodeStatusword(0x021F), cia::State::kFaultReactionActive);
  EXPECT_EQ(cia::decodeStatusword(0x0218), cia::State::kFault);
  EXPECT_EQ(cia::decodeStatusword(0x0208), cia::State::kFault);
  for (auto s :
       {cia::State::kSwitchOnDisabled, cia::State::kReadyToSwitchOn, cia::State::kSwitchedOn,
        cia::State::kOperationEnabled, cia::State::kQuickStopActive,
        cia::State::kFaultReactionActive, cia::State::kFault})
  {
    EXPECT_EQ(cia::decodeStatusword(cia::statusBits(s)), s) << cia::toString(s);
  }
}

TEST(Cia402, DeviceStateMachineTransitions)
{
  cia::StateMachine m;
  EXPECT_EQ(m.state(), cia::State::kNotReadyToSwitchOn);
  m.powerOn();
  EXPECT_EQ(m.state(), cia::State::kSwitchOnDisabled);
  EXPECT_FALSE(m.applyControlword(cia::kCmdEnableOperation));  // not allowed from here
  EXPECT_TRUE(m.applyControlword(cia::kCmdShutdown));          // 2
  EXPECT_EQ(m.state(), cia::State::kReadyToSwitchOn);
  EXPECT_TRUE(m.applyControlword(cia::kCmdSwitchOn));  // 3
  EXPECT_EQ(m.state(), cia::State::kSwitchedOn);
  EXPECT_TRUE(m.applyControlword(cia::kCmdEnableOperation));  // 4
  EXPECT_EQ(m.state(), cia::State::kOperationEnabled);
  EXPECT_FALSE(m.applyControlword(cia::kCmdEnableOperation | cia::kCwHalt));  // halt: stays
  EXPECT_TRUE(m.applyControlword(cia::kCmdDisableOperation));                 // 5
  EXPECT_EQ(m.state(), cia::State::kSwitchedOn);
  m.applyControlword(cia::kCmdEnableOperation);
  EXPECT_TRUE(m.applyControlword(cia::kCmdQuickStop));  // 11
  EXPECT_EQ(m.state(), cia::State::kQuickStopActive);
  EXPECT_TRUE(m.applyControlword(cia::kCmdDisableVoltage));  // 12
  EXPECT_EQ(m.state(), cia::State::kSwitchOnDisabled);
  m.applyControlword(cia::kCmdShutdown);
  m.applyControlword(cia::kCmdEnableOperation);  // 3+4 at once from ready to switch on
  EXPECT_EQ(m.state(), cia::State::kOperationEnabled);
  m.fault();  // 13
  EXPECT_EQ(m.state(), cia::State::kFaultReactionActive);
  EXPECT_FALSE(m.applyControlword(cia::kCmdFaultReset));  // not during the reaction
  m.faultReactionDone();                                  // 14
  EXPECT_EQ(m.state(), cia::State::kFault);
  EXPECT_FALSE(m.applyControlword(cia::kCmdFaultReset));  // bit 7 already high: no edge
  m.applyControlword(0x0000);
  EXPECT_TRUE(m.applyControlword(cia::kCmdFaultReset));  // 15 on the rising edge
  EXPECT_EQ(m.state(), cia::State::kSwitchOnDisabled);
}

TEST(Cia402, MasterWalksToOperationEnabled)
{
  // Follow nextControlword() through the device machine from every start state.
  for (auto start : {cia::State::kSwitchOnDisabled, cia::State::kReadyToSwitchOn,
                     cia::State::kSwitchedOn, cia::State::kQuickStopActive})
  {
    cia::StateMachine m;
    m.powerOn();
    if (start == cia::State::kReadyToSwitchOn || start == cia::State::kSwitchedOn)
      m.applyControlword(cia::kCmdShutdown);
    if (start == cia::State::kSwitchedOn)
      m.applyControlword(cia::kCmdSwitchOn);
    if (start == cia::State::kQuickStopActive)
    {
      m.applyControlword(cia::kCmdShutdown);
      m.applyControlword(cia::kCmdEnableOperation);
      m.applyControlword(cia::kCmdQuickStop);
    }
    ASSERT_EQ(m.state(), start);
    for (int i = 0; i < 5; ++i)
      m.applyControlword(cia::nextControlword(m.state(), true, false));
    EXPECT_EQ(m.state(), cia::State::kOperationEnabled) << cia::toString(start);
    for (int i = 0; i < 3; ++i)
      m.applyControlword(cia::nextControlword(m.state(), false, false));
    EXPECT_EQ(m.state(), cia::State::kReadyToSwitchOn);
  }
  EXPECT_EQ(cia::nextControlword(cia::State::kFault, true, false), 0x0000);
  EXPECT_EQ(cia::nextControlword(cia::State::kFault, true, true), 0x0080);
}

TEST(Cia402, UnitConversions)
{
  // 1000 rpm = 1000 * 2 pi / 60 rad/s = 104.7197551 rad/s = 100000 in 0.01 rpm.
  EXPECT_EQ(cia::radPerSecToCentiRpm(1000.0 * 2.0 * M_PI / 60.0), 100000);
  EXPECT_EQ(cia::radPerSecToCentiRpm(-2.0 * M_PI), -6000);  // -60 rpm
  EXPECT_NEAR(cia::centiRpmToRadPerSec(400000), 4000.0 * 2.0 * M_PI / 60.0, 1e-12);
  EXPECT_EQ(cia::radPerSecToCentiRpm(0.0001), 0);  // below the 0.01 rpm resolution
}
