// The whole simulated machine: drives on the bus turn the winches of the plant, the sensors
// follow the plant, faults are injected and expire.
#include "cdpr_printer/sim/machine_simulator.h"

#include "cdpr_printer/can/cia402.h"

#include <gtest/gtest.h>

#include "sim_machine_fixture.h"

#include <cmath>
#include <vector>

namespace cdpr_printer
{
namespace sim
{
namespace
{
class MachineTest : public test::SimMachineFixture
{
protected:

  // Brings a drive to operation enabled in profile velocity by SDO-equivalent writes.
  void enable(int index, double rpm)
  {
    sim::SimulatedDrive& drive = machine_.drives().at(index);
    const double t = machine_.time();
    ASSERT_EQ(drive.writeObject(can::cia402::kModesOfOperation, 0, 3, 1, t, sink_), 0u);
    for (uint32_t controlword : {0x06u, 0x07u, 0x0Fu})
    {
      ASSERT_EQ(drive.writeObject(can::cia402::kControlword, 0, controlword, 2, t, sink_), 0u);
    }
    const int32_t centi_rpm = static_cast<int32_t>(std::lround(rpm * 100.0));
    ASSERT_EQ(drive.writeObject(can::cia402::kTargetVelocity, 0, static_cast<uint32_t>(centi_rpm),
                                4, t, sink_),
              0u);
  }

  void run(double duration_s)
  {
    const int steps = static_cast<int>(std::lround(duration_s / machine_.config().step_s));
    for (int k = 0; k < steps; ++k)
    {
      const MachineStepResult r = machine_.step(sink_);
      ASSERT_TRUE(r.plant.ok) << r.plant.message;
    }
  }
};

TEST_F(MachineTest, StartsAtTheConfiguredPoseWithDrivesBooted)
{
  EXPECT_NEAR((machine_.plant().position() - machine_.config().start_pose_m).norm(), 0.0, 1e-6);
  EXPECT_TRUE(machine_.plant().slack(machine_.config().start_slack_cable));
  // Four boot-up messages (0x700 + node, one data byte 0).
  int boot_ups = 0;
  for (const can::Frame& f : frames_)
  {
    boot_ups += (f.id >= 0x701 && f.id <= 0x704 && f.dlc == 1 && f.data[0] == 0) ? 1 : 0;
  }
  EXPECT_EQ(boot_ups, 4);
}

TEST_F(MachineTest, IdleMachineStaysStill)
{
  run(2.0);
  EXPECT_LT((machine_.plant().position() - machine_.config().start_pose_m).norm(), 1e-4);
}

TEST_F(MachineTest, PayingOutATautCableLowersB)
{
  const int cable = 0;  // taut at the start (cable 3 is the slack one)
  const double payout0 = machine_.plant().payout(cable);
  const double z0 = machine_.plant().position().z();
  enable(cable, 1000.0);
  run(1.0);
  // 1000 rpm for 1 s, minus the velocity loop's lag of tau (0.02 s): motor angle in rad.
  const double expected_angle = 1000.0 / 60.0 * 2.0 * M_PI * (1.0 - 0.02);
  EXPECT_NEAR(machine_.drives().at(cable).motorAngleRad(), expected_angle, 0.01 * expected_angle);
  const double drum_angle = expected_angle * geometry_.winch.reduction;
  const double paid = machine_.plant().payout(cable) - payout0;
  // Pay-out = drum angle times a radius between the bare core and a few layers.
  EXPECT_GT(paid, drum_angle * geometry_.winch.drum_core_radius_m);
  EXPECT_LT(paid, drum_angle * (geometry_.winch.drum_core_radius_m + 0.05));
  EXPECT_LT(machine_.plant().position().z(), z0 - 0.2 * paid);
}

TEST_F(MachineTest, NanBurstCorruptsTheNextScansUntilItExpires)
{
  FaultRequest request;
  request.kind = FaultKind::kNanBurst;
  request.target = 0;
  request.duration_s = 2.5;
  ASSERT_TRUE(machine_.injectFault(request, sink_).ok);
  run(2.0);
  int nans = 0;
  for (float r : machine_.scan(kLidarNorth).ranges)
  {
    nans += std::isnan(r) ? 1 : 0;
  }
  EXPECT_EQ(nans, machine_.config().nan_burst_points);
  int south_nans = 0;
  for (float r : machine_.scan(kLidarSouth).ranges)
  {
    south_nans += std::isnan(r) ? 1 : 0;
  }
  EXPECT_EQ(south_nans, 0);
  run(2.0);
  nans = 0;
  for (float r : machine_.scan(kLidarNorth).ranges)
  {
    nans += std::isnan(r) ? 1 : 0;
  }
  EXPECT_EQ(nans, 0);
}

TEST_F(MachineTest, LightBarrierFaultIsSeenAndCleared)
{
  run(0.1);
  EXPECT_FALSE(machine_.lightBarrierInterrupted());
  FaultRequest request;
  request.kind = FaultKind::kLightBarrier;
  ASSERT_TRUE(machine_.injectFault(request, sink_).ok);
  run(0.1);
  EXPECT_TRUE(machine_.lightBarrierInterrupted());
  request.clear = true;
  ASSERT_TRUE(machine_.injectFault(request, sink_).ok);
  run(0.1);
  EXPECT_FALSE(machine_.lightBarrierInterrupted());
}

TEST_F(MachineTest, DriveFaultStopsThatMotorAndSendsEmcy)
{
  enable(1, 500.0);
  run(0.5);
  frames_.clear();
  FaultRequest request;
  request.kind = FaultKind::kDriveFault;
  request.target = machine_.drives().at(1).nodeId();
  ASSERT_TRUE(machine_.injectFault(request, sink_).ok);
  run(0.5);
  EXPECT_EQ(machine_.drives().at(1).state(), can::cia402::State::kFault);
  EXPECT_NEAR(machine_.drives().at(1).motorVelocityRadS(), 0.0, 1e-3);
  bool emcy = false;
  for (const can::Frame& f : frames_)
  {
    emcy = emcy || f.id == 0x080u + machine_.drives().at(1).nodeId();
  }
  EXPECT_TRUE(emcy);
  request.target = 99;
  EXPECT_FALSE(machine_.injectFault(request, sink_).ok);
}

TEST_F(MachineTest, ValvePowderGoesToTheFloor)
{
  machine_.setValveOpening(1.0);
  const double m0 = machine_.plant().powderMass();
  run(10.0);
  const double released = m0 - machine_.plant().powderMass();
  EXPECT_NEAR(released, machine_.plant().config().powder.flow_rate_kg_per_s * 10.0, 1e-9);
  // Mass conservation: what left the drum is on the floor (or counted as lost off the map).
  EXPECT_NEAR(machine_.depositedMass(), released, 1e-9);
}

TEST(MachineConfigTest, BadValuesAreRejected)
{
  const core::Geometry g = test::referenceGeometry();
  const std::string good =
      "machine:\n  node_ids: [1, 2, 3, 4]\n  velocity_time_constant: 0.02\n"
      "  start: {pose: [0.0, 0.3, 1.0], slack_cable: 3, slack_extra: 0.02}\n"
      "  step: 0.01\n  nan_burst_points: 40\n";
  EXPECT_NO_THROW(loadMachineConfigString(good, "m.yaml", g));
  auto with = [&](const std::string& from, const std::string& to)
  {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    return text;
  };
  EXPECT_THROW(loadMachineConfigString(with("[1, 2, 3, 4]", "[1, 2, 2, 4]"), "m.yaml", g),
               core::ConfigError);
  EXPECT_THROW(loadMachineConfigString(with("[0.0, 0.3, 1.0]", "[0.0, 0.3, 3.0]"), "m.yaml", g),
               core::ConfigError);
  EXPECT_THROW(loadMachineConfigString(with("slack_cable: 3", "slack_cable: 4"), "m.yaml", g),
               core::ConfigError);
  try
  {
    loadMachineConfigString(with("step: 0.01", "step: -1"), "m.yaml", g);
    FAIL();
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.key(), "machine.step");
    EXPECT_EQ(e.value(), "-1");
  }
}

}  // namespace
}  // namespace sim
}  // namespace cdpr_printer
