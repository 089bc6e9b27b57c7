// The virtual bus: relay semantics, kernel timestamps and fault injection.
#include <gtest/gtest.h>
#include <unistd.h>

#include <sys/socket.h>
#include <sys/un.h>

#include <cstring>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "cdpr_printer/can/can_hub.h"
#include "cdpr_printer/can/error_frame.h"
#include "cdpr_printer/can/unix_can_bus.h"

using namespace cdpr_printer::can;

namespace
{
class HubTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    path_ = "/tmp/cdpr_test_hub_" + std::to_string(getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name() + ".sock";
    hub_ = std::make_unique<CanHub>(path_);
    thread_ = std::thread([this] { hub_->run(); });
    a_ = std::make_unique<UnixCanBus>(path_);
    b_ = std::make_unique<UnixCanBus>(path_);
    c_ = std::make_unique<UnixCanBus>(path_);
    // Wait until the hub has accepted all three.
    for (int i = 0; i < 3000 && hub_->stats().peers < 3; ++i)  // 3 s: a loaded machine
      usleep(1000);
    ASSERT_EQ(hub_->stats().peers, 3u);
  }
  void TearDown() override
  {
    a_.reset();
    b_.reset();
    c_.reset();
    hub_->stop();
    thread_.join();
    hub_.reset();
    EXPECT_NE(access(path_.c_str(), F_OK), 0) << "socket file left behind";
  }
  bool get(CanBus& bus, Frame& f, int64_t timeout_ns = 200000000)
  {
    return bus.receive(f, timeout_ns).ok();
  }
  // Declared before hub_: destroyed after it (the hub's log callback writes here).
  std::vector<std::string> log_;
  std::mutex log_mutex_;
  std::string path_;
  std::unique_ptr<CanHub> hub_;
  std::thread thread_;
  std::unique_ptr<UnixCanBus> a_, b_, c_;
};
}  // namespace

TEST_F(HubTest, RelaysToEveryOtherPeerOnly)
{
  const Frame f = Frame::make(0x181, {1, 2, 3, 4, 5, 6});
  const int64_t before = detail::realtimeNowNs();
  ASSERT_TRUE(a_->send(f).ok());
  Frame rb, rc, ra;
  ASSERT_TRUE(get(*b_, rb));
  ASSERT_TRUE(get(*c_, rc));
  EXPECT_EQ(rb, f);
  EXPECT_EQ(rc, f);
  EXPECT_FALSE(get(*a_, ra, 20000000));  // a real bus does not echo to the sender
  // Receive time: after the send, within a second (kernel SO_TIMESTAMPNS on AF_UNIX).
  EXPECT_GE(rb.stamp_ns, before);
  EXPECT_LT(rb.stamp_ns - before, 1000000000);
  EXPECT_EQ(a_->counters().tx_frames, 1u);
  EXPECT_EQ(b_->counters().rx_frames, 1u);
}

TEST_F(HubTest, ExtendedAndErrorFramesKeepTheirFlags)
{
  Frame e;
  e.id = 0x1ABCDE01;
  e.extended = true;
  e.dlc = 1;
  e.data[0] = 9;
  a_->send(e);
  Frame r;
  ASSERT_TRUE(get(*b_, r));
  EXPECT_TRUE(r.extended);
  EXPECT_EQ(r.id, 0x1ABCDE01u);
}

TEST_F(HubTest, DropAndCorruptOnRequest)
{
  EXPECT_EQ(hubControl(path_, "drop 2 0x181").substr(0, 2), "ok");
  a_->send(Frame::make(0x181, {1}));
  a_->send(Frame::make(0x281, {2}));  // other ID: passes
  a_->send(Frame::make(0x181, {3}));
  a_->send(Frame::make(0x181, {4}));  // the third 0x181: passes
  Frame r;
  ASSERT_TRUE(get(*b_, r));
  EXPECT_EQ(r.id, 0x281u);
  ASSERT_TRUE(get(*b_, r));
  EXPECT_EQ(r.data[0], 4);
  EXPECT_FALSE(get(*b_, r, 20000000));
  EXPECT_EQ(hub_->stats().dropped, 2u);

  EXPECT_EQ(hubControl(path_, "corrupt 1").substr(0, 2), "ok");
  a_->send(Frame::make(0x181, {0x0F, 0xF0}));
  ASSERT_TRUE(get(*b_, r));
  EXPECT_EQ(r.data[0], 0xF0);
  EXPECT_EQ(r.data[1], 0x0F);
  EXPECT_EQ(hub_->stats().corrupted, 1u);
  EXPECT_EQ(hubControl(path_, "frobnicate").substr(0, 5), "error");
  EXPECT_EQ(hubControl(path_, "drop_rate 2").substr(0, 5), "error");
}

TEST_F(HubTest, DelayKeepsOrder)
{
  hubControl(path_, "delay 30");
  const int64_t t0 = detail::monotonicNowNs();
  a_->send(Frame::make(0x101, {1}));
  a_->send(Frame::make(0x102, {2}));
  Frame r;
  ASSERT_TRUE(get(*b_, r));
  const double waited_ms = (detail::monotonicNowNs() - t0) * 1e-6;
  EXPECT_EQ(r.id, 0x101u);
  EXPECT_GE(waited_ms, 29.0);  // the hub must not deliver early (1 ms clock margin)
  ASSERT_TRUE(get(*b_, r));
  EXPECT_EQ(r.id, 0x102u);
  hubControl(path_, "clear");
}

TEST_F(HubTest, BusOffCycle)
{
  hubControl(path_, "busoff 50");
  Frame r;
  ASSERT_TRUE(get(*a_, r));
  ASSERT_TRUE(r.error);
  EXPECT_TRUE(decodeErrorFrame(r).bus_off);
  ASSERT_TRUE(get(*b_, r));
  EXPECT_TRUE(decodeErrorFrame(r).bus_off);
  a_->send(Frame::make(0x181, {1}));  // lost: the bus is off
  ASSERT_TRUE(get(*b_, r));
  ASSERT_TRUE(r.error);
  EXPECT_TRUE(decodeErrorFrame(r).restarted);
  a_->send(Frame::make(0x181, {2}));
  ASSERT_TRUE(get(*b_, r));
  EXPECT_FALSE(r.error);
  EXPECT_EQ(r.data[0], 2);
}

TEST_F(HubTest, PeerLeavingDoesNotDisturbOthers)
{
  c_.reset();
  a_->send(Frame::make(0x181, {7}));
  Frame r;
  ASSERT_TRUE(get(*b_, r));
  EXPECT_EQ(r.data[0], 7);
  for (int i = 0; i < 3000 && hub_->stats().peers != 2; ++i)
    usleep(1000);
  EXPECT_EQ(hub_->stats().peers, 2u);
}

namespace
{
/// A peer that writes raw datagrams (what a buggy or hostile program could send).
int rawPeer(const std::string& path)
{
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd >= 0 && ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) != 0)
  {
    ::close(fd);
    return -1;
  }
  return fd;
}
}  // namespace

TEST_F(HubTest, RelaysOnlyWellFormedClassicFramesFromPeers)
{
  // The log lives in the fixture: the hub runs on until TearDown and logs the peers leaving
  // there (a log local to the test was written after its destruction: the binary aborted at
  // exit about every other run, free(): invalid pointer).
  std::vector<std::string>& log = log_;
  std::mutex& log_mutex = log_mutex_;
  hub_->setLog(
      [this](const std::string& line)
      {
        std::lock_guard<std::mutex> lock(log_mutex_);
        log_.push_back(line);
      });
  const int fd = rawPeer(path_);
  ASSERT_GE(fd, 0);
  for (int i = 0; i < 3000 && hub_->stats().peers < 4; ++i)
    usleep(1000);
  ASSERT_EQ(hub_->stats().peers, 4u);
  const struct can_frame good = toKernelFrame(Frame::make(0x181, {1, 2, 3}));
  char oversize[24] = {};
  std::memcpy(oversize, &good, sizeof(good));
  EXPECT_EQ(::send(fd, oversize, sizeof(oversize), 0), 24);
  EXPECT_EQ(::send(fd, &good, 8, 0), 8);  // short
  EXPECT_EQ(::send(fd, &good, 0, 0), 0);  // empty
  struct can_frame dlc9 = good;
  dlc9.can_dlc = 9;
  EXPECT_EQ(::send(fd, &dlc9, sizeof(dlc9), 0), 16);
  struct can_frame wide_id = good;
  wide_id.can_id = 0x1234;  // 13 bits in a standard frame
  EXPECT_EQ(::send(fd, &wide_id, sizeof(wide_id), 0), 16);
  struct can_frame reserved = good;
  reinterpret_cast<uint8_t*>(&reserved)[6] = 0x55;  // __res0
  EXPECT_EQ(::send(fd, &reserved, sizeof(reserved), 0), 16);
  // A forged bus-off: only the hub's own busoff command may put an error frame on the bus.
  const struct can_frame forged = toKernelFrame(makeBusOffErrorFrame());
  EXPECT_EQ(::send(fd, &forged, sizeof(forged), 0), 16);
  EXPECT_EQ(::send(fd, &good, sizeof(good), 0), 16);
  Frame r;
  ASSERT_TRUE(get(*b_, r));
  EXPECT_EQ(r, Frame::make(0x181, {1, 2, 3}));
  EXPECT_FALSE(get(*b_, r, 50000000)) << "relayed something else";
  const HubStats s = hub_->stats();
  EXPECT_EQ(s.rejected, 7u);
  EXPECT_EQ(s.peers, 4u);  // the empty datagram does not drop the sender
  EXPECT_NE(hubControl(path_, "stats").find("rejected=7"), std::string::npos);
  ::close(fd);
  for (int i = 0; i < 3000 && hub_->stats().peers != 3; ++i)
    usleep(1000);
  EXPECT_EQ(hub_->stats().peers, 3u);
  std::lock_guard<std::mutex> lock(log_mutex);
  bool said_why = false;
  bool named_rejections = false;
  for (const auto& line : log)
  {
    said_why = said_why || line.find("closed the connection") != std::string::npos;
    named_rejections = named_rejections || line.find("DLC 9") != std::string::npos;
  }
  EXPECT_TRUE(said_why);
  EXPECT_TRUE(named_rejections);
}

TEST(Hub, DelayQueueIsBoundedAndClearEmptiesIt)
{
  const std::string path = "/tmp/cdpr_test_hub_queue_" + std::to_string(getpid()) + ".sock";
  HubFaults faults;
  faults.max_delayed_frames = 16;
  CanHub hub(path, faults);
  std::thread thread([&] { hub.run(); });
  // Stops and joins the hub however the test leaves (a failed ASSERT returns early).
  struct Joiner
  {
    CanHub& hub;
    std::thread& thread;
    ~Joiner()
    {
      hub.stop();
      thread.join();
    }
  } joiner{hub, thread};
  {
    UnixCanBus a(path), b(path);
    for (int i = 0; i < 3000 && hub.stats().peers < 2; ++i)
      usleep(1000);
    ASSERT_EQ(hubControl(path, "delay 500").substr(0, 2), "ok");
    for (int i = 0; i < 20; ++i)
      ASSERT_TRUE(a.send(Frame::make(0x181, {static_cast<uint8_t>(i)})).ok());
    for (int i = 0; i < 3000 && hub.stats().relayed < 20; ++i)
      usleep(1000);
    HubStats s = hub.stats();
    EXPECT_EQ(s.queued, 16u);
    EXPECT_EQ(s.queue_overflows, 4u);
    EXPECT_NE(hubControl(path, "stats").find("queue_overflows=4"), std::string::npos);
    EXPECT_EQ(hubControl(path, "clear").substr(0, 2), "ok");
    EXPECT_EQ(hub.stats().queued, 0u);
    Frame r;
    EXPECT_FALSE(b.receive(r, 700000000).ok()) << "a cleared frame was delivered";
    // Without delay, frames flow at once again.
    ASSERT_TRUE(a.send(Frame::make(0x182, {1})).ok());
    ASSERT_TRUE(b.receive(r, 200000000).ok());
    EXPECT_EQ(r.id, 0x182u);
  }
}

TEST_F(HubTest, ControlNumbersMustBeWholeWords)
{
  EXPECT_EQ(hubControl(path_, "drop_rate 0.5x").substr(0, 5), "error");
  EXPECT_EQ(hubControl(path_, "drop_rate abc").substr(0, 5), "error");
  EXPECT_EQ(hubControl(path_, "drop_rate nan").substr(0, 5), "error");
  EXPECT_EQ(hubControl(path_, "drop_rate 0.5").substr(0, 2), "ok");
  EXPECT_EQ(hubControl(path_, "delay 10 20").substr(0, 5), "error");
  EXPECT_EQ(hubControl(path_, "busoff").substr(0, 5), "error");
  EXPECT_EQ(hubControl(path_, "clear now").substr(0, 5), "error");
}
