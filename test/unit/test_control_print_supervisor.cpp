// The print state machine and every safety reaction.
#include "cdpr_printer/control/print_controller.h"
#include "cdpr_printer/control/print_supervisor.h"

#include "test_support.h"

#include <gtest/gtest.h>

#include <fstream>
#include <functional>

using namespace cdpr_printer;
using control::PrintPhase;
using control::StopReason;
namespace test = cdpr_printer::test;

namespace
{
control::TrajectoryConfig twoLayers()
{
  control::TrajectoryConfig t;
  t.name = "square";
  t.points = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
  t.speed_m_s = 0.03;
  t.layers = 2;
  t.first_layer_height_m = 1.0;
  t.layer_rise_m = 0.01;
  return t;
}

struct Fixture
{
  control::SupervisorConfig config;
  control::SupervisorInput in;
  double length = 4.0;
  bool barrier_alive = true;  // the barrier's messages keep coming

  Fixture()
  {
    config.between_layers_s = 2.0;
    config.light_barrier_hold_s = 3.0;
    config.ramp_s = 1.0;
    in.have_state = true;
    in.state_valid = true;
    in.fk_certified = true;
    in.driver_enabled = true;
    in.b_m = Eigen::Vector3d(0.0, 0.0, 1.0);
    in.free_length_m.fill(3.0);
  }
  control::PrintSupervisor make(double powder_kg = 40.0)
  {
    return control::PrintSupervisor(config, test::referenceGeometry(), twoLayers(), length,
                                    Eigen::Vector2d(-0.5, -0.5), powder_kg);
  }
  control::SupervisorOutput at(control::PrintSupervisor& s, double t)
  {
    in.now_s = t;
    in.state_stamp_s = t - 0.005;
    in.light_barrier_stamp_s = barrier_alive ? t - 0.01 : in.light_barrier_stamp_s;
    return s.step(in);
  }
};

/// Runs the supervisor to the printing phase (start point reached at t = 1 s).
control::SupervisorOutput printing(Fixture& f, control::PrintSupervisor& s)
{
  std::string why;
  EXPECT_TRUE(s.start(&why));
  f.at(s, 0.0);
  EXPECT_EQ(s.phase(), PrintPhase::kWaitingForPose);
  f.at(s, 0.01);
  EXPECT_EQ(s.phase(), PrintPhase::kWaitingForPose);  // not confirmed yet
  f.in.pose_confirmed = true;
  control::SupervisorOutput out = f.at(s, 0.02);
  EXPECT_EQ(out.phase, PrintPhase::kMovingToStart);
  out = f.at(s, 0.5);
  EXPECT_TRUE(out.move);
  EXPECT_FALSE(out.follow_curve);
  EXPECT_EQ(out.valve_opening, 0.0);
  EXPECT_NEAR(out.target_m.x(), -0.5, 1e-12);
  EXPECT_NEAR(out.target_m.z(), 1.0, 1e-12);
  f.in.b_m = Eigen::Vector3d(-0.5, -0.498, 1.0);
  out = f.at(s, 1.0);
  EXPECT_TRUE(out.start_curve);
  EXPECT_EQ(out.phase, PrintPhase::kPrinting);
  return out;
}
}  // namespace

TEST(PrintSupervisor, PrintsEveryLayerThenFinishes)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.in.s_m = 0.0;
  control::SupervisorOutput out = f.at(s, 1.5);
  EXPECT_EQ(out.layer, 1);
  EXPECT_EQ(out.valve_opening, 1.0);
  EXPECT_NEAR(out.speed_m_s, 0.015, 1e-9);  // half-way up the 1 s ramp
  out = f.at(s, 3.0);
  EXPECT_NEAR(out.speed_m_s, 0.03, 1e-12);
  f.in.s_m = 4.0;  // one lap
  out = f.at(s, 140.0);
  EXPECT_EQ(out.phase, PrintPhase::kBetweenLayers);
  EXPECT_EQ(out.valve_opening, 0.0);
  out = f.at(s, 141.0);
  EXPECT_EQ(out.speed_m_s, 0.0);
  out = f.at(s, 142.1);
  EXPECT_EQ(out.phase, PrintPhase::kPrinting);
  EXPECT_EQ(out.layer, 2);
  out = f.at(s, 143.0);
  EXPECT_NEAR(out.height_m, 1.01, 1e-12);  // layer rise
  f.in.s_m = 8.0;
  out = f.at(s, 280.0);
  EXPECT_EQ(out.phase, PrintPhase::kFinished);
  EXPECT_FALSE(out.move);
  EXPECT_EQ(out.valve_opening, 0.0);
}

TEST(PrintSupervisor, FictiveHeightRaisesTheTarget)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.in.fictive_height_m = 0.04;
  EXPECT_NEAR(f.at(s, 2.0).height_m, 1.04, 1e-12);
}

TEST(PrintSupervisor, LightBarrierStopsAtOnceAndResumesAfterTheHold)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.at(s, 5.0);
  f.in.light_barrier_interrupted = true;
  control::SupervisorOutput out = f.at(s, 5.01);
  EXPECT_EQ(out.phase, PrintPhase::kStopped);
  EXPECT_EQ(out.stop_reason, StopReason::kLightBarrier);
  EXPECT_FALSE(out.move);  // zero speed in this very period
  EXPECT_EQ(out.valve_opening, 0.0);
  f.in.light_barrier_interrupted = false;
  EXPECT_EQ(f.at(s, 6.0).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 8.9).phase, PrintPhase::kStopped);
  f.in.light_barrier_interrupted = true;  // crossed again: the hold restarts
  EXPECT_EQ(f.at(s, 9.0).phase, PrintPhase::kStopped);
  f.in.light_barrier_interrupted = false;
  EXPECT_EQ(f.at(s, 9.5).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 12.4).phase, PrintPhase::kStopped);
  out = f.at(s, 12.6);
  EXPECT_EQ(out.phase, PrintPhase::kPrinting);
  EXPECT_EQ(out.last_stop_reason, StopReason::kLightBarrier);
  EXPECT_LT(out.speed_m_s, 0.03);  // ramping up again
}

TEST(PrintSupervisor, ABarrierThatFallsSilentStopsAndHoldsOnceItSpeaksAgain)
{
  Fixture f;  // barrier timeout 0.5 s, hold 3 s
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.at(s, 5.0);
  f.barrier_alive = false;  // last message at 4.99
  EXPECT_EQ(f.at(s, 5.45).phase, PrintPhase::kPrinting);
  const control::SupervisorOutput out = f.at(s, 5.55);
  EXPECT_EQ(out.phase, PrintPhase::kStopped);
  EXPECT_EQ(out.stop_reason, StopReason::kLightBarrier);
  EXPECT_FALSE(out.move);
  EXPECT_NE(s.stopText().find("silent"), std::string::npos) << s.stopText();
  EXPECT_EQ(f.at(s, 60.0).phase, PrintPhase::kStopped);  // silent: never resumes
  f.barrier_alive = true;
  EXPECT_EQ(f.at(s, 61.0).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 63.9).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 64.1).phase, PrintPhase::kPrinting);
}

TEST(PrintSupervisor, LightBarrierWaitsForTheOperatorWhenConfigured)
{
  Fixture f;
  f.config.light_barrier_auto_resume = false;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.in.light_barrier_interrupted = true;
  f.at(s, 2.0);
  f.in.light_barrier_interrupted = false;
  EXPECT_EQ(f.at(s, 100.0).phase, PrintPhase::kStopped);
  std::string why;
  ASSERT_TRUE(s.resume(&why));
  EXPECT_EQ(f.at(s, 100.01).phase, PrintPhase::kPrinting);
}

TEST(PrintSupervisor, AStateFaultDuringTheBarrierHoldDoesNotShortenIt)
{
  Fixture f;  // barrier hold 3 s, state-fault hold 2 s
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.in.light_barrier_interrupted = true;
  EXPECT_EQ(f.at(s, 5.0).stop_reason, StopReason::kLightBarrier);
  f.in.light_barrier_interrupted = false;
  EXPECT_EQ(f.at(s, 6.0).phase, PrintPhase::kStopped);  // clear from 6.0: printing at 9.0
  f.in.state_valid = false;  // one bad state during the hold
  EXPECT_EQ(f.at(s, 6.5).stop_reason, StopReason::kInvalidState);
  f.in.state_valid = true;
  EXPECT_EQ(f.at(s, 6.51).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 8.6).phase, PrintPhase::kStopped);  // the state's 2 s, not the barrier's 3 s
  EXPECT_EQ(f.at(s, 8.95).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 9.05).phase, PrintPhase::kPrinting);
}

TEST(PrintSupervisor, AStopThatWaitsForTheOperatorKeepsWaitingAfterAStateFault)
{
  // The light barrier without the automatic resume.
  Fixture f;
  f.config.light_barrier_auto_resume = false;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.in.light_barrier_interrupted = true;
  f.at(s, 2.0);
  f.in.light_barrier_interrupted = false;
  f.at(s, 3.0);
  f.in.state_valid = false;
  EXPECT_EQ(f.at(s, 4.0).stop_reason, StopReason::kInvalidState);
  f.in.state_valid = true;
  EXPECT_EQ(f.at(s, 4.01).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 60.0).phase, PrintPhase::kStopped);
  std::string why;
  ASSERT_TRUE(s.resume(&why));
  EXPECT_EQ(f.at(s, 60.01).phase, PrintPhase::kPrinting);

  // B outside the workspace, then a stale state.
  Fixture g;
  control::PrintSupervisor t = g.make();
  printing(g, t);
  g.in.b_m.z() = 0.5;
  EXPECT_EQ(g.at(t, 2.0).stop_reason, StopReason::kOutsideWorkspace);
  g.in.b_m.z() = 1.0;
  g.in.now_s = 3.0;
  g.in.state_stamp_s = 2.0;  // a second old
  g.in.light_barrier_stamp_s = 2.99;  // the barrier is alive
  EXPECT_EQ(t.step(g.in).stop_reason, StopReason::kStaleState);
  EXPECT_EQ(g.at(t, 3.01).phase, PrintPhase::kStopped);
  EXPECT_EQ(g.at(t, 60.0).phase, PrintPhase::kStopped);
}

TEST(PrintSupervisor, EverySafetyCheckStopsWithItsReason)
{
  struct Case
  {
    const char* name;
    std::function<void(control::SupervisorInput&)> spoil;
    StopReason reason;
    const char* text;
  };
  const std::vector<Case> cases = {
      {"driver", [](control::SupervisorInput& in) { in.driver_stopped = true; },
       StopReason::kDriver, "winch driver"},
      {"invalid", [](control::SupervisorInput& in) { in.state_valid = false; },
       StopReason::kInvalidState, "invalid"},
      {"uncertified", [](control::SupervisorInput& in) { in.fk_certified = false; },
       StopReason::kFkNotCertified, "certify"},
      {"workspace", [](control::SupervisorInput& in) { in.b_m.z() = 0.55; },
       StopReason::kOutsideWorkspace, "z = 0.550"},
      {"length", [](control::SupervisorInput& in) { in.free_length_m[2] = 9.0; },
       StopReason::kCableLength, "cable 2"},
      {"nan", [](control::SupervisorInput& in) { in.b_m.x() = std::nan(""); },
       StopReason::kOutsideWorkspace, "x = nan"},
  };
  for (const Case& c : cases)
  {
    Fixture f;
    control::PrintSupervisor s = f.make();
    printing(f, s);
    c.spoil(f.in);
    const control::SupervisorOutput out = f.at(s, 2.0);
    EXPECT_EQ(out.phase, PrintPhase::kStopped) << c.name;
    EXPECT_EQ(out.stop_reason, c.reason) << c.name;
    EXPECT_FALSE(out.move) << c.name;
    EXPECT_NE(s.stopText().find(c.text), std::string::npos) << c.name << ": " << s.stopText();
    // Resume is refused while the cause is still there, and says why.
    std::string why;
    EXPECT_FALSE(s.resume(&why)) << c.name;
    EXPECT_NE(why.find(c.text), std::string::npos) << c.name << ": " << why;
    EXPECT_EQ(f.at(s, 2.01).phase, PrintPhase::kStopped) << c.name;
  }
}

TEST(PrintSupervisor, StaleStateStops)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.in.now_s = 2.0;
  f.in.state_stamp_s = 1.94;  // 60 ms old
  f.in.light_barrier_stamp_s = 1.99;
  const control::SupervisorOutput out = s.step(f.in);
  EXPECT_EQ(out.stop_reason, StopReason::kStaleState);
  EXPECT_NE(s.stopText().find("0.060 s old"), std::string::npos) << s.stopText();
  // Fresh again (seen by a period), the operator resumes.
  f.at(s, 2.05);
  std::string why;
  ASSERT_TRUE(s.resume(&why)) << why;
  EXPECT_EQ(f.at(s, 2.1).phase, PrintPhase::kPrinting);
}

TEST(PrintSupervisor, StateFaultsResumeAfterTheHoldOtherStopsWaitForTheOperator)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.in.fk_certified = false;
  EXPECT_EQ(f.at(s, 2.0).stop_reason, StopReason::kFkNotCertified);
  f.in.fk_certified = true;
  EXPECT_EQ(f.at(s, 2.5).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 4.4).phase, PrintPhase::kStopped);  // good for 1.9 s of the 2 s hold
  EXPECT_EQ(f.at(s, 4.6).phase, PrintPhase::kPrinting);
  // Outside the workspace: no resume however long it is fine again.
  f.in.b_m.z() = 0.5;
  EXPECT_EQ(f.at(s, 5.0).stop_reason, StopReason::kOutsideWorkspace);
  f.in.b_m.z() = 1.0;
  EXPECT_EQ(f.at(s, 60.0).phase, PrintPhase::kStopped);
  // Without the automatic resume, a state fault waits for the operator too.
  Fixture g;
  g.config.state_fault_auto_resume = false;
  control::PrintSupervisor t = g.make();
  printing(g, t);
  g.in.state_valid = false;
  g.at(t, 2.0);
  g.in.state_valid = true;
  EXPECT_EQ(g.at(t, 60.0).phase, PrintPhase::kStopped);
}

TEST(PrintSupervisor, PauseResumeAndOperatorStop)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  std::string why;
  EXPECT_FALSE(s.pause(&why));
  EXPECT_NE(why.find("nothing to pause"), std::string::npos);
  printing(f, s);
  ASSERT_TRUE(s.pause(&why));
  control::SupervisorOutput out = f.at(s, 2.0);
  EXPECT_EQ(out.phase, PrintPhase::kPaused);
  EXPECT_EQ(out.speed_m_s, 0.0);
  EXPECT_EQ(out.valve_opening, 0.0);
  EXPECT_TRUE(out.move);  // holds its place on the curve
  ASSERT_TRUE(s.resume(&why));
  EXPECT_EQ(f.at(s, 3.0).phase, PrintPhase::kPrinting);
  s.stop();
  out = f.at(s, 4.0);
  EXPECT_EQ(out.stop_reason, StopReason::kOperator);
  EXPECT_FALSE(out.move);
  ASSERT_TRUE(s.resume(&why));
  EXPECT_EQ(f.at(s, 5.0).phase, PrintPhase::kPrinting);
  EXPECT_FALSE(s.start(&why));
}

TEST(PrintSupervisor, AStopWinsOverAPauseOfTheSamePeriodInEitherOrder)
{
  for (const bool pause_first : {true, false})
  {
    Fixture f;
    control::PrintSupervisor s = f.make();
    printing(f, s);
    std::string why;
    if (pause_first)
    {
      EXPECT_TRUE(s.pause(&why));
      s.stop();
    }
    else
    {
      s.stop();
      EXPECT_FALSE(s.pause(&why));  // the pending stop wins
    }
    control::SupervisorOutput out = f.at(s, 2.0);
    EXPECT_EQ(out.phase, PrintPhase::kStopped) << pause_first;
    EXPECT_EQ(out.stop_reason, StopReason::kOperator) << pause_first;
    EXPECT_FALSE(out.move) << pause_first;
    EXPECT_EQ(out.speed_m_s, 0.0);
    for (double t = 2.01; t < 3.0; t += 0.01)
    {
      out = f.at(s, t);
      ASSERT_EQ(out.phase, PrintPhase::kStopped) << pause_first << " at " << t;
      ASSERT_FALSE(out.move);
    }
    EXPECT_FALSE(s.pause(&why));
    // A later resume prints again, under the ramp.
    ASSERT_TRUE(s.resume(&why)) << why;
    out = f.at(s, 3.0);
    EXPECT_EQ(out.phase, PrintPhase::kPrinting) << pause_first;
    out = f.at(s, 3.5);
    EXPECT_TRUE(out.move);
    EXPECT_NEAR(out.speed_m_s, 0.015, 1e-9);
  }
}

TEST(PrintSupervisor, AResumeOfTheSamePeriodDoesNotUndoAStop)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  std::string why;
  ASSERT_TRUE(s.pause(&why));
  f.at(s, 2.0);
  ASSERT_TRUE(s.resume(&why));
  s.stop();
  EXPECT_EQ(f.at(s, 2.01).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 2.5).phase, PrintPhase::kStopped);
}

TEST(PrintSupervisor, APauseWithTheLightBarrierInTheSamePeriodKeepsTheBarrierStop)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  std::string why;
  ASSERT_TRUE(s.pause(&why));
  f.in.light_barrier_interrupted = true;
  control::SupervisorOutput out = f.at(s, 2.0);
  EXPECT_EQ(out.phase, PrintPhase::kStopped);
  EXPECT_EQ(out.stop_reason, StopReason::kLightBarrier);
  EXPECT_FALSE(out.move);
  EXPECT_EQ(out.speed_m_s, 0.0);
  EXPECT_FALSE(s.pause(&why));
  f.in.light_barrier_interrupted = false;
  out = f.at(s, 2.5);
  EXPECT_EQ(out.stop_reason, StopReason::kLightBarrier);  // keeps its reason through the hold
  EXPECT_NE(s.stopText().find("light barrier"), std::string::npos) << s.stopText();
  EXPECT_EQ(f.at(s, 5.4).phase, PrintPhase::kStopped);  // 2.9 s of the 3 s hold
  out = f.at(s, 5.6);
  EXPECT_EQ(out.phase, PrintPhase::kPrinting);
  EXPECT_TRUE(out.move);
}

TEST(PrintSupervisor, AResumeWhileTheBarrierIsInterruptedIsRefusedWithTheReason)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  f.in.light_barrier_interrupted = true;
  f.at(s, 2.0);
  std::string why;
  EXPECT_FALSE(s.resume(&why));
  EXPECT_NE(why.find("light barrier interrupted"), std::string::npos) << why;
  // An operator's stop on top: still refused while the barrier is interrupted.
  s.stop();
  f.at(s, 2.1);
  EXPECT_FALSE(s.resume(&why));
  f.in.light_barrier_interrupted = false;
  f.at(s, 2.2);
  EXPECT_TRUE(s.resume(&why)) << why;
  EXPECT_EQ(f.at(s, 2.3).phase, PrintPhase::kPrinting);
}

TEST(PrintSupervisor, AStopWhileWaitingForThePoseHoldsUntilAResumeOrAStart)
{
  for (const bool by_start : {false, true})
  {
    Fixture f;
    control::PrintSupervisor s = f.make();
    std::string why;
    ASSERT_TRUE(s.start(&why));
    EXPECT_EQ(f.at(s, 0.0).phase, PrintPhase::kWaitingForPose);
    s.stop();
    EXPECT_EQ(f.at(s, 0.01).phase, PrintPhase::kStopped);
    f.in.pose_confirmed = true;
    for (double t = 0.02; t < 2.0; t += 0.1)
    {
      const control::SupervisorOutput out = f.at(s, t);
      ASSERT_EQ(out.phase, PrintPhase::kStopped) << t;
      ASSERT_FALSE(out.move);
    }
    ASSERT_TRUE(by_start ? s.start(&why) : s.resume(&why)) << why;
    // Back to the pose wait, which the confirmed pose passes in the same period.
    EXPECT_EQ(f.at(s, 2.0).phase, PrintPhase::kMovingToStart);
  }
}

TEST(PrintSupervisor, DisabledDrivesStopThePrintAndCloseTheValveUntilAResume)
{
  Fixture f;
  control::PrintSupervisor s = f.make();
  printing(f, s);
  EXPECT_EQ(f.at(s, 3.0).valve_opening, 1.0);
  f.in.driver_enabled = false;  // /winch/disable
  control::SupervisorOutput out = f.at(s, 3.01);
  EXPECT_EQ(out.phase, PrintPhase::kStopped);
  EXPECT_EQ(out.stop_reason, StopReason::kDriver);
  EXPECT_EQ(out.valve_opening, 0.0);
  EXPECT_FALSE(out.move);
  EXPECT_NE(s.stopText().find("not enabled"), std::string::npos) << s.stopText();
  std::string why;
  EXPECT_FALSE(s.resume(&why));
  EXPECT_NE(why.find("not enabled"), std::string::npos) << why;
  // /winch/enable alone does not move: the stop waits for the operator.
  f.in.driver_enabled = true;
  EXPECT_EQ(f.at(s, 10.0).phase, PrintPhase::kStopped);
  EXPECT_EQ(f.at(s, 20.0).valve_opening, 0.0);
  ASSERT_TRUE(s.resume(&why)) << why;
  out = f.at(s, 21.0);
  EXPECT_EQ(out.phase, PrintPhase::kPrinting);
  EXPECT_EQ(out.speed_m_s, 0.0);  // the ramp starts from zero
  EXPECT_NEAR(f.at(s, 21.5).speed_m_s, 0.015, 1e-9);
}

TEST(PrintSupervisor, ThePrintWaitsForEnabledDrivesBeforeMoving)
{
  Fixture f;
  f.in.driver_enabled = false;
  control::PrintSupervisor s = f.make();
  std::string why;
  ASSERT_TRUE(s.start(&why));
  f.in.pose_confirmed = true;
  f.at(s, 0.0);
  EXPECT_EQ(f.at(s, 1.0).phase, PrintPhase::kWaitingForPose);
  f.in.driver_enabled = true;
  EXPECT_EQ(f.at(s, 1.01).phase, PrintPhase::kMovingToStart);
}

TEST(PrintSupervisor, EmptyDrumPausesForARefill)
{
  Fixture f;
  f.config.powder_flow_kg_s = 0.1;
  f.config.refill_below_kg = 1.0;
  control::PrintSupervisor s = f.make(1.5);
  printing(f, s);
  control::SupervisorOutput out = f.at(s, 3.0);
  EXPECT_EQ(out.phase, PrintPhase::kPrinting);
  out = f.at(s, 7.0);  // 0.4 kg more
  EXPECT_EQ(out.phase, PrintPhase::kRefilling);
  EXPECT_TRUE(out.request_refill);
  EXPECT_EQ(out.valve_opening, 0.0);
  EXPECT_FALSE(f.at(s, 8.0).request_refill);  // asked once
  s.refilled(50.0);
  out = f.at(s, 9.0);
  EXPECT_EQ(out.phase, PrintPhase::kPrinting);
  EXPECT_NEAR(out.powder_kg, 50.0, 1e-9);
}

TEST(ControllerConfig, ShippedFileLoadsAndBadValuesNameTheKey)
{
  const control::ControllerConfig c =
      control::loadControllerConfigFile(test::shippedConfig("controller.yaml"));
  EXPECT_DOUBLE_EQ(c.supervisor.stale_state_s, 0.05);
  EXPECT_DOUBLE_EQ(c.law.slack_target_rad, 0.06);
  const std::string dir = ::testing::TempDir();
  auto write = [&](const std::string& text)
  {
    const std::string path = dir + "/controller_bad.yaml";
    std::ofstream(path) << text;
    return path;
  };
  try
  {
    control::loadControllerConfigFile(write("supervisor:\n  stale_state_s: -1\n"));
    ADD_FAILURE();
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.key(), "supervisor.stale_state_s");
  }
  try
  {
    control::loadControllerConfigFile(write("supervisor:\n  stale_state: 0.05\n"));
    ADD_FAILURE();
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_NE(std::string(e.what()).find("stale_state"), std::string::npos) << e.what();
  }
}
