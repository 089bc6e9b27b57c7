// The two-thread stepping of a simulator on the bus: SYNCs step the drives at once and queue
// their samples for the plant thread; without SYNCs the machine runs free.
#include "cdpr_printer/sim/sync_stepper.h"

#include <gtest/gtest.h>

#include <deque>
#include <thread>
#include <vector>

#include "cdpr_printer/can/canopen.h"
#include "sim_machine_fixture.h"

namespace cdpr_printer
{
namespace sim
{
namespace
{
using StepperTest = test::SimMachineFixture;
}  // namespace

TEST_F(StepperTest, EachSyncStepsTheDrivesOnceAndQueuesTheirSampleInOrder)
{
  SyncStepper stepper(machine_, true, 0.5);
  EXPECT_FALSE(stepper.synced());
  const double step = machine_.config().step_s;
  // Not a SYNC: handled by the drives, no step (an EMCY, a SYNC with data, an RTR).
  EXPECT_FALSE(stepper.onFrame(can::Frame::make(0x081, {0, 0, 0, 0, 0, 0, 0, 0}), sink_));
  EXPECT_FALSE(stepper.onFrame(can::Frame::make(0x080, {1, 2}), sink_));
  can::Frame rtr = can::canopen::makeSync();
  rtr.rtr = true;
  EXPECT_FALSE(stepper.onFrame(rtr, sink_));
  EXPECT_DOUBLE_EQ(machine_.driveTime(), 0.0);
  for (int k = 0; k < 3; ++k)
    EXPECT_TRUE(stepper.onFrame(can::canopen::makeSync(), sink_));
  EXPECT_TRUE(stepper.onFrame(can::canopen::makeSync(7), sink_));  // with the counter byte
  EXPECT_TRUE(stepper.synced());
  EXPECT_EQ(stepper.syncSteps(), 4u);
  std::deque<DriveSample> samples;
  EXPECT_EQ(stepper.takeSamples(samples, 0.0), 4u);
  ASSERT_EQ(samples.size(), 4u);
  for (int k = 0; k < 4; ++k)
    EXPECT_NEAR(samples[k].time_s, (k + 1) * step, 1e-12);
  // The plant follows the samples on its own thread, one step per sample.
  for (const DriveSample& s : samples)
    ASSERT_TRUE(machine_.stepPlant(s).plant.ok);
  EXPECT_NEAR(machine_.time(), 4 * step, 1e-12);
}

TEST_F(StepperTest, WaitsForASampleFromTheBusThreadAndWakesOnShutdown)
{
  SyncStepper stepper(machine_, true, 0.5);
  std::thread bus([&] { stepper.onFrame(can::canopen::makeSync(), sink_); });
  std::deque<DriveSample> samples;
  std::size_t n = 0;
  for (int i = 0; i < 100 && n == 0; ++i)
    n = stepper.takeSamples(samples, 0.05);
  bus.join();
  EXPECT_EQ(n, 1u);
  std::thread waker([&] { stepper.wake(); });
  EXPECT_EQ(stepper.takeSamples(samples, 5.0), 0u);  // returns long before 5 s
  waker.join();
}

TEST_F(StepperTest, FreeRunWithoutSyncStepping)
{
  SyncStepper stepper(machine_, false, 0.5);
  EXPECT_FALSE(stepper.onFrame(can::canopen::makeSync(), sink_));  // handled, not stepped
  EXPECT_FALSE(stepper.synced());
  const DriveSample s = stepper.freeRunSample(sink_);
  EXPECT_NEAR(s.time_s, machine_.config().step_s, 1e-12);
}

}  // namespace sim
}  // namespace cdpr_printer
