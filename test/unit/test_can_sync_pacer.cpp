// The pace of the simulated machine, driven by the test's own clock (poll and sent with
// given wall times): no sleeping, no timed assertion.
#include <gtest/gtest.h>

#include "cdpr_printer/can/sync_pacer.h"

using cdpr_printer::can::PaceStatistics;
using cdpr_printer::can::SyncPacer;

namespace
{
constexpr double kPeriodS = 0.01;
constexpr double kSpeedup = 5.0;
constexpr int64_t kWallPeriodNs = 2000000;  // 10 ms / 5
constexpr int64_t kMaxWaitNs = 1000000000;

/// Sends SYNCs 1..n at their deadlines starting at t0; returns the time of the last.
int64_t runOnTime(SyncPacer& p, uint64_t first, uint64_t n, int64_t t0)
{
  int64_t t = t0;
  for (uint64_t k = first; k < first + n; ++k)
  {
    EXPECT_TRUE(p.poll(k, t)) << "SYNC " << k;
    p.sent(k, t);
    t += kWallPeriodNs;
  }
  return t - kWallPeriodNs;
}
}  // namespace

TEST(SyncPacer, ASyncWaitsForItsWallDeadline)
{
  SyncPacer p(kPeriodS, kSpeedup, 1.0);
  EXPECT_TRUE(p.poll(1, 0));  // the first goes at once
  p.sent(1, 0);
  EXPECT_FALSE(p.poll(2, kWallPeriodNs - 1));
  EXPECT_TRUE(p.poll(2, kWallPeriodNs));
}

TEST(SyncPacer, AConsumerThatNeverReportedIsNotWaitedFor)
{
  SyncPacer p(kPeriodS, kSpeedup, 1.0);
  p.addConsumer("controller", 0);
  runOnTime(p, 1, 20, 0);
  EXPECT_EQ(p.statistics().waited_s, 0.0);
}

TEST(SyncPacer, ALaggingConsumerHoldsTheSyncUntilItCatchesUp)
{
  SyncPacer p(kPeriodS, kSpeedup, 1.0);
  const int drives = p.addConsumer("drives", 0);
  p.sent(1, 0);
  p.report(drives, 1);
  EXPECT_TRUE(p.poll(2, kWallPeriodNs));
  p.sent(2, kWallPeriodNs);
  // SYNC 3 is due, the drives have not answered SYNC 2: machine time stands still.
  EXPECT_FALSE(p.poll(3, 2 * kWallPeriodNs));
  EXPECT_FALSE(p.poll(3, 50 * kWallPeriodNs));
  p.report(drives, 2);
  EXPECT_TRUE(p.poll(3, 60 * kWallPeriodNs));
  const PaceStatistics s = p.statistics();
  EXPECT_NEAR(s.waited_s, 58 * kWallPeriodNs * 1e-9, 1e-12);
  EXPECT_NEAR(s.consumer_waited_s[drives], 58 * kWallPeriodNs * 1e-9, 1e-12);
  EXPECT_EQ(s.gone[drives], 0u);
  EXPECT_TRUE(s.present[drives]);
}

TEST(SyncPacer, TheAllowedLagIsNotWaitedFor)
{
  SyncPacer p(kPeriodS, kSpeedup, 1.0);
  const int state = p.addConsumer("state", 2);
  p.sent(1, 0);
  p.report(state, 1);
  // SYNC n needs a report of n - 3 at least.
  EXPECT_TRUE(p.poll(2, kWallPeriodNs));
  p.sent(2, kWallPeriodNs);
  EXPECT_TRUE(p.poll(3, 2 * kWallPeriodNs));
  p.sent(3, 2 * kWallPeriodNs);
  EXPECT_TRUE(p.poll(4, 3 * kWallPeriodNs));
  p.sent(4, 3 * kWallPeriodNs);
  EXPECT_FALSE(p.poll(5, 4 * kWallPeriodNs));
  p.report(state, 2);
  EXPECT_TRUE(p.poll(5, 4 * kWallPeriodNs));
}

TEST(SyncPacer, AConsumerBehindForMaxWaitIsGivenUpUntilItCatchesUp)
{
  SyncPacer p(kPeriodS, kSpeedup, kMaxWaitNs * 1e-9);
  const int controller = p.addConsumer("controller", 0);
  p.sent(1, 0);
  p.report(controller, 1);
  p.sent(2, kWallPeriodNs);
  const int64_t due = 2 * kWallPeriodNs;
  EXPECT_FALSE(p.poll(3, due));
  EXPECT_FALSE(p.poll(3, due + kMaxWaitNs - 1));
  EXPECT_TRUE(p.poll(3, due + kMaxWaitNs));  // gone: the machine goes on without it
  p.sent(3, due + kMaxWaitNs);
  // Not waited for while it stays behind...
  const int64_t t = runOnTime(p, 4, 100, due + kMaxWaitNs + kWallPeriodNs);
  PaceStatistics s = p.statistics();
  EXPECT_EQ(s.gone[controller], 1u);
  EXPECT_FALSE(s.present[controller]);
  // ...nor by an old report; once caught up it is waited for again.
  p.report(controller, 50);
  p.sent(104, t + kWallPeriodNs);
  EXPECT_TRUE(p.poll(105, t + 2 * kWallPeriodNs));
  p.report(controller, 104);
  EXPECT_TRUE(p.poll(105, t + 2 * kWallPeriodNs));
  p.sent(105, t + 2 * kWallPeriodNs);
  EXPECT_FALSE(p.poll(106, t + 3 * kWallPeriodNs));
  s = p.statistics();
  EXPECT_TRUE(s.present[controller]);
}

TEST(SyncPacer, AConsumerThatLeavesIsNotWaitedFor)
{
  SyncPacer p(kPeriodS, kSpeedup, 1.0);
  const int commands = p.addConsumer("commands", 0);
  p.sent(1, 0);
  p.report(commands, 1);
  p.sent(2, kWallPeriodNs);
  EXPECT_FALSE(p.poll(3, 2 * kWallPeriodNs));
  p.leave(commands);
  EXPECT_TRUE(p.poll(3, 2 * kWallPeriodNs));
}

TEST(SyncPacer, AfterAStallTheSyncsCatchUpAtMostTenPeriods)
{
  SyncPacer p(kPeriodS, kSpeedup, 1.0);
  p.sent(1, 0);
  const int64_t late = 1000 * kWallPeriodNs;
  int burst = 0;
  for (uint64_t k = 2; k < 40 && p.poll(k, late); ++k)
  {
    p.sent(k, late);
    ++burst;
  }
  EXPECT_EQ(burst, 11);  // the due one and ten periods of catch-up
}

TEST(SyncPacer, TheRealTimeFactorIsMeasuredOverTenSecondWindows)
{
  SyncPacer p(kPeriodS, kSpeedup, 1.0);
  // 10 s of wall at 5x (5000 SYNCs), then 2 s of stall, then 20 s at 5x again.
  int64_t t = runOnTime(p, 1, 5001, 0);
  t += 2000000000;
  runOnTime(p, 5002, 10000, t);
  const PaceStatistics s = p.statistics();
  EXPECT_EQ(s.syncs, 15001u);
  EXPECT_NEAR(s.machine_s, 150.01, 1e-9);
  EXPECT_NEAR(s.wall_s, 32.0 - 2e-3, 1e-6);
  EXPECT_NEAR(s.rtf_mean, 150.0 / (32.0 - 2e-3), 1e-6);
  EXPECT_EQ(s.windows, 3u);
  // The window with the stall: about 8 s of SYNCs in 10 s.
  EXPECT_LT(s.rtf_lowest, 4.3);
  EXPECT_GT(s.rtf_lowest, 3.7);
}

TEST(SyncPacer, RefusesANonPositivePeriodSpeedupOrWait)
{
  EXPECT_THROW(SyncPacer(0.0, 5.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SyncPacer(0.01, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(SyncPacer(0.01, 5.0, 0.0), std::invalid_argument);
}
