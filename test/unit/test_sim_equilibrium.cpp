// Chain-model equilibrium of the plant against the shared reference vectors (computed by an
// independent Irvine elastic-catenary solver), convergence with the number of segments, and
// slack cables of 1 cm to 1 m.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/equilibrium.h"
#include "cdpr_printer/sim/plant_config.h"

#include <gtest/gtest.h>

#include "test_support.h"
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

using cdpr_printer::sim::CableArray;
using cdpr_printer::sim::CableChain;
using cdpr_printer::sim::ChainConfig;
using cdpr_printer::sim::EquilibriumSolver;

namespace
{
std::vector<nlohmann::json> vectors(const std::string& op)
{
  std::ifstream in(std::string(CDPR_REFERENCE_DIR) + "/kinematics_vectors.jsonl");
  EXPECT_TRUE(in.good());
  std::vector<nlohmann::json> out;
  std::string line;
  while (std::getline(in, line))
  {
    if (line.empty())
    {
      continue;
    }
    nlohmann::json j = nlohmann::json::parse(line);
    if (j["request"]["op"] == op)
    {
      out.push_back(j);
    }
  }
  return out;
}

CableArray toArray(const nlohmann::json& a)
{
  CableArray out{};
  for (int i = 0; i < 4; ++i)
  {
    out[i] = a.at(i).get<double>();
  }
  return out;
}

Eigen::Vector3d toVector(const nlohmann::json& a)
{
  return Eigen::Vector3d(a.at(0).get<double>(), a.at(1).get<double>(), a.at(2).get<double>());
}

ChainConfig chainConfig(int segments)
{
  ChainConfig c;
  c.segments = segments;
  return c;
}
}  // namespace

// One chain between two fixed points against the reference two-point catenary problems.
// The midpoint-lumped chain converges as 1/N^2; with 40 segments the force error is below
// 1e-3 of the tension for taut spans and ~2e-3 for the most sagging one (0.04 N, the chord
// 4 % shorter than the cable): 5e-3 bounds the discretisation, not the solver (1e-11 m).
TEST(SimCableChain, MatchesReferenceCatenarySpans)
{
  const auto cases = vectors("cable");
  ASSERT_GE(cases.size(), 5u);
  for (const auto& c : cases)
  {
    const auto& rq = c["request"];
    const double x = rq["span"][0], z = rq["span"][1];
    CableChain chain(rq["EA"].get<double>(), rq["w"].get<double>(), 40);
    // Near end U at the origin, far end B at (x, 0, z).
    ASSERT_TRUE(chain.solve(Eigen::Vector3d::Zero(), Eigen::Vector3d(x, 0.0, z),
                            rq["L0"].get<double>(), Eigen::Vector3d::UnitX()));
    const double fx = c["expect"]["Fx"], fz = c["expect"]["Fz"];
    const double scale = std::hypot(fx, fz);
    EXPECT_NEAR(chain.forcePlane().x(), fx, 5e-3 * scale + 1e-6) << c.dump();
    EXPECT_NEAR(chain.forcePlane().y(), fz, 5e-3 * scale + 1e-6) << c.dump();
    // The chain closes on U and never compresses: stretched length >= unstrained length.
    EXPECT_LT((chain.node(40) - Eigen::Vector3d::Zero()).norm(), 1e-9);
    EXPECT_GE(chain.stretchedLength(), rq["L0"].get<double>());
  }
}

// FK reference vectors: four free spans (one cable slack by 0..30 cm) and a load.
// Requirement: pose within 1 mm of the Irvine solution (observed ~1e-6 m at 20 segments).
TEST(SimEquilibrium, MatchesReferenceForwardKinematics)
{
  const auto cases = vectors("fk");
  ASSERT_GE(cases.size(), 5u);
  EquilibriumSolver solver(cdpr_printer::test::referenceGeometry(), chainConfig(20));
  for (const auto& c : cases)
  {
    const auto& rq = c["request"];
    solver.resetWarmStart();
    const auto r =
        solver.solveFreeSpans(toArray(rq["L0"]), rq["mass"].get<double>(), toVector(rq["guess"]));
    ASSERT_TRUE(r.ok()) << r.message << " " << c.dump();
    const Eigen::Vector3d expected = toVector(c["expect"]["pose"]);
    EXPECT_LT((r.pose - expected).norm(), 1e-3) << c.dump();
    // Taut cables carry ~100-370 N: forces agree to 0.1 % (sag discretisation of the chain).
    for (int i = 0; i < 4; ++i)
    {
      const double fx = c["expect"]["Fx"][i], fz = c["expect"]["Fz"][i];
      const double t = std::hypot(fx, fz);
      EXPECT_NEAR(solver.cable(i).force_plane.x(), fx, 2e-3 * t + 0.02) << i << c.dump();
      EXPECT_NEAR(solver.cable(i).force_plane.y(), fz, 2e-3 * t + 0.02) << i << c.dump();
      // Slack flag: the reference's slack cable carries < 3 N, the others > 10 N.
      EXPECT_EQ(solver.cable(i).slack, t < 10.0) << i << c.dump();
    }
    // Force balance at B: sum of the cable forces carries the load.
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int i = 0; i < 4; ++i)
    {
      sum += solver.cable(i).force_world;
    }
    EXPECT_NEAR(
        sum.z(),
        -rq["mass"].get<double>() * cdpr_printer::test::referenceGeometry().gravity_m_per_s2, 1e-3);
    EXPECT_NEAR(sum.x(), 0.0, 1e-3);
    EXPECT_NEAR(sum.y(), 0.0, 1e-3);
  }
}

// Discretisation error of the slack cable's force decreases ~4x per doubling of N (midpoint
// lumping is second order); the pose error stays far below 1 mm for every N.
TEST(SimEquilibrium, ConvergesWithNumberOfSegments)
{
  const auto cases = vectors("fk");
  ASSERT_FALSE(cases.empty());
  // The case with the most sagging slack cable (lowest tension) shows the effect best.
  const nlohmann::json* pick = nullptr;
  double lowest = 1e9;
  int slack_index = -1;
  for (const auto& c : cases)
  {
    for (int i = 0; i < 4; ++i)
    {
      const double t =
          std::hypot(c["expect"]["Fx"][i].get<double>(), c["expect"]["Fz"][i].get<double>());
      if (t < lowest && t > 0.05)
      {
        lowest = t;
        pick = &c;
        slack_index = i;
      }
    }
  }
  ASSERT_NE(pick, nullptr);
  const auto& rq = (*pick)["request"];
  const Eigen::Vector2d f_ref((*pick)["expect"]["Fx"][slack_index].get<double>(),
                              (*pick)["expect"]["Fz"][slack_index].get<double>());
  const int counts[] = {10, 20, 40};
  double force_error[3], pose_error[3];
  for (int k = 0; k < 3; ++k)
  {
    EquilibriumSolver solver(cdpr_printer::test::referenceGeometry(), chainConfig(counts[k]));
    const auto r =
        solver.solveFreeSpans(toArray(rq["L0"]), rq["mass"].get<double>(), toVector(rq["guess"]));
    ASSERT_TRUE(r.ok()) << r.message;
    force_error[k] = (solver.cable(slack_index).force_plane - f_ref).norm();
    pose_error[k] = (r.pose - toVector((*pick)["expect"]["pose"])).norm();
    EXPECT_LT(pose_error[k], 1e-3);
  }
  // Second order: ratio 4 in theory; 3 leaves room for the solver tolerances.
  EXPECT_GT(force_error[0] / force_error[1], 3.0) << force_error[0] << " " << force_error[1];
  EXPECT_GT(force_error[1] / force_error[2], 3.0) << force_error[1] << " " << force_error[2];
  EXPECT_LE(pose_error[2], pose_error[0] + 1e-8);
}

// Free spans and pay-outs are two views of the same state: solving from the pay-outs of a
// free-span solution gives back the same pose and free spans.
TEST(SimEquilibrium, PayoutModeIsConsistentWithFreeSpanMode)
{
  const auto cases = vectors("fk");
  ASSERT_FALSE(cases.empty());
  const auto& rq = cases[0]["request"];
  EquilibriumSolver a(cdpr_printer::test::referenceGeometry(), chainConfig(20));
  const auto ra =
      a.solveFreeSpans(toArray(rq["L0"]), rq["mass"].get<double>(), toVector(rq["guess"]));
  ASSERT_TRUE(ra.ok());
  CableArray payout{};
  for (int i = 0; i < 4; ++i)
  {
    payout[i] = a.cable(i).payout_m;
    // Pay-out = free span + wrap + vertical run (3.8 m): hand check of the wrap bound.
    const double rest = payout[i] - a.cable(i).free_length_m;
    EXPECT_GT(rest, 3.8 * (1 - 1e-3));
    EXPECT_LT(rest, 3.8 + M_PI * cdpr_printer::test::referenceGeometry().pulley_radius_m);
  }
  EquilibriumSolver b(cdpr_printer::test::referenceGeometry(), chainConfig(20));
  const auto rb = b.solvePayouts(payout, rq["mass"].get<double>(), toVector(rq["guess"]));
  ASSERT_TRUE(rb.ok()) << rb.message;
  // Both stop when U and L0 settle to pulley_tolerance_m (1e-7 m): agreement to 1e-6 m.
  EXPECT_LT((ra.pose - rb.pose).norm(), 1e-6);
  for (int i = 0; i < 4; ++i)
  {
    EXPECT_NEAR(a.cable(i).free_length_m, b.cable(i).free_length_m, 1e-6);
  }
}

// Slack cables of 1 cm, 30 cm and 1 m of extra length: the equilibrium converges, the cable
// is flagged slack, its tension falls with the slackness, the pose tends to that of the taut
// triplet alone, and the chain hangs below the chord.
TEST(SimEquilibrium, HandlesSlackCablesOfAnySlackness)
{
  const auto cases = vectors("fk");
  ASSERT_FALSE(cases.empty());
  const auto& c = cases[0];
  const auto& rq = c["request"];
  int slack = 0;
  for (int i = 1; i < 4; ++i)
  {
    if (std::hypot(c["expect"]["Fx"][i].get<double>(), c["expect"]["Fz"][i].get<double>()) <
        std::hypot(c["expect"]["Fx"][slack].get<double>(), c["expect"]["Fz"][slack].get<double>()))
    {
      slack = i;
    }
  }
  const double mass = rq["mass"];
  const CableArray base = toArray(rq["L0"]);
  EquilibriumSolver solver(cdpr_printer::test::referenceGeometry(), chainConfig(20));
  // Reference: the slack cable made 5 m longer carries only a few N of its own weight.
  CableArray very_long = base;
  very_long[slack] += 5.0;
  const auto far = solver.solveFreeSpans(very_long, mass, toVector(rq["guess"]));
  ASSERT_TRUE(far.ok()) << far.message;

  double previous_tension = 1e9;
  for (double extra : {0.01, 0.30, 1.0})
  {
    CableArray l0 = base;
    l0[slack] += extra;
    solver.resetWarmStart();
    const auto r = solver.solveFreeSpans(l0, mass, toVector(rq["guess"]));
    ASSERT_TRUE(r.ok()) << extra << " " << r.message;
    EXPECT_LT(r.residual_force_n, 1e-3);
    for (int i = 0; i < 4; ++i)
    {
      EXPECT_EQ(solver.cable(i).slack, i == slack) << extra << " cable " << i;
    }
    const double t = solver.cable(slack).tension_at_b_n;
    EXPECT_LT(t, previous_tension);
    previous_tension = t;
    // A slack cable pulls with at most its weight order: B moves < 1 mm vs the 5 m-slack case
    // (taut-triplet stiffness ~1e5 N/m, force difference ~1 N).
    EXPECT_LT((r.pose - far.pose).norm(), 1e-3) << extra;
    // Sag: the middle node is below the chord U-B by more for more slack (1 cm on ~5 m of
    // span already gives ~14 cm of sag for an inextensible cable: sqrt(3 L dL / 8)).
    const auto& chain = solver.chain(slack);
    const Eigen::Vector3d mid = chain.node(10);
    const Eigen::Vector3d chord_mid = 0.5 * (chain.node(0) + chain.node(20));
    const double expected_sag = std::sqrt(3.0 * l0[slack] * extra / 8.0);
    EXPECT_GT(chord_mid.z() - mid.z(), 0.5 * expected_sag) << extra;
    EXPECT_LT((chain.node(20) - solver.cable(slack).exit_point).norm(), 1e-8);
  }
}

// Point on the cable at the accelerometer: position on the chain, tangent along the force.
TEST(SimEquilibrium, CablePointAtSensorDistance)
{
  const auto cases = vectors("fk");
  const auto& rq = cases[1]["request"];
  EquilibriumSolver solver(cdpr_printer::test::referenceGeometry(), chainConfig(20));
  ASSERT_TRUE(
      solver.solveFreeSpans(toArray(rq["L0"]), rq["mass"].get<double>(), toVector(rq["guess"]))
          .ok());
  const double w = cdpr_printer::test::referenceGeometry().cable.weight_per_length_n_per_m;
  for (int i = 0; i < 4; ++i)
  {
    const auto& chain = solver.chain(i);
    const auto p0 = chain.pointAt(0.0);
    EXPECT_LT((p0.position - solver.pose()).norm(), 1e-12);
    const auto pl = chain.pointAt(chain.freeLength());
    EXPECT_LT((pl.position - solver.cable(i).exit_point).norm(), 1e-8);
    // gamma at the sensor (DESIGN.md): atan2(-(Fz - w d), Fx) with d = 0.20 m.
    const double d = 0.20;
    const auto ps = chain.pointAt(d);
    const Eigen::Vector2d f = solver.cable(i).force_plane;
    const double gamma_expected = std::atan2(-(f.y() - w * d), f.x());
    const Eigen::Vector3d t = ps.tangent;
    // Tangent points towards the pulley: horizontal part against the plane direction.
    const double gamma = std::atan2(t.z(), -t.dot(chain.planeDirection()));
    EXPECT_NEAR(gamma, gamma_expected, 1e-12);
    EXPECT_NEAR(t.norm(), 1.0, 1e-12);
    // The sensor is ~0.2 m from B along the cable.
    EXPECT_NEAR((ps.position - p0.position).norm(), d, 2e-3);
  }
}

TEST(SimEquilibrium, RejectsBadInput)
{
  EquilibriumSolver solver(cdpr_printer::test::referenceGeometry(), chainConfig(20));
  CableArray l0{5.0, 5.0, 5.0, std::nan("")};
  const auto r = solver.solveFreeSpans(l0, 30.0, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(r.status, cdpr_printer::sim::EquilibriumStatus::kInvalidInput);
  CableArray neg{5.0, -1.0, 5.0, 5.0};
  EXPECT_EQ(solver.solveFreeSpans(neg, 30.0, Eigen::Vector3d(0, 0, 1)).status,
            cdpr_printer::sim::EquilibriumStatus::kInvalidInput);
  CableArray ok{5.0, 5.0, 5.0, 5.0};
  EXPECT_EQ(solver.solveFreeSpans(ok, std::nan(""), Eigen::Vector3d(0, 0, 1)).status,
            cdpr_printer::sim::EquilibriumStatus::kInvalidInput);
}

// dE/dL0 and d2E/dL0^2 of a chain (what the pay-out split relies on) against central
// differences of its own minimum energy, for a taut (400 N), a slightly slack (2 cm) and a
// very slack (1 m) span. Steps: 1e-6 m (taut: E'' h^2 ~ 1e-7 J, far above the ~1e-13 J energy
// noise) and 1e-5 m (slack). The continuum limit of dE/dL0 is -T_U - T_U^2 / 2 EA + w z_U.
TEST(SimCableChain, LengthDerivativesMatchFiniteDifferences)
{
  const double ea = cdpr_printer::test::referenceGeometry().cable.axial_stiffness_n;
  const double w = cdpr_printer::test::referenceGeometry().cable.weight_per_length_n_per_m;
  const Eigen::Vector3d u(2.4, 2.9, 4.2);
  const Eigen::Vector3d b(0.3, 0.5, 1.0);
  const double chord = (u - b).norm();
  const double reference = 0.7;
  for (double l0 : {chord * (1.0 - 400.0 / ea), chord + 0.02, chord + 1.0})
  {
    CableChain chain(ea, w, 20);
    auto energy = [&](double l)
    {
      EXPECT_TRUE(chain.solve(u, b, l, Eigen::Vector3d::UnitX(), reference));
      return chain.energy();
    };
    auto first = [&](double l)
    {
      energy(l);
      double d1 = 0.0, d2 = 0.0;
      chain.lengthDerivatives(&d1, &d2);
      return d1;
    };
    const double h = l0 < chord ? 1e-6 : 1e-5;
    const double fd1 = (energy(l0 + h) - energy(l0 - h)) / (2.0 * h);
    const double fd2 = (first(l0 + h) - first(l0 - h)) / (2.0 * h);
    energy(l0);
    double d1 = 0.0, d2 = 0.0;
    chain.lengthDerivatives(&d1, &d2);
    const double t = chain.tensionAtU();
    EXPECT_NEAR(d1, fd1, 1e-6 * (1.0 + std::abs(d1))) << l0;
    EXPECT_NEAR(d2, fd2, 1e-4 * std::abs(d2) + 1e-6) << l0;
    // Discretisation: the potential of the lumped chain is within w l of the continuum one.
    EXPECT_NEAR(d1, -t - 0.5 * t * t / ea + w * (u.z() - reference), w * l0 / 20.0) << l0;
    if (l0 < chord)
    {
      // Taut: d2E/dL0^2 = (EA / L)(chord / L)^2 ~ EA / L.
      EXPECT_NEAR(d2, ea / l0, 1e-2 * ea / l0);
    }
  }
}

// Pay-out mode with four taut cables (the statically indeterminate hand-over, where the old
// outer split iteration failed): one solve gives back the pay-outs exactly, the pulley side
// equals the hand formula wrap / (1 + T/EA) + run / (1 + (T - w run / 2) / EA) (tension
// continuous over the pulley, the run carrying its weight), and the net force is ~1e-6 N.
TEST(SimEquilibrium, PayoutSplitWithFourTautCables)
{
  const auto& g = cdpr_printer::test::referenceGeometry();
  EquilibriumSolver solver(g, chainConfig(20));
  // Free spans of a pose, all four shortened by 1 mm from their straight chords: all taut.
  const Eigen::Vector3d pose(0.03, 0.3, 0.98);
  CableArray l0{};
  for (int i = 0; i < 4; ++i)
  {
    const Eigen::Vector3d d = pose - g.cables[i].pulley_axis_point;
    const double alpha = std::atan2(std::hypot(d.x(), d.y()), -d.z());
    l0[i] = (pose - solver.exitPoint(i, pose, alpha, nullptr)).norm() - 1e-3;
  }
  const auto rf = solver.solveFreeSpans(l0, 60.0, pose);
  ASSERT_TRUE(rf.ok()) << rf.message;
  CableArray payout{};
  for (int i = 0; i < 4; ++i)
  {
    ASSERT_FALSE(solver.cable(i).slack) << i;
    payout[i] = solver.cable(i).payout_m;
  }
  EquilibriumSolver other(g, chainConfig(20));
  const auto rp = other.solvePayouts(payout, 60.0, rf.pose + Eigen::Vector3d(0.01, 0.01, -0.01));
  ASSERT_TRUE(rp.ok()) << rp.message;
  EXPECT_LT(rp.residual_force_n, 1e-5);
  EXPECT_LT((rp.pose - rf.pose).norm(), 1e-6);
  const double ea = g.cable.axial_stiffness_n;
  const double w = g.cable.weight_per_length_n_per_m;
  const double r = g.pulley_radius_m;
  for (int i = 0; i < 4; ++i)
  {
    const auto& c = other.cable(i);
    EXPECT_NEAR(c.payout_m, payout[i], 1e-9) << i;
    const double run = (g.cables[i].pulley_axis_point - g.cables[i].winch_point).norm();
    const double t = c.tension_at_u_n;
    const double hand =
        r * (M_PI - c.exit_angle_rad) / (1.0 + t / ea) + run / (1.0 + (t - 0.5 * w * run) / ea);
    // Differences: the wrap's weight (w r ~ 2.5 mN) and the lumped chain's potential (w l ~
    // 16 mN) on ~4 m at EA = 7e5 N: < 1e-7 m.
    EXPECT_NEAR(c.payout_m - c.free_length_m, hand, 1e-7) << i;
    // The model's run starts at A, r sin(alpha) below U: w r / EA more stretch-free on 3.8 m
    // (1.4e-8 m at most).
    EXPECT_NEAR(other.nonFreeLength(i, c.exit_angle_rad, t), hand, 2e-8) << i;
  }
}

// The chain's warm start (the last force moved to first order to the new ends and length)
// changes where Newton starts, never where it ends: along a path that takes one span from
// taut to 30 cm slack and back, a warm chain agrees with a cold one at every point, force,
// energy and length derivatives included.
TEST(SimCableChain, WarmStartGivesTheColdSolution)
{
  const double ea = cdpr_printer::test::referenceGeometry().cable.axial_stiffness_n;
  const double w = cdpr_printer::test::referenceGeometry().cable.weight_per_length_n_per_m;
  const Eigen::Vector3d u(2.4, 2.9, 4.2);
  const Eigen::Vector3d b0(0.3, 0.5, 1.0);
  const double chord = (u - b0).norm();
  CableChain warm(ea, w, 20);
  for (int k = 0; k <= 60; ++k)
  {
    const double phase = 2.0 * M_PI * k / 60.0;
    const Eigen::Vector3d b = b0 + 0.02 * Eigen::Vector3d(std::sin(phase), std::cos(phase), 0.0);
    // From 1 mm short of the chord to 30 cm longer and back.
    const double l0 = chord - 1e-3 + 0.15 * (1.0 - std::cos(phase));
    ASSERT_TRUE(warm.solve(u, b, l0, Eigen::Vector3d::UnitX(), 0.7)) << k;
    CableChain cold(ea, w, 20);
    ASSERT_TRUE(cold.solve(u, b, l0, Eigen::Vector3d::UnitX(), 0.7)) << k;
    const double t = cold.tensionAtB();
    EXPECT_NEAR(warm.forcePlane().x(), cold.forcePlane().x(), 1e-9 * (1.0 + t)) << k;
    EXPECT_NEAR(warm.forcePlane().y(), cold.forcePlane().y(), 1e-9 * (1.0 + t)) << k;
    EXPECT_NEAR(warm.energy(), cold.energy(), 1e-9 * (1.0 + std::abs(cold.energy()))) << k;
    double d1w = 0.0, d2w = 0.0, d1c = 0.0, d2c = 0.0;
    warm.lengthDerivatives(&d1w, &d2w);
    cold.lengthDerivatives(&d1c, &d2c);
    EXPECT_NEAR(d1w, d1c, 1e-9 * (1.0 + std::abs(d1c))) << k;
    EXPECT_NEAR(d2w, d2c, 1e-6 * (1.0 + std::abs(d2c))) << k;
    EXPECT_LT(warm.residual(), 1e-10) << k;
    EXPECT_LT((warm.node(20) - u).norm(), 1e-9) << k;
    EXPECT_LT((warm.node(0) - b).norm(), 1e-15) << k;
  }
}

// Successive pay-out solves of a moving plant start with Newton steps on the stiffness of the
// last solution instead of a minimisation; the answer is the one a solver without any warm
// start finds, also when a cable goes slack and taut again on the way and after a jump of
// 5 mm of pay-out (where the old stiffness no longer fits).
TEST(SimEquilibrium, WarmPayoutSolvesGiveTheColdSolution)
{
  const auto& g = cdpr_printer::test::referenceGeometry();
  EquilibriumSolver start(g, chainConfig(20));
  const Eigen::Vector3d pose(0.5, 0.3, 1.0);
  CableArray l0{};
  for (int i = 0; i < 4; ++i)
  {
    const Eigen::Vector3d d = pose - g.cables[i].pulley_axis_point;
    const double alpha = std::atan2(std::hypot(d.x(), d.y()), -d.z());
    l0[i] = (pose - start.exitPoint(i, pose, alpha, nullptr)).norm() - (i == 3 ? -2e-3 : 1e-3);
  }
  const double mass = 60.0;
  const auto r0 = start.solveFreeSpans(l0, mass, pose);
  ASSERT_TRUE(r0.ok()) << r0.message;
  CableArray p0{};
  for (int i = 0; i < 4; ++i)
  {
    p0[i] = start.cable(i).payout_m;
  }
  EquilibriumSolver warm(g, chainConfig(20));
  ASSERT_TRUE(warm.solvePayouts(p0, mass, r0.pose).ok());
  int slack_changes = 0;
  bool was_slack = warm.cable(3).slack;
  for (int k = 1; k <= 80; ++k)
  {
    // Cable 3 (~40 N) is paid out by up to 4 mm (slack) and in again, cable 1 the other way;
    // then it jumps to 5 mm paid in (taut).
    const double s = 2e-3 * (1.0 - std::cos(2.0 * M_PI * k / 40.0)) - (k >= 40 ? 5e-3 : 0.0);
    CableArray p = p0;
    p[3] += s;
    p[1] -= 0.5 * s;
    const auto rw = warm.solvePayouts(p, mass, warm.pose());
    ASSERT_TRUE(rw.ok()) << k << " " << rw.message;
    EquilibriumSolver cold(g, chainConfig(20));
    const auto rc = cold.solvePayouts(p, mass, r0.pose);
    ASSERT_TRUE(rc.ok()) << k << " " << rc.message;
    EXPECT_LT((rw.pose - rc.pose).norm(), 1e-9) << k;
    for (int i = 0; i < 4; ++i)
    {
      EXPECT_NEAR(warm.cable(i).tension_at_b_n, cold.cable(i).tension_at_b_n, 1e-4) << k;
      // The split follows U, which both settle to pulley_tolerance_m (1e-7 m): 1e-6 m as in
      // PayoutModeIsConsistentWithFreeSpanMode.
      EXPECT_NEAR(warm.cable(i).free_length_m, cold.cable(i).free_length_m, 1e-6) << k;
    }
    slack_changes += warm.cable(3).slack != was_slack ? 1 : 0;
    was_slack = warm.cable(3).slack;
  }
  // The path really crosses the slack threshold (both ways).
  EXPECT_GE(slack_changes, 2);
}
