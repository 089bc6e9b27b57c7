// sim::Plant under long, varied winch motion: every 10 ms step must give a converged
// equilibrium, also while the slack cable changes and while all four cables are taut (the
// hand-over, statically indeterminate), at typical and at maximum motor speeds. Each step is
// checked against facts the plant does not report about itself: the force balance of B from
// the cable forces, the chain shapes closing on B and on the pulley exit points (rebuilt here
// from the geometry), tension-only cables, the pay-out split, a cold re-solve, and the
// controller's own model (core FK of the plant's free spans, core pay-out of that state).
#include <gtest/gtest.h>

#include "test_support.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/kinematics.h"
#include "cdpr_printer/sim/plant.h"
#include "cdpr_printer/sim/plant_config.h"
#include "cdpr_printer/sim/split_mix64.h"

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
  double max_chain_closure_m = 0.0;
  double min_tension_n = 1e9;
  double max_stretch_excess = 0.0;
  double max_core_fk_difference_m = 0.0;
  double max_core_payout_difference_m = 0.0;
  double max_tracked_fk_difference_m = 0.0;
  int other_root_steps = 0;
  int fold_steps = 0;
  int core_fk_failures = 0;
  int slack_disagreements = 0;
  int single_slack_steps = 0;
  double max_b_speed_m_s = 0.0;
  bool left_workspace = false;
};

// The chains' 20 segments: a slack cable's sag force is off by ~0.5 N at 5-10 N, B by ~1e-5 m.
constexpr double kSameRoot_m = 2e-5;

/// Pulley exit point of cable i for B at b and exit angle alpha, from the geometry alone
/// (DESIGN.md: wheel centre C at r from the axis towards B, U = C + r (cos a, sin a)).
Eigen::Vector3d exitPoint(const cdpr_printer::core::Geometry& g, int i, const Eigen::Vector3d& b,
                          double alpha)
{
  const Eigen::Vector3d& a = g.cables[i].pulley_axis_point;
  Eigen::Vector3d e_rho(b.x() - a.x(), b.y() - a.y(), 0.0);
  e_rho.normalize();
  const double r = g.pulley_radius_m;
  return a + r * e_rho + r * std::cos(alpha) * e_rho +
         r * std::sin(alpha) * Eigen::Vector3d::UnitZ();
}

/// Net force on B from the reported cable forces, independently of the solver's residual,
/// and each cable's pay-out split; returns the number of taut cables.
int checkForces(const Plant& plant, RunStats& stats)
{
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
  return taut;
}

/// Each chain starts at B and ends on its pulley's exit point, rebuilt from the geometry
/// and the exit angle the chain's own end force gives; it never carries compression and
/// is no longer than its unstrained length stretched by its largest tension. Returns the
/// free spans.
CableArray checkChains(const Plant& plant, const Eigen::Vector3d& b, RunStats& stats)
{
  const auto& geometry = cdpr_printer::test::referenceGeometry();
  const double ea = geometry.cable.axial_stiffness_n;
  CableArray l0{};
  for (int i = 0; i < 4; ++i)
  {
    const auto& chain = plant.chain(i);
    l0[i] = plant.freeLength(i);
    const Eigen::Vector2d f = chain.forcePlane();
    const double alpha =
        std::atan2(f.x(), geometry.cable.weight_per_length_n_per_m * l0[i] - f.y());
    const Eigen::Vector3d u = exitPoint(geometry, i, b, alpha);
    stats.max_chain_closure_m = std::max(
        {stats.max_chain_closure_m, (chain.node(0) - b).norm(),
         (chain.node(chain.segments()) - u).norm()});
    for (int n = 0; n <= chain.segments(); ++n)
    {
      stats.min_tension_n = std::min(
          stats.min_tension_n, chain.pointAt(l0[i] * n / chain.segments()).tension_n);
    }
    const double t_max = std::max(chain.tensionAtB(), chain.tensionAtU());
    stats.max_stretch_excess = std::max(
        {stats.max_stretch_excess, l0[i] - chain.stretchedLength(),
         chain.stretchedLength() - l0[i] * (1.0 + t_max / ea)});
  }
  return l0;
}

/// FK warm-started along the run: from the previous step's state once it has one.
struct TrackedFk
{
  bool have = false;
  cdpr_printer::core::RobotState state;
};

/// The controller's model of the same cables. Certified FK of the plant's free spans,
/// started from the plant's state, finds the plant's B (the plant's equilibrium is a root
/// of the core's equations, to the chains' discretisation), the same slack cable when
/// exactly one is slack, and the plant's pay-outs (up to the wrap's stretch, which the
/// core neglects: < 0.1 mm).
void checkCoreFk(const Plant& plant, const cdpr_printer::core::KinematicsModel& model,
                 const CableArray& l0, int taut, TrackedFk& tracker, RunStats& stats)
{
  const Eigen::Vector3d& b = plant.position();
  cdpr_printer::core::RobotState plant_state;
  plant_state.b_m = b;
  for (int i = 0; i < 4; ++i)
  {
    plant_state.fx_n[i] = plant.cable(i).force_plane.x();
    plant_state.fz_n[i] = plant.cable(i).force_plane.y();
  }
  const cdpr_printer::core::FkResult fk =
      cdpr_printer::core::solveFk(model, l0, plant.loadMass(), plant_state);
  // The 10 ms chain instead warm-starts from its own previous state: with two cables nearly
  // slack across a diagonal the equations have two roots ~0.1 mm apart for a few steps
  // (they merge at a fold), and it may follow the other one for a while.
  const cdpr_printer::core::FkResult tracked =
      tracker.have ? cdpr_printer::core::solveFk(model, l0, plant.loadMass(), tracker.state)
                   : cdpr_printer::core::solveFkFromPose(model, l0, plant.loadMass(), b);
  tracker.have = tracked.ok();
  if (tracked.ok())
  {
    tracker.state = tracked.state;
    const double d = (tracked.state.b_m - b).norm();
    stats.max_tracked_fk_difference_m = std::max(stats.max_tracked_fk_difference_m, d);
    stats.other_root_steps += d > kSameRoot_m ? 1 : 0;
  }
  else
  {
    ++stats.core_fk_failures;
  }
  if (!fk.ok())
  {
    ++stats.core_fk_failures;
  }
  else if ((fk.state.b_m - b).norm() > kSameRoot_m)
  {
    // Right at a fold the core's root near the plant's state may not exist yet (the two
    // models' folds differ by the chains' discretisation): Newton lands on the other one.
    ++stats.fold_steps;
  }
  else
  {
    stats.max_core_fk_difference_m =
        std::max(stats.max_core_fk_difference_m, (fk.state.b_m - b).norm());
    if (taut == 3)
    {
      ++stats.single_slack_steps;
      stats.slack_disagreements += plant.slack(fk.slack_cable) ? 0 : 1;
    }
    for (int i = 0; i < 4; ++i)
    {
      const auto c =
          cdpr_printer::core::cableStateFromForces(model, i, fk.state.fx_n[i],
                                                   fk.state.fz_n[i], l0[i]);
      stats.max_core_payout_difference_m =
          std::max(stats.max_core_payout_difference_m, std::abs(c.payout_m - plant.payout(i)));
    }
  }
}

/// A cold solve (no warm start, straight-cable exit angles, 1.2 cm away) at the same
/// pay-outs finds the same B: the warm-started history did not drift to another state.
void checkColdSolve(const Plant& plant, cdpr_printer::sim::EquilibriumSolver& fresh,
                    RunStats& stats)
{
  const Eigen::Vector3d& b = plant.position();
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
  const auto& geometry = cdpr_printer::test::referenceGeometry();
  const cdpr_printer::core::KinematicsModel model =
      cdpr_printer::core::KinematicsModel::fromGeometry(geometry);
  TrackedFk tracker;
  Eigen::Vector3d previous_b = plant.position();
  const int steps = static_cast<int>(std::lround(duration_s / dt));
  for (int k = 1; k <= steps; ++k)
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
      motors[i] += speed * dt;
    }
    const auto status = plant.step(dt, motors, 0.3);
    ++stats.steps;
    if (!status.ok)
    {
      ++stats.failed;
      ADD_FAILURE() << "t = " << t << " s: " << status.message;
      continue;
    }
    stats.recovered += status.substeps > 0 ? 1 : 0;
    const int taut = checkForces(plant, stats);
    if (plant.slackestCable() != slackest)
    {
      slackest = plant.slackestCable();
      ++stats.slack_changes;
    }
    const Eigen::Vector3d& b = plant.position();
    stats.max_b_speed_m_s = std::max(stats.max_b_speed_m_s, (b - previous_b).norm() / dt);
    previous_b = b;

    const CableArray l0 = checkChains(plant, b, stats);
    checkCoreFk(plant, model, l0, taut, tracker, stats);
    stats.left_workspace = stats.left_workspace || !ws.contains(b);
    if (k % 500 == 0)
    {
      checkColdSolve(plant, fresh, stats);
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
  // Chains close on B, and on U to the pulley iteration's tolerance (1e-7 m).
  EXPECT_LT(s.max_chain_closure_m, 2e-7);
  EXPECT_GE(s.min_tension_n, 0.0);
  EXPECT_LT(s.max_stretch_excess, 1e-12);
  EXPECT_EQ(s.core_fk_failures, 0);
  EXPECT_LT(s.max_core_fk_difference_m, kSameRoot_m);
  EXPECT_EQ(s.slack_disagreements, 0);
  EXPECT_LT(s.max_core_payout_difference_m, 1e-4);
  // FK is on the plant's root but for a few steps near folds (from the plant's state:
  // 2 steps of 6000 with this seed; warm-started from its own: 6).
  EXPECT_LE(s.fold_steps, s.steps / 1000);
  EXPECT_LE(s.other_root_steps, s.steps / 200);
  EXPECT_LT(s.max_tracked_fk_difference_m, 1e-3);
  std::printf(
      "%d steps: %d slack changes, %d four-taut, net force %.2g N, closure %.2g m, min tension "
      "%.3g N, core FK %.3g m (another root at %d fold steps), core pay-out %.3g m; "
      "warm-started FK on another root in %d steps (up to %.3g m); B speed %.3g m/s\n",
      s.steps, s.slack_changes, s.four_taut_steps, s.max_net_force_n, s.max_chain_closure_m,
      s.min_tension_n, s.max_core_fk_difference_m, s.fold_steps, s.max_core_payout_difference_m,
      s.other_root_steps, s.max_tracked_fk_difference_m, s.max_b_speed_m_s);
}
}  // namespace

// 60 s at 100 Hz, up to 1500 rpm, B at up to ~5 cm/s, +-2.5 cm pay-out perturbations. This
// seed's run crosses 17 slack-cable changes and ~1400 steps with four taut cables (before the
// exact pay-out split, 47 of its steps failed: "pulley exit points did not settle").
TEST(SimPlantStress, SixtySecondsOfRandomWinchMotion)
{
  const RunStats s = run(Scenario(2, 1.0, 0.025), 60.0, 1500.0);
  expectHealthy(s);
  // The scenario really exercises the hard cases (counted on the plant's tensions).
  EXPECT_GE(s.slack_changes, 8);
  EXPECT_GE(s.four_taut_steps, 300);
  EXPECT_GE(s.single_slack_steps, 1000);
}

// Faster: B three times faster and larger perturbations, motors up to their 4000 rpm limit.
TEST(SimPlantStress, FastMotionAtTheMotorLimit)
{
  const RunStats s = run(Scenario(11, 3.0, 0.03), 15.0, 4000.0);
  expectHealthy(s);
  EXPECT_GE(s.slack_changes, 2);
  // Faster than the other run: B above 5 cm/s (the plant's motion, not the commands).
  EXPECT_GT(s.max_b_speed_m_s, 0.05);
}
