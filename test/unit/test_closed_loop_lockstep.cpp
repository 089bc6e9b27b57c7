// The lockstep closed loop on short runs of the small test circle: the whole printer tracks
// it, identifies the slack cable, and a seed gives the same run twice (threaded or not).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "cdpr_printer/closed_loop/closed_loop.h"
#include "cdpr_printer/core/config.h"

using namespace cdpr_printer;

namespace
{
closed_loop::ClosedLoopOptions circle(double duration_s, std::uint64_t seed = 7)
{
  closed_loop::ClosedLoopOptions o;
  o.trajectory_path = std::string(CDPR_TEST_DATA_DIR) + "/controller_circle.yaml";
  o.min_self_intersections = 0;
  o.layers = 0;
  o.duration_s = duration_s;
  o.seed = seed;
  return o;
}

struct Outcome
{
  double tracking_mean_m, tracking_max_m, estimate_mean_m, estimate_max_m, slack_rate;
  long states;
  Eigen::Vector3d final_b;
};

Outcome run(const closed_loop::ClosedLoopOptions& o)
{
  closed_loop::ClosedLoop loop(o);
  loop.run();
  const referee::RunScorer& s = loop.scorer();
  return Outcome{s.tracking().mean(),      s.tracking().maxAbs(),
                 s.estimateError().mean(), s.estimateError().maxAbs(),
                 s.slackRate(),            s.estimateError().count(),
                 loop.machine().plant().position()};
}
}  // namespace

TEST(ClosedLoop, TracksTheCircleAndIdentifiesTheSlackCable)
{
  closed_loop::ClosedLoop loop(circle(60.0));
  loop.run();
  EXPECT_NEAR(loop.machineTime(), 60.0, 0.02);
  const referee::RunScorer& s = loop.scorer();
  // Printing started after the unattended start and the move to the start point.
  ASSERT_GT(s.tracking().count(), 3000);
  EXPECT_LT(std::abs(s.tracking().mean()), 0.002);
  EXPECT_LT(s.tracking().maxAbs(), 0.02);
  EXPECT_LT(s.estimateError().maxAbs(), 0.015);
  EXPECT_GE(s.slackRate(), 0.99);
  EXPECT_EQ(loop.lightBarrierCrossings(), 0);
  EXPECT_TRUE(loop.estimator().state().valid());
}

TEST(ClosedLoop, SameSeedSameRunWithOrWithoutTheSecondThread)
{
  closed_loop::ClosedLoopOptions a = circle(25.0, 11);
  closed_loop::ClosedLoopOptions b = a;
  b.parallel_plant = false;
  const Outcome x = run(a);
  const Outcome y = run(b);
  EXPECT_EQ(x.states, y.states);
  EXPECT_EQ(x.tracking_mean_m, y.tracking_mean_m);
  EXPECT_EQ(x.tracking_max_m, y.tracking_max_m);
  EXPECT_EQ(x.estimate_mean_m, y.estimate_mean_m);
  EXPECT_EQ(x.final_b, y.final_b);
  // Another seed is another run.
  const Outcome z = run(circle(25.0, 12));
  EXPECT_NE(x.final_b, z.final_b);
}

TEST(ClosedLoop, ConstantRadiusLetsTheEstimateDriftWithoutLidar)
{
  // The drum radii's estimate is what keeps the encoder-driven state right between lidar
  // fixes: through 8 s without any lidar, the estimate drifts further with the initial
  // radius kept.
  const auto blackout_error = [](bool constant_radius)
  {
    closed_loop::ClosedLoopOptions o = circle(48.0);
    o.ablations.constant_radius = constant_radius;
    closed_loop::ClosedLoop loop(o);
    while (loop.machineTime() < 38.0)
    {
      loop.step();
    }
    sim::FaultRequest blackout;
    blackout.kind = sim::FaultKind::kLidarBlackout;
    blackout.duration_s = 8.0;
    EXPECT_TRUE(loop.injectFault(blackout).ok);
    double worst = 0.0;
    while (loop.step())
    {
      worst = std::max(worst, (loop.estimator().state().robot.b_m -
                               loop.machine().plant().position()).norm());
    }
    return worst;
  };
  const double estimated = blackout_error(false);
  const double constant = blackout_error(true);
  std::printf("worst B error through the blackout: %.2f mm estimated radii, %.2f mm constant\n",
              1e3 * estimated, 1e3 * constant);
  EXPECT_GT(constant, 1.25 * estimated) << "estimated " << estimated << " m, constant " << constant;
}

TEST(ClosedLoop, WithoutSlackRegulationTheSlackCableHangsSlacker)
{
  // The gamma_t - gamma_m term keeps the slack cable a few millimetres slack; without it the
  // cable's extra length is whatever the other three leave it.
  const auto extra_length = [](bool regulated)
  {
    closed_loop::ClosedLoopOptions o = circle(50.0);
    o.ablations.no_slack_regulation = !regulated;
    closed_loop::ClosedLoop loop(o);
    loop.run();
    EXPECT_GT(loop.scorer().slackExtraLength().count(), 1000);
    return loop.scorer().slackExtraLength().mean();
  };
  const double regulated = extra_length(true);
  const double free = extra_length(false);
  EXPECT_GT(free, 2.0 * regulated) << "regulated " << regulated << " m, free " << free << " m";
}

TEST(ClosedLoop, LightBarrierCrossingsStopAndResume)
{
  closed_loop::ClosedLoopOptions o = circle(40.0);
  o.light_barrier_rate_per_hour = 600.0;  // every 6 s on average
  closed_loop::ClosedLoop loop(o);
  loop.run();
  EXPECT_GT(loop.lightBarrierCrossings(), 0);
  EXPECT_NE(loop.summary(1.0).find("light barrier x"), std::string::npos) << loop.summary(1.0);
  EXPECT_LT(loop.scorer().tracking().maxAbs(), 0.02);
}

TEST(ClosedLoop, BadOptionsAreRefusedWithTheirName)
{
  closed_loop::ClosedLoopOptions o = circle(10.0);
  o.light_barrier_rate_per_hour = -1.0;
  try
  {
    closed_loop::validateOptions(o);
    FAIL() << "a negative rate was accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_NE(std::string(e.what()).find("light_barrier_rate_per_hour"), std::string::npos);
  }
  o = circle(std::nan(""));
  EXPECT_THROW(closed_loop::validateOptions(o), core::ConfigError);
  o = circle(10.0);
  o.trajectory_path = "/nonexistent/trajectory.yaml";
  EXPECT_THROW(closed_loop::ClosedLoop loop(o), core::ConfigError);
}
