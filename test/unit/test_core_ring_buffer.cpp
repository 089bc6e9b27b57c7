// The one ring buffer: order, overwriting when full, clearing, and capacity checks.
#include "cdpr_printer/core/ring_buffer.h"
#include "cdpr_printer/core/running_statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

using cdpr_printer::core::RingBuffer;
using cdpr_printer::core::RunningStatistics;

TEST(RingBuffer, KeepsTheLastValuesOldestFirst)
{
  RingBuffer<int> b(3);
  EXPECT_TRUE(b.empty());
  EXPECT_EQ(b.capacity(), 3u);
  for (int v = 1; v <= 5; ++v)
  {
    b.push(v);
  }
  ASSERT_EQ(b.size(), 3u);
  EXPECT_TRUE(b.full());
  EXPECT_EQ(b[0], 3);
  EXPECT_EQ(b[1], 4);
  EXPECT_EQ(b[2], 5);
  EXPECT_EQ(b.newest(), 5);
  EXPECT_EQ(b.newest(2), 3);
  b.newest(1) = 40;
  EXPECT_EQ(b[1], 40);
}

TEST(RingBuffer, PushSlotReusesTheOldestSlotAndPopOldestDropsIt)
{
  RingBuffer<int> b(2);
  b.pushSlot() = 1;
  b.pushSlot() = 2;
  int& reused = b.pushSlot();
  EXPECT_EQ(reused, 1);  // what the dropped value left there
  reused = 3;
  EXPECT_EQ(b[0], 2);
  EXPECT_EQ(b.newest(), 3);
  b.popOldest();
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0], 3);
  b.popOldest();
  b.popOldest();
  EXPECT_TRUE(b.empty());
}

TEST(RingBuffer, ClearStartsAfreshWhereverTheBufferStood)
{
  RingBuffer<int> b(4);
  for (int v = 0; v < 6; ++v)
  {
    b.push(v);
  }
  b.clear();
  EXPECT_EQ(b.size(), 0u);
  b.push(7);
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b[0], 7);
  EXPECT_EQ(b.newest(), 7);
}

TEST(RingBuffer, ACapacityOfZeroIsRefused)
{
  EXPECT_THROW(RingBuffer<double>(0), std::invalid_argument);
}

TEST(RunningStatistics, MeanStddevRmsAndLargestMagnitude)
{
  RunningStatistics s;
  EXPECT_EQ(s.count(), 0);
  EXPECT_EQ(s.mean(), 0.0);
  EXPECT_EQ(s.stddev(), 0.0);
  EXPECT_EQ(s.rms(), 0.0);
  for (double v : {1.0, -2.0, 3.0, 4.0})
  {
    s.add(v);
  }
  EXPECT_EQ(s.count(), 4);
  EXPECT_DOUBLE_EQ(s.mean(), 1.5);
  EXPECT_DOUBLE_EQ(s.stddev(), std::sqrt(((0.25 + 12.25 + 2.25 + 6.25) / 3.0)));
  EXPECT_DOUBLE_EQ(s.rms(), std::sqrt(30.0 / 4.0));
  EXPECT_EQ(s.maxAbs(), 4.0);
}
