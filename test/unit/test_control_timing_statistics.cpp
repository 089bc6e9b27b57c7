// The controller's timing statistics: nearest-rank percentiles over a sliding window, and the
// /winch/state -> /winch/command latency and period jitter built on them.
#include "cdpr_printer/control/controller_timing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>

using cdpr_printer::control::ControllerTiming;
using cdpr_printer::control::WindowStatistics;

TEST(WindowStatistics, EmptyWindowSummarisesToZero)
{
  const WindowStatistics w(10);
  const WindowStatistics::Summary s = w.summary();
  EXPECT_EQ(s.count, 0u);
  EXPECT_EQ(s.p50, 0.0);
  EXPECT_EQ(s.p99, 0.0);
  EXPECT_EQ(s.max, 0.0);
}

TEST(WindowStatistics, NearestRankPercentilesOfOneToHundred)
{
  WindowStatistics w(100);
  // Shuffled order: the summary must not depend on the order of arrival.
  for (int i = 0; i < 100; ++i)
  {
    w.add(static_cast<double>((i * 37) % 100 + 1));
  }
  const WindowStatistics::Summary s = w.summary();
  EXPECT_EQ(s.count, 100u);
  EXPECT_DOUBLE_EQ(s.p50, 50.0);
  EXPECT_DOUBLE_EQ(s.p99, 99.0);
  EXPECT_DOUBLE_EQ(s.max, 100.0);
  EXPECT_DOUBLE_EQ(s.mean, 50.5);
}

TEST(WindowStatistics, SmallWindowsTakeTheRankUpwards)
{
  WindowStatistics w(10);
  for (double v : {3.0, 1.0, 2.0})
  {
    w.add(v);
  }
  const WindowStatistics::Summary s = w.summary();
  EXPECT_EQ(s.count, 3u);
  EXPECT_DOUBLE_EQ(s.p50, 2.0);  // ceil(1.5) = 2nd of 3
  EXPECT_DOUBLE_EQ(s.p99, 3.0);
  EXPECT_DOUBLE_EQ(s.max, 3.0);
  w.add(10.0);
  EXPECT_DOUBLE_EQ(w.summary().p50, 2.0);  // ceil(2.0) = 2nd of 4
}

TEST(WindowStatistics, OnlyTheLastWindowCounts)
{
  WindowStatistics w(4);
  for (double v : {100.0, 200.0, 1.0, 2.0, 3.0, 4.0})
  {
    w.add(v);
  }
  const WindowStatistics::Summary s = w.summary();
  EXPECT_EQ(s.count, 4u);
  EXPECT_EQ(w.total(), 6u);
  EXPECT_DOUBLE_EQ(s.max, 4.0);  // 100 and 200 have left the window
  EXPECT_DOUBLE_EQ(s.p50, 2.0);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  // Summarising does not disturb the window.
  w.add(0.5);
  EXPECT_DOUBLE_EQ(w.summary().max, 4.0);
  EXPECT_DOUBLE_EQ(w.summary().p50, 2.0);  // {2, 3, 4, 0.5}
}

TEST(WindowStatistics, NonFiniteSamplesAreRejectedNotAdded)
{
  WindowStatistics w(8);
  w.add(1.0);
  w.add(std::numeric_limits<double>::quiet_NaN());
  w.add(std::numeric_limits<double>::infinity());
  EXPECT_EQ(w.count(), 1u);
  EXPECT_EQ(w.rejected(), 2u);
  EXPECT_DOUBLE_EQ(w.summary().max, 1.0);
  w.clear();
  EXPECT_EQ(w.count(), 0u);
  EXPECT_EQ(w.rejected(), 0u);
}

TEST(WindowStatistics, RefusesAnEmptyWindow) { EXPECT_THROW(WindowStatistics(0), std::invalid_argument); }

TEST(ControllerTiming, LatencyFromTheMatchingWinchState)
{
  ControllerTiming t(0.01, 100);
  t.winchStateReceived(7, 1.000);
  t.winchStateReceived(8, 1.010);
  // The command of state 7 went out late, after state 8 had arrived: matched by sequence,
  // not by the latest reception.
  EXPECT_NEAR(t.commandSent(7, 1.0125), 0.0125, 1e-12);
  EXPECT_NEAR(t.commandSent(8, 1.0110), 0.0010, 1e-12);
  EXPECT_NEAR(t.lastLatency_s(), 0.0010, 1e-12);
  EXPECT_NEAR(t.maxLatency_s(), 0.0125, 1e-12);
  EXPECT_EQ(t.latency().count(), 2u);
  EXPECT_EQ(t.unmatched(), 0u);
}

TEST(ControllerTiming, UnknownOrRepeatedStatesGiveNoLatencySample)
{
  ControllerTiming t(0.01, 100);
  t.winchStateReceived(1, 0.0);
  EXPECT_LT(t.commandSent(99, 0.001), 0.0);
  EXPECT_GE(t.commandSent(1, 0.002), 0.0);
  EXPECT_LT(t.commandSent(1, 0.003), 0.0);  // the same state's second command
  EXPECT_EQ(t.latency().count(), 1u);
  EXPECT_EQ(t.unmatched(), 2u);
}

TEST(ControllerTiming, OldStatesAreForgotten)
{
  ControllerTiming t(0.01, 100);
  for (uint64_t k = 0; k < 100; ++k)
  {
    t.winchStateReceived(k, 0.01 * k);
  }
  EXPECT_LT(t.commandSent(10, 1.0), 0.0);  // 90 states ago
  EXPECT_GE(t.commandSent(99, 1.0), 0.0);
}

TEST(ControllerTiming, JitterIsTheDeviationFromTheNominalPeriod)
{
  ControllerTiming t(0.01, 100);
  // Periods 10, 12, 9, 10 ms.
  const double sent[] = {0.000, 0.010, 0.022, 0.031, 0.041};
  for (int k = 0; k < 5; ++k)
  {
    t.winchStateReceived(k, sent[k] - 0.0005);
    t.commandSent(k, sent[k]);
  }
  const auto j = t.jitter().summary();
  EXPECT_EQ(j.count, 4u);
  EXPECT_NEAR(j.max, 0.002, 1e-12);
  EXPECT_NEAR(j.p99, 0.002, 1e-12);
  EXPECT_NEAR(j.p50, 0.0, 1e-12);  // {0, 0, 1, 2} ms: 2nd smallest
  const auto l = t.latency().summary();
  EXPECT_NEAR(l.p50, 0.0005, 1e-12);
  EXPECT_NEAR(l.max, 0.0005, 1e-12);
}

TEST(ControllerTiming, AGapOrAStopIsNotJitter)
{
  ControllerTiming t(0.01, 100);
  t.commandSent(0, 0.00);
  t.commandSent(1, 0.01);
  t.commandSent(2, 2.00);  // stopped for two seconds: not a 1.98 s jitter
  t.motionInterrupted();
  t.commandSent(3, 2.005);  // first command after a stop: no period to compare
  t.commandSent(4, 2.015);
  const auto j = t.jitter().summary();
  EXPECT_EQ(j.count, 2u);
  EXPECT_NEAR(j.max, 0.0, 1e-12);
}

TEST(ControllerTiming, RefusesANonPositivePeriod)
{
  EXPECT_THROW(ControllerTiming(0.0, 10), std::invalid_argument);
  EXPECT_THROW(ControllerTiming(0.01, 0), std::invalid_argument);
}
