// The controller as one object: what it sends on a stop (zero speed, published at once) and
// how it counts its stops for the status.
#include "cdpr_printer/control/print_controller.h"

#include "test_support.h"

#include <gtest/gtest.h>

using namespace cdpr_printer;
namespace test = cdpr_printer::test;

namespace
{
control::StateSample stateAt(double t_s)
{
  control::StateSample s;
  s.stamp_s = t_s;
  s.valid = true;
  s.fk_certified = true;
  s.b_m = Eigen::Vector3d(0.0, 0.3, 1.0);
  s.free_length_m.fill(3.0);
  s.drum_radius_m.fill(0.065);
  for (int i = 0; i < core::kNumCables; ++i)
  {
    const double a = 0.5 * M_PI * i + 0.25 * M_PI;
    s.inverse_jacobian.row(i) = Eigen::Vector3d(-std::cos(a), -std::sin(a), 1.0).normalized();
  }
  return s;
}

control::PrintController makeController(double barrier_timeout_s = 0.0)
{
  control::ControllerConfig config;
  // 0: these tests send the barrier only when it changes; its heartbeat has its own test.
  config.supervisor.light_barrier_timeout_s = barrier_timeout_s;
  config.supervisor.light_barrier_hold_s = 1.0;
  config.supervisor.state_fault_hold_s = 0.5;
  control::TrajectoryChecks checks;
  checks.min_self_intersections = 0;
  return control::PrintController(
      config, test::referenceGeometry(),
      control::loadTrajectoryFile(std::string(CDPR_TEST_DATA_DIR) + "/controller_circle.yaml",
                                  test::referenceGeometry(), checks));
}
}  // namespace

TEST(PrintController, ASilentLightBarrierStopsLikeAnInterruptedOne)
{
  control::PrintController c = makeController(0.5);
  std::string why;
  ASSERT_TRUE(c.supervisor().start(&why));
  c.setPoseConfirmed(true);
  c.setDriver(false, true);
  double t = 10.0;
  // No barrier message yet: no motion.
  control::ControllerCommand cmd;
  for (int k = 0; k < 3; ++k, t += 0.01)
  {
    cmd = c.onState(stateAt(t), t + 0.001);
    EXPECT_FALSE(cmd.enable);
  }
  EXPECT_FALSE(cmd.enable);
  EXPECT_EQ(cmd.status.stop_reason, control::StopReason::kLightBarrier);
  EXPECT_NE(c.supervisor().stopText().find("no light barrier message yet"), std::string::npos)
      << c.supervisor().stopText();
  // The barrier speaks (clear) at 20 Hz: moving after the hold (1 s).
  double last_barrier_s = 0.0;
  for (int k = 0; k < 200; ++k, t += 0.01)
  {
    if (k % 5 == 0)
    {
      c.setLightBarrier(false, t);
      last_barrier_s = t;
    }
    cmd = c.onState(stateAt(t), t + 0.001);
  }
  ASSERT_TRUE(cmd.enable);
  // Its driver dies: zero speed once it has been silent for the timeout, not before.
  for (; t + 0.001 < last_barrier_s + 0.49; t += 0.01)
  {
    cmd = c.onState(stateAt(t), t + 0.001);
    ASSERT_TRUE(cmd.enable) << "stopped " << t - last_barrier_s << " s after the last message";
  }
  for (; t < last_barrier_s + 0.52; t += 0.01)
  {
    cmd = c.onState(stateAt(t), t + 0.001);
  }
  EXPECT_FALSE(cmd.enable);
  EXPECT_EQ(cmd.status.stop_reason, control::StopReason::kLightBarrier);
  EXPECT_NE(c.supervisor().stopText().find("light barrier silent for"), std::string::npos)
      << c.supervisor().stopText();
  // Back (clear): it resumes after the hold, as after a crossing.
  for (int k = 0; k < 150; ++k, t += 0.01)
  {
    c.setLightBarrier(false, t);
    cmd = c.onState(stateAt(t), t + 0.001);
  }
  EXPECT_TRUE(cmd.enable);
}

TEST(PrintController, StopsAreZeroSpeedAtOnceAndCountedOncePerCause)
{
  control::PrintController c = makeController();
  std::string why;
  ASSERT_TRUE(c.supervisor().start(&why));
  c.setPoseConfirmed(true);
  c.setDriver(false, true);
  double t = 10.0;
  control::ControllerCommand cmd;
  for (int k = 0; k < 50; ++k, t += 0.01)
  {
    cmd = c.onState(stateAt(t), t + 0.001);
  }
  ASSERT_TRUE(cmd.status.move);
  EXPECT_TRUE(cmd.enable);
  EXPECT_TRUE(cmd.publish);
  EXPECT_DOUBLE_EQ(cmd.stamp_s, t - 0.01);
  EXPECT_EQ(cmd.stops, 0u);
  EXPECT_FALSE(cmd.new_stop);
  // Between two states nothing new goes out while moving.
  EXPECT_FALSE(c.onTick(t).publish);

  // The light barrier: zero speed on the tick that hears it, one stop.
  c.setLightBarrier(true, t);
  cmd = c.onTick(t);
  EXPECT_EQ(cmd.status.phase, control::PrintPhase::kStopped);
  EXPECT_TRUE(cmd.publish);
  EXPECT_FALSE(cmd.enable);
  EXPECT_EQ(cmd.stamp_s, 0.0);
  for (double v : cmd.motor_rad_s)
  {
    EXPECT_EQ(v, 0.0);
  }
  EXPECT_TRUE(cmd.new_stop);
  EXPECT_EQ(cmd.stops, 1u);
  // Still the same stop on the next states.
  for (int k = 0; k < 10; ++k, t += 0.01)
  {
    cmd = c.onState(stateAt(t), t + 0.001);
    EXPECT_FALSE(cmd.enable);
    EXPECT_FALSE(cmd.new_stop);
    EXPECT_EQ(cmd.stops, 1u);
  }
  // Clear for the hold time: moving again, no new stop.
  c.setLightBarrier(false, t);
  for (int k = 0; k < 150; ++k, t += 0.01)
  {
    cmd = c.onState(stateAt(t), t + 0.001);
  }
  EXPECT_TRUE(cmd.enable);
  EXPECT_EQ(cmd.stops, 1u);
  EXPECT_EQ(cmd.status.last_stop_reason, control::StopReason::kLightBarrier);

  // An invalid state is a second stop, and its command is zero.
  control::StateSample bad = stateAt(t);
  bad.valid = false;
  cmd = c.onState(bad, t + 0.001);
  EXPECT_FALSE(cmd.enable);
  EXPECT_TRUE(cmd.new_stop);
  EXPECT_EQ(cmd.stops, 2u);
  EXPECT_EQ(cmd.status.stop_reason, control::StopReason::kInvalidState);
  // The driver's latch while stopped for the state: the reason changes, which is reported.
  c.setDriver(true, false);
  cmd = c.onState(bad, t + 0.002);
  EXPECT_EQ(cmd.status.stop_reason, control::StopReason::kDriver);
  EXPECT_TRUE(cmd.new_stop);
  EXPECT_EQ(cmd.stops, 3u);
}

TEST(PrintController, TheLayersAskedForAreTheLayersPrintedEvenAboveTheFiles)
{
  // The velocity_controller's `layers` parameter (sim.launch layers:=N) and cdpr_simulate's
  // --layers: the circle's file says 1 layer; 3 asked for are 3, 0 is the file's.
  control::TrajectoryChecks checks;
  checks.min_self_intersections = 0;
  control::TrajectoryConfig circle = control::loadTrajectoryFile(
      std::string(CDPR_TEST_DATA_DIR) + "/controller_circle.yaml", test::referenceGeometry(), checks);
  ASSERT_EQ(circle.layers, 1);
  for (const auto& [asked, expected] : {std::pair<int, int>{3, 3}, {0, 1}, {1, 1}})
  {
    control::ControllerConfig config;
    config.supervisor.layers = asked;
    control::PrintController c(config, test::referenceGeometry(), circle);
    EXPECT_EQ(c.supervisor().layersToPrint(), expected) << asked;
  }
  // Above the file's, the top layer must still fit in the workspace (z up to 1.8 m).
  circle.layer_rise_m = 0.01;
  control::ControllerConfig config;
  config.supervisor.layers = 80;  // z = 1.79 m
  EXPECT_NO_THROW(control::PrintController(config, test::referenceGeometry(), circle));
  config.supervisor.layers = 82;
  try
  {
    control::PrintController c(config, test::referenceGeometry(), circle);
    ADD_FAILURE() << "layer 82 at z = 1.81 m accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.key(), "layers");
    EXPECT_NE(std::string(e.what()).find("workspace.z"), std::string::npos) << e.what();
  }
}
