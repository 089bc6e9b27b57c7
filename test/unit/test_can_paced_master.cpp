// The paced master (simulation): the SYNC count is the machine clock, a SYNC waits for the
// consumers the pacer tracks and gives up one that stays behind for pace_max_wait. Hub,
// master and simulated drives in threads of this process, on the virtual bus.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "cdpr_printer/can/can_hub.h"
#include "cdpr_printer/can/canopen_winch_master.h"
#include "cdpr_printer/can/unix_can_bus.h"
#include "cdpr_printer/sim/drive_sim_runner.h"

using namespace cdpr_printer::can;
using cdpr_printer::sim::DriveSimRunner;

namespace
{
bool waitFor(const std::function<bool()>& condition, double timeout_s)
{
  const int64_t end = detail::monotonicNowNs() + static_cast<int64_t>(timeout_s * 1e9);
  while (detail::monotonicNowNs() < end)
  {
    if (condition())
      return true;
    usleep(2000);
  }
  return condition();
}
}  // namespace

TEST(PacedMaster, ALaggingConsumerHoldsTheClockUntilItIsGivenUp)
{
  const std::string path = "/tmp/cdpr_test_paced_master_" + std::to_string(getpid()) + ".sock";
  CanHub hub(path);
  std::thread hub_thread([&hub] { hub.run(); });
  DriveSimRunner drives(std::make_unique<UnixCanBus>(path), {1, 2, 3, 4});
  drives.start();

  WinchDriverConfig config;
  config.bus_url = "unix://" + path;
  config.boot_timeout_s = 0.3;
  config.time_scale = 5.0;
  config.paced = true;
  config.pace_max_wait_s = 0.3;
  // The simulated drives here run on the wall clock: their watchdog of the master's
  // heartbeat would see the paced master's pause (winch_sim's drives run on machine time).
  config.drive_master_timeout_s = 0.0;
  CanopenWinchMaster master(config, std::make_unique<UnixCanBus>(path));
  ASSERT_NE(master.pacer(), nullptr);
  const int test_consumer = master.pacer()->addConsumer("test", 0);
  std::atomic<uint64_t> last_sequence{0};
  std::atomic<int> incomplete_when_ready{0};
  master.setCycleCallback(
      [&](const CycleState& s)
      {
        // The consumer keeps up for 100 SYNCs, then falls silent.
        if (s.sync_sequence <= 100)
          master.pacer()->report(test_consumer, s.sync_sequence);
        if (s.safety == SafetyState::kReady && !s.complete)
          incomplete_when_ready++;
        last_sequence = s.sync_sequence;
      });
  master.start();
  ASSERT_TRUE(waitFor([&] { return last_sequence.load() >= 400; }, 60.0));
  const PaceStatistics p = master.paceStatistics();
  master.stop();
  drives.stop();
  hub.stop();
  hub_thread.join();

  ASSERT_EQ(p.consumer_count, 3);  // drives, commands, test
  EXPECT_STREQ(p.names[test_consumer], "test");
  // SYNC 102 waited for the test consumer's report of 101: pace_max_wait, then gone for good.
  EXPECT_EQ(p.gone[test_consumer], 1u);
  EXPECT_FALSE(p.present[test_consumer]);
  EXPECT_GE(p.consumer_waited_s[test_consumer], config.pace_max_wait_s);
  EXPECT_GE(p.longest_wait_s, config.pace_max_wait_s);
  // The drives answered every SYNC before the next went out: never given up, and no cycle
  // of the ready machine closed without every drive's reply.
  EXPECT_STREQ(p.names[0], "drives");
  EXPECT_EQ(p.gone[0], 0u);
  EXPECT_EQ(incomplete_when_ready.load(), 0);
  // Machine time is the SYNC count.
  EXPECT_NEAR(p.machine_s, static_cast<double>(p.syncs) * config.sync_period_s, 1e-9);
}
