// sim::Plant under long, varied winch motion: every 10 ms step must give a converged
// equilibrium, also while the slack cable changes and while all four cables are taut (the
// hand-over, statically indeterminate), at typical and at maximum motor speeds.
#include <gtest/gtest.h>

#include "test_support.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/plant.h"
#include "cdpr_printer/sim/plant_config.h"
#include "cdpr_printer/sim/winch_drum.h"

using cdpr_printer::sim::CableArray;
using cdpr_printer::sim::Plant;
using cdpr_printer::sim::PlantConfig;

namespace
{
struct Sine
{
  double amplitude, frequency_hz, phase;
  double at(double t) const { return amplitude * std::sin(2.0 * M_PI * frequency_hz * t + phase); }
};

// A seeded smooth reference path of B inside the workspace (sums of slow sines around the
// middle: x within +-0.9 m, y within 0.2 +- 1.1 m, z within 1.1 +- 0.3 m) and, per cable, a
// smooth pay-out perturbation of up to +-`perturbation_m` (0.03-0.28 Hz) that makes cables
// go slack and taut again.
class Scenario
{
public:
  Scenario(std::uint64_t seed, double speed_scale, double perturbation_m)
  {
    cdpr_printer::sim::SplitMix64 rng(seed);
    const double amplitude[3] = {0.9, 1.1, 0.3};
    const double share[3] = {0.5, 0.3, 0.2};
    for (int axis = 0; axis < 3; ++axis)
    {
      for (int k = 0; k < 3; ++k)
      {
        path_[axis][k] = {amplitude[axis] * share[k], speed_scale * (0.004 + 0.012 * rng.uniform()),
                          2.0 * M_PI * rng.uniform()};
      }
    }
    for (int i = 0; i < 4; ++i)
    {
      for (int k = 0; k < 3; ++k)
      {
        perturbation_[i][k] = {perturbation_m * share[k], 0.03 + 0.25 * rng.uniform(),
                               2.0 * M_PI * rng.uniform()};
      }
    }
  }
  Eigen::Vector3d b(double t) const
  {
    const double centre[3] = {0.0, 0.2, 1.1};
    Eigen::Vector3d out;
    for (int axis = 0; axis < 3; ++axis)
    {
      out[axis] = centre[axis];
      for (const Sine& s : path_[axis])
      {
        out[axis] += s.at(t);
      }
    }
    return out;
  }
  double perturbation(int cable, double t) const
  {
    double d = 0.0;
    for (const Sine& s : perturbation_[cable])
    {
      d += s.at(t);
    }
    return d;
  }

private:
  std::array<std::array<Sine, 3>, 3> path_;
  std::array<std::array<Sine, 3>, 4> perturbation_;
};

struct RunStats
{
  int steps = 0;
  int failed = 0;
  int recovered = 0;
  int slack_changes = 0;
  int four_taut_steps = 0;
  double max_net_force_n = 0.0;
  double max_payout_mismatch_m = 0.0;
  double max_fresh_solve_difference_m = 0.0;
  double max_speed_rpm = 0.0;
  bool left_workspace = false;
};

// Drives the four winches so that each pay-out follows its straight-line ideal length
// |B_ref(t) - A_i| (from the start pay-out) plus its perturbation: each motor turns towards
// the angle of that pay-out (WinchDrum::motorAngleForPayout) at most at `max_rpm`.
RunStats run(const Scenario& scenario, double duration_s, double max_rpm)
{
  RunStats stats;
  Plant plant(cdpr_printer::test::referenceGeometry(), cdpr_printer::test::shippedPlantConfig());
  CableArray motors{0.0, 0.0, 0.0, 0.0};
  bool reset = false;
  for (int slack = 0; slack < 4 && !reset; ++slack)
  {
    reset = plant.resetAtPose(scenario.b(0.0), slack, 0.02, motors).ok();
  }
  EXPECT_TRUE(reset);
  if (!reset)
  {
    return stats;
  }
  std::array<double, 4> payout0{}, chord0{};
  for (int i = 0; i < 4; ++i)
  {
    payout0[i] = plant.payout(i);
    chord0[i] =
        (scenario.b(0.0) - cdpr_printer::test::referenceGeometry().cables[i].pulley_axis_point)
            .norm();
  }
  const double dt = 0.01;
  const double max_speed = max_rpm / 60.0 * 2.0 * M_PI;
  const auto& ws = cdpr_printer::test::referenceGeometry().workspace;
  cdpr_printer::sim::EquilibriumSolver fresh(cdpr_printer::test::referenceGeometry(),
                                             cdpr_printer::test::shippedPlantConfig().chain);
  int slackest = plant.slackestCable();
  stats.steps = static_cast<int>(std::lround(duration_s / dt));
  for (int k = 1; k <= stats.steps; ++k)
  {
    const double t = k * dt;
    const Eigen::Vector3d ref = scenario.b(t);
    for (int i = 0; i < 4; ++i)
    {
      const double target =
          payout0[i] +
          ((ref - cdpr_printer::test::referenceGeometry().cables[i].pulley_axis_point).norm() -
           chord0[i]) +
          scenario.perturbation(i, t) - scenario.perturbation(i, 0.0);
      const double wanted = plant.winch(i).motorAngleForPayout(target);
      const double speed = std::max(-max_speed, std::min(max_speed, (wanted - motors[i]) / dt));
      stats.max_speed_rpm = std::max(stats.max_speed_rpm, std::abs(speed) * 60.0 / (2.0 * M_PI));
      motors[i] += speed * dt;
    }
    const auto status = plant.step(dt, motors, 0.3);
    if (!status.ok)
    {
      ++stats.failed;
      ADD_FAILURE() << "t = " << t << " s: " << status.message;
      continue;
    }
    stats.recovered += status.substeps > 0 ? 1 : 0;
    // Net force on B from the reported cable forces, independently of the solver's residual.
    Eigen::Vector3d net(
        0.0, 0.0, -plant.loadMass() * cdpr_printer::test::referenceGeometry().gravity_m_per_s2);
    int taut = 0;
    for (int i = 0; i < 4; ++i)
    {
      net -= plant.cable(i).force_world;
      taut += plant.slack(i) ? 0 : 1;
      stats.max_payout_mismatch_m = std::max(stats.max_payout_mismatch_m,
                                             std::abs(plant.cable(i).payout_m - plant.payout(i)));
    }
    stats.max_net_force_n = std::max(stats.max_net_force_n, net.norm());
    stats.four_taut_steps += taut == 4 ? 1 : 0;
    if (plant.slackestCable() != slackest)
    {
      slackest = plant.slackestCable();
      ++stats.slack_changes;
    }
    const Eigen::Vector3d& b = plant.position();
    stats.left_workspace = stats.left_workspace || !ws.contains(b);
    if (k % 500 == 0)
    {
      // A cold solve (no warm start, straight-cable exit angles, 1.2 cm away) at the same
      // pay-outs finds the same B: the warm-started history did not drift to another state.
      CableArray payouts{};
      for (int i = 0; i < 4; ++i)
      {
        payouts[i] = plant.payout(i);
      }
      fresh.resetWarmStart();
      const auto r =
          fresh.solvePayouts(payouts, plant.loadMass(), b + Eigen::Vector3d(0.01, -0.005, 0.005));
      EXPECT_TRUE(r.ok()) << r.message;
      stats.max_fresh_solve_difference_m =
          std::max(stats.max_fresh_solve_difference_m, (r.pose - b).norm());
    }
  }
  return stats;
}

void expectHealthy(const RunStats& s)
{
  EXPECT_EQ(s.failed, 0);
  // The recovery by sub-steps is a safety net: a plain warm-started solve must suffice.
  EXPECT_EQ(s.recovered, 0);
  // Solver target 1e-6 N (polish), accepted at force_tolerance_n = 1e-3 N; 1e-5 N allows
  // for the rounding of the recomputed sum (4 forces of ~400 N: ~1e-13 N).
  EXPECT_LT(s.max_net_force_n, 1e-5);
  // Pay-out mode: free span + pulley side gives back the winch pay-out (split to ~1e-12 m).
  EXPECT_LT(s.max_payout_mismatch_m, 1e-9);
  // Both solves stop at pulley_tolerance_m (1e-7 m) on U and ~1e-6 N on B: 1e-6 m.
  EXPECT_LT(s.max_fresh_solve_difference_m, 1e-6);
  EXPECT_FALSE(s.left_workspace);
}
}  // namespace

// 60 s at 100 Hz, up to 1500 rpm, B at up to ~5 cm/s, +-2.5 cm pay-out perturbations. This
// seed's run crosses 17 slack-cable changes and ~1400 steps with four taut cables (before the
// exact pay-out split, 47 of its steps failed: "pulley exit points did not settle").
TEST(SimPlantStress, SixtySecondsOfRandomWinchMotion)
{
  const RunStats s = run(Scenario(2, 1.0, 0.025), 60.0, 1500.0);
  EXPECT_EQ(s.steps, 6000);
  expectHealthy(s);
  // The scenario really exercises the hard cases.
  EXPECT_GE(s.slack_changes, 8);
  EXPECT_GE(s.four_taut_steps, 300);
  EXPECT_LE(s.max_speed_rpm, 1500.0 + 1e-9);
}

// Faster: B three times faster and larger perturbations, motors up to their 4000 rpm limit.
TEST(SimPlantStress, FastMotionAtTheMotorLimit)
{
  const RunStats s = run(Scenario(11, 3.0, 0.03), 15.0, 4000.0);
  EXPECT_EQ(s.steps, 1500);
  expectHealthy(s);
  EXPECT_GE(s.slack_changes, 2);
  EXPECT_GT(s.max_speed_rpm, 1500.0);
}
