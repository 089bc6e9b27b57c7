// Frame conversion, SocketCAN filter/error-mask construction, error-frame decoding,
// bus URLs and the clear failure of PF_CAN on a kernel without AF_CAN.
#include <gtest/gtest.h>
#include <linux/can/error.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstring>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/error_frame.h"
#include "cdpr_printer/can/socketcan_bus.h"
#include "cdpr_printer/can/unix_can_bus.h"

using namespace cdpr_printer::can;

TEST(CanFrame, StandardFrameToKernelIsTheSixteenByteLayout)
{
  const Frame f = Frame::make(0x181, {0x37, 0x02, 0x10, 0x27, 0x00, 0x00});
  const struct can_frame raw = toKernelFrame(f);
  EXPECT_EQ(raw.can_id, 0x181u);
  EXPECT_EQ(raw.can_dlc, 6);
  const uint8_t expected[6] = {0x37, 0x02, 0x10, 0x27, 0x00, 0x00};
  EXPECT_EQ(std::memcmp(raw.data, expected, 6), 0);
  // Byte 0-3 id (little endian on x86/arm), byte 4 dlc, bytes 8-15 data (linux/can.h).
  uint8_t bytes[16];
  std::memcpy(bytes, &raw, 16);
  EXPECT_EQ(bytes[0], 0x81);
  EXPECT_EQ(bytes[1], 0x01);
  EXPECT_EQ(bytes[4], 6);
  EXPECT_EQ(bytes[8], 0x37);
  EXPECT_EQ(bytes[13], 0x00);
}

TEST(CanFrame, FlagsRoundTrip)
{
  Frame ext;
  ext.id = 0x18FF50E5;
  ext.extended = true;
  ext.dlc = 2;
  ext.data[0] = 0xAA;
  ext.data[1] = 0x55;
  struct can_frame raw = toKernelFrame(ext);
  EXPECT_EQ(raw.can_id, 0x18FF50E5u | CAN_EFF_FLAG);
  EXPECT_EQ(fromKernelFrame(raw), ext);

  Frame rtr;
  rtr.id = 0x701;
  rtr.rtr = true;
  rtr.dlc = 1;
  raw = toKernelFrame(rtr);
  EXPECT_EQ(raw.can_id, 0x701u | CAN_RTR_FLAG);
  const Frame back = fromKernelFrame(raw);
  EXPECT_TRUE(back.rtr);
  EXPECT_FALSE(back.extended);
  EXPECT_EQ(back.id, 0x701u);

  // Identifier bits beyond 11 are masked for standard frames; dlc > 8 is clamped.
  Frame big;
  big.id = 0xFFF;
  big.dlc = 12;
  raw = toKernelFrame(big);
  EXPECT_EQ(raw.can_id, 0x7FFu);
  EXPECT_EQ(raw.can_dlc, 8);
  struct can_frame bad
  {
  };
  bad.can_id = 0x123;
  bad.can_dlc = 15;
  EXPECT_EQ(fromKernelFrame(bad).dlc, 8);
}

TEST(CanFrame, Format)
{
  char text[64];
  formatFrame(Frame::make(0x601, {0x40, 0x41, 0x60, 0x00}), text, sizeof(text));
  EXPECT_STREQ(text, "0x601 [4] 40 41 60 00");
}

TEST(SocketCanFilters, ExactlyTheMasterReceiveIds)
{
  const auto filters = makeMasterFilters({1, 2, 3, 4});
  EXPECT_EQ(filters.size(), 4u * 7u);
  auto accepts = [&](canid_t id)
  {
    struct can_frame raw
    {
    };
    raw.can_id = id;
    return filterAccepts(filters, raw);
  };
  for (canid_t node = 1; node <= 4; ++node)
  {
    for (canid_t function : {0x080u, 0x180u, 0x280u, 0x380u, 0x480u, 0x580u, 0x700u})
    {
      EXPECT_TRUE(accepts(function + node)) << std::hex << function + node;
    }
    // What the master sends itself, or other masters' traffic: not wanted.
    EXPECT_FALSE(accepts(0x200 + node));
    EXPECT_FALSE(accepts(0x600 + node));
    EXPECT_FALSE(accepts((0x180 + node) | CAN_RTR_FLAG));
    EXPECT_FALSE(accepts((0x180 + node) | CAN_EFF_FLAG));
  }
  EXPECT_FALSE(accepts(0x185));  // node 5 is not ours
  EXPECT_FALSE(accepts(0x000));  // NMT
  EXPECT_FALSE(accepts(0x080));  // SYNC
  for (const auto& f : filters)
  {
    EXPECT_EQ(f.can_mask, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG);
  }
}

TEST(SocketCanFilters, ErrorMaskHasSafetyClassesButNotArbitration)
{
  const can_err_mask_t m = masterErrorMask();
  EXPECT_TRUE(m & CAN_ERR_BUSOFF);
  EXPECT_TRUE(m & CAN_ERR_CRTL);
  EXPECT_TRUE(m & CAN_ERR_ACK);
  EXPECT_TRUE(m & CAN_ERR_RESTARTED);
  EXPECT_TRUE(m & CAN_ERR_TX_TIMEOUT);
  EXPECT_FALSE(m & CAN_ERR_LOSTARB);
  EXPECT_EQ(m & ~CAN_ERR_MASK, 0u);
}

TEST(ErrorFrames, BusOffAndCountersFromKernelLayout)
{
  // A bus-off frame as a driver sends it: class BUSOFF | CRTL (TX passive), counters.
  struct can_frame raw
  {
  };
  raw.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF | CAN_ERR_CRTL;
  raw.can_dlc = CAN_ERR_DLC;
  raw.data[1] = CAN_ERR_CRTL_TX_PASSIVE;
  raw.data[6] = 255;
  raw.data[7] = 3;
  const Frame f = fromKernelFrame(raw);
  ASSERT_TRUE(f.error);
  const BusErrorInfo info = decodeErrorFrame(f);
  EXPECT_TRUE(info.bus_off);
  EXPECT_TRUE(info.fatal());
  EXPECT_TRUE(info.error_passive);
  EXPECT_EQ(info.tx_error_count, 255);
  EXPECT_EQ(info.rx_error_count, 3);
  EXPECT_NE(info.text.find("bus-off"), std::string::npos);
  EXPECT_NE(info.text.find("TX error passive"), std::string::npos);
  EXPECT_NE(info.text.find("tx_err=255 rx_err=3"), std::string::npos);
}

TEST(ErrorFrames, OtherClasses)
{
  Frame f;
  f.error = true;
  f.dlc = 8;
  f.id = CAN_ERR_ACK;
  BusErrorInfo info = decodeErrorFrame(f);
  EXPECT_TRUE(info.no_ack);
  EXPECT_FALSE(info.fatal());
  EXPECT_NE(info.text.find("no ACK"), std::string::npos);

  f.id = CAN_ERR_PROT;
  f.data[2] = CAN_ERR_PROT_STUFF;
  f.data[3] = CAN_ERR_PROT_LOC_CRC_SEQ;
  info = decodeErrorFrame(f);
  EXPECT_TRUE(info.protocol_violation);
  EXPECT_NE(info.text.find("bit stuffing error"), std::string::npos);

  f = Frame();
  f.error = true;
  f.dlc = 8;
  f.id = CAN_ERR_CRTL;
  f.data[1] = CAN_ERR_CRTL_RX_OVERFLOW;
  info = decodeErrorFrame(f);
  EXPECT_TRUE(info.controller_overflow);

  f.id = CAN_ERR_RESTARTED;
  f.data[1] = 0;
  EXPECT_TRUE(decodeErrorFrame(f).restarted);
  EXPECT_TRUE(decodeErrorFrame(makeRestartedErrorFrame()).restarted);
  EXPECT_TRUE(decodeErrorFrame(makeBusOffErrorFrame()).bus_off);
  EXPECT_TRUE(decodeErrorFrame(makeErrorPassiveFrame(130, 0)).error_passive);

  EXPECT_EQ(decodeErrorFrame(Frame::make(0x181, {})).classes, 0u);
}

TEST(BusUrl, Parsing)
{
  BusUrl u = parseBusUrl("socketcan://can0");
  EXPECT_EQ(u.scheme, BusUrl::Scheme::kSocketCan);
  EXPECT_EQ(u.target, "can0");
  u = parseBusUrl("unix:///tmp/x.sock");
  EXPECT_EQ(u.scheme, BusUrl::Scheme::kUnix);
  EXPECT_EQ(u.target, "/tmp/x.sock");
  EXPECT_THROW(parseBusUrl("can0"), BusError);
  EXPECT_THROW(parseBusUrl("socketcan://"), BusError);
  EXPECT_THROW(parseBusUrl("socketcan://averyveryverylongname"), BusError);
  EXPECT_THROW(parseBusUrl("unix://relative.sock"), BusError);
  EXPECT_THROW(parseBusUrl("unix:///" + std::string(120, 'a')), BusError);
}

TEST(SocketCanBus, OpeningFailsWithAClearMessageWithoutAfCan)
{
  const int probe = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (probe >= 0)
  {
    ::close(probe);
    // This kernel has SocketCAN: opening a non-existent interface must fail clearly.
    try
    {
      SocketCanBus bus("nosuchcan9");
      FAIL() << "opened a non-existent interface";
    }
    catch (const BusError& e)
    {
      EXPECT_NE(std::string(e.what()).find("no such CAN interface"), std::string::npos);
    }
    return;
  }
  try
  {
    auto bus = openBus("socketcan://can0");
    FAIL() << "opened PF_CAN on a kernel without AF_CAN";
  }
  catch (const BusError& e)
  {
    const std::string what = e.what();
    EXPECT_NE(what.find("no SocketCAN support"), std::string::npos) << what;
    EXPECT_NE(what.find("unix:///"), std::string::npos) << what;
  }
}

TEST(UnixCanBus, MissingHubIsAClearError)
{
  try
  {
    auto bus = std::make_unique<cdpr_printer::can::UnixCanBus>("/tmp/cdpr_no_such_hub.sock", 0.05);
    FAIL();
  }
  catch (const BusError& e)
  {
    EXPECT_NE(std::string(e.what()).find("cdpr_can_hub"), std::string::npos);
  }
}

TEST(FrameReader, RejectsDlcAboveEightAndOversizeDatagramsWithoutClosing)
{
  // The same reader as both transports, on a SEQPACKET pair: a DLC of 9..15 or a datagram
  // that is not exactly one can_frame is dropped and counted, and the bus stays usable.
  int fds[2];
  ASSERT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
  BusCounters counters;
  struct can_frame raw = cdpr_printer::can::toKernelFrame(Frame::make(0x181, {1, 2, 3}));
  raw.can_dlc = 9;
  ASSERT_EQ(send(fds[0], &raw, sizeof(raw), 0), 16);
  char big[24] = {};
  raw.can_dlc = 3;
  std::memcpy(big, &raw, sizeof(raw));
  ASSERT_EQ(send(fds[0], big, sizeof(big), 0), 24);
  ASSERT_EQ(send(fds[0], &raw, sizeof(raw), 0), 16);
  Frame f;
  EXPECT_EQ(detail::receiveRaw(fds[1], f, 100000000, counters).status, BusStatus::kMalformed);
  EXPECT_EQ(detail::receiveRaw(fds[1], f, 100000000, counters).status, BusStatus::kMalformed);
  ASSERT_TRUE(detail::receiveRaw(fds[1], f, 100000000, counters).ok());
  EXPECT_EQ(f, Frame::make(0x181, {1, 2, 3}));
  EXPECT_EQ(counters.rx_malformed, 2u);
  EXPECT_EQ(counters.rx_frames, 1u);
  close(fds[0]);
  close(fds[1]);
}
