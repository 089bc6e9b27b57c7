// Forward kinematics: IK -> FK round trips over the workspace with 0 to 30 cm of slack on the
// fourth cable checked against the FK's own equations (the same cases against the plant's
// independent model at 1e-6 m: test_sim_core_fk_vs_plant), a start from which Newton used to
// stall, warm starts, the inverse Jacobian and bad inputs.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cdpr_printer::core;

namespace
{
KinematicsModel model()
{
  return KinematicsModel::fromGeometry(loadGeometryFile(defaultGeometryPath()));
}

int missingCable(const Triplet& t)
{
  int m = 0;
  while (m == t[0] || m == t[1] || m == t[2])
  {
    ++m;
  }
  return m;
}

/// L0 of the triplet's IK at b, the fourth cable straight-ish: its two-point length at b with
/// a 1 N pull, plus `slack`.
bool lengthsFor(const KinematicsModel& m, const Eigen::Vector3d& b, double mass, int solution,
                double slack, CableArray* l0, Triplet* taut)
{
  const IkResult ik = solveIk(m, b, mass);
  if (!ik.ok() || solution >= ik.count)
  {
    return false;
  }
  const TripletIkSolution& s = ik.solutions[solution];
  *taut = s.taut;
  for (int k = 0; k < 3; ++k)
  {
    (*l0)[s.taut[k]] = s.cables[k].l0_m;
  }
  // Length of the fourth cable when it just reaches B (ideal tangent length): adding slack
  // to it gives a cable from taut-ish (slack 0: carries load) to 30 cm slack.
  const int f = missingCable(s.taut);
  const IdealPulleyCable ideal =
      idealPulleyCable(cablePlane(m.axis_points[f], b), m.pulley_radius_m);
  (*l0)[f] = ideal.length_m + slack;
  return true;
}

/// Check of an FK state from its definition: for each cable, exit point + catenary end = B
/// in the cable plane, and the 3D equilibrium of B. (Re-solving each cable from scratch is
/// not a valid check: a near-straight cable can have two closure roots at fixed L0.)
void checkState(const KinematicsModel& m, const CableArray& l0, double mass, const RobotState& s)
{
  Eigen::Vector3d force_on_b(0.0, 0.0, -mass * m.gravity_m_per_s2);
  for (int i = 0; i < kNumCables; ++i)
  {
    const CablePlane plane = cablePlane(m.axis_points[i], s.b_m);
    const double alpha =
        pulleyExitAngle(s.fx_n[i], s.fz_n[i], l0[i], m.cable.weight_per_length_n_per_m);
    const Eigen::Vector2d u = pulleyExitPoint(alpha, m.pulley_radius_m);
    const Eigen::Vector2d end = catenaryEnd(s.fx_n[i], s.fz_n[i], l0[i], m.cable);
    // Newton stops at ~1e-13 m (plus the quadratic-convergence early stop, ~1e-12 m).
    EXPECT_NEAR(u.x() + end.x(), plane.rho_m, 1e-10) << "cable " << i;
    EXPECT_NEAR(u.y() + end.y(), plane.height_m, 1e-10) << "cable " << i;
    EXPECT_GT(s.fx_n[i], 0.0);
    force_on_b -=
        Eigen::Vector3d(s.fx_n[i] * plane.cos_beta, s.fx_n[i] * plane.sin_beta, s.fz_n[i]);
  }
  EXPECT_LT(force_on_b.norm(), 1e-7);
}
}  // namespace

TEST(ForwardKinematics, RoundTripsOverTheWorkspaceWithSlack)
{
  const KinematicsModel m = model();
  const double mass = 35.0;
  int cases = 0;
  // 1 cm inside the workspace box: the slack cable may push B by a few mm.
  for (double x = -1.79; x <= 1.8; x += 0.895)
  {
    for (double y = -1.79; y <= 2.2; y += 0.995)
    {
      for (double z = 0.61; z <= 1.8; z += 0.59)
      {
        for (double slack : {0.0, 0.02, 0.1, 0.3})
        {
          const Eigen::Vector3d b(x, y, z);
          CableArray l0;
          Triplet taut;
          ASSERT_TRUE(lengthsFor(m, b, mass, 0, slack, &l0, &taut)) << b.transpose();
          // Guess 3 cm off in every axis (5.2 cm away).
          const Eigen::Vector3d guess = b + Eigen::Vector3d(0.03, -0.03, 0.03);
          const FkResult fk = solveFkFromPose(m, l0, mass, guess);
          ASSERT_TRUE(fk.ok()) << b.transpose() << " slack " << slack << ": " << fk.message;
          EXPECT_TRUE(fk.certificate.certified);
          EXPECT_LT(fk.certificate.radius_m, 1e-9);
          checkState(m, l0, mass, fk.state);
          if (slack >= 0.02)
          {
            // A slack cable carries a few N against ~170 N per taut cable: B moves by
            // millimetres at most (near a triangle edge the triplet is soft sideways).
            EXPECT_EQ(fk.slack_cable, missingCable(taut));
            EXPECT_LT((fk.state.b_m - b).norm(), 5e-3) << b.transpose() << " slack " << slack;
          }
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, 5 * 5 * 3 * 4);
}

TEST(ForwardKinematics, TwoNearlyUnloadedCablesFromACloseGuess)
{
  // B 2 cm from the diagonal of axes 0 and 2, cable 3 2 mm shorter than its straight length:
  // cables 1 and 3 carry 2-3 N each. From a guess 3 mm away, the first triplet's continuation
  // stalled on a fold (Newton "converged", the certificate refused it, eta ~ 7e6) and FK gave
  // up; the plant's equilibrium (64-segment chains) is the one root.
  const KinematicsModel m = model();
  const CableArray l0{{4.2279354194282686, 5.1372985573897099, 6.1441581452754299,
                       5.4062307884400473}};
  const Eigen::Vector3d plant_b(-0.8973149016834385, 1.1929586840707864, 0.6100152399326366);
  for (const Eigen::Vector3d& guess :
       {Eigen::Vector3d(-0.897, 1.193, 0.61), Eigen::Vector3d(-0.865, 1.165, 0.64)})
  {
    const FkResult fk = solveFkFromPose(m, l0, 35.0, guess);
    ASSERT_TRUE(fk.ok()) << guess.transpose() << ": " << fk.message;
    EXPECT_LT((fk.state.b_m - plant_b).norm(), 1e-6) << guess.transpose();
    checkState(m, l0, 35.0, fk.state);
    EXPECT_EQ(fk.slack_cable, 3);
  }
}

TEST(ForwardKinematics, WarmStartFromPreviousStateIsPlainNewton)
{
  const KinematicsModel m = model();
  const double mass = 35.0;
  CableArray l0;
  Triplet taut;
  ASSERT_TRUE(lengthsFor(m, Eigen::Vector3d(0.2, 0.4, 1.0), mass, 0, 0.05, &l0, &taut));
  const FkResult first = solveFkFromPose(m, l0, mass, Eigen::Vector3d(0.2, 0.4, 1.0));
  ASSERT_TRUE(first.ok());
  // 10 ms later at 3 cm/s: lengths change by ~0.3 mm.
  CableArray l0_next;
  ASSERT_TRUE(lengthsFor(m, Eigen::Vector3d(0.2003, 0.4, 1.0), mass, 0, 0.05, &l0_next, &taut));
  const FkResult next = solveFk(m, l0_next, mass, first.state);
  ASSERT_TRUE(next.ok()) << next.message;
  EXPECT_EQ(next.method, FkMethod::kNewton);
  EXPECT_LE(next.iterations, 4);
  checkState(m, l0_next, mass, next.state);
  // Same answer as a cold solve.
  const FkResult cold = solveFkFromPose(m, l0_next, mass, Eigen::Vector3d(0.23, 0.37, 1.02));
  ASSERT_TRUE(cold.ok());
  EXPECT_LT((cold.state.b_m - next.state.b_m).norm(), 1e-10);
}

TEST(ForwardKinematics, BadWarmStartFallsBack)
{
  const KinematicsModel m = model();
  const double mass = 35.0;
  CableArray l0;
  Triplet taut;
  ASSERT_TRUE(lengthsFor(m, Eigen::Vector3d(-0.5, 1.0, 1.2), mass, 1, 0.1, &l0, &taut));
  // Forces all wrong (a 50 N pull on every cable), pose 8 cm off: Newton still copes.
  RobotState guess;
  guess.b_m = Eigen::Vector3d(-0.45, 1.05, 1.15);
  for (int i = 0; i < kNumCables; ++i)
  {
    guess.fx_n[i] = 50.0;
    guess.fz_n[i] = -50.0;
  }
  const FkResult fk = solveFk(m, l0, mass, guess);
  ASSERT_TRUE(fk.ok()) << fk.message;
  checkState(m, l0, mass, fk.state);
  // An unusable warm start (fx <= 0) goes to the continuation from the guessed pose.
  guess.fx_n[2] = -1.0;
  const FkResult fallback = solveFk(m, l0, mass, guess);
  ASSERT_TRUE(fallback.ok()) << fallback.message;
  EXPECT_EQ(fallback.method, FkMethod::kTripletContinuation);
  EXPECT_LT((fallback.state.b_m - fk.state.b_m).norm(), 1e-10);
}

TEST(ForwardKinematics, InverseJacobianRowsAreCableTangents)
{
  const KinematicsModel m = model();
  const double mass = 35.0;
  const Eigen::Vector3d b(0.3, -0.2, 1.1);
  CableArray l0;
  Triplet taut;
  ASSERT_TRUE(lengthsFor(m, b, mass, 0, 0.05, &l0, &taut));
  const FkResult fk = solveFkFromPose(m, l0, mass, b);
  ASSERT_TRUE(fk.ok());
  const Eigen::Matrix<double, kNumCables, 3> jinv = inverseJacobian(m, fk.state);
  for (int i = 0; i < kNumCables; ++i)
  {
    EXPECT_NEAR(jinv.row(i).norm(), 1.0, 1e-14);
    // Away from the pulley: pointing down (taut cables) and away from the axis.
    const Eigen::Vector3d away = fk.state.b_m - m.axis_points[i];
    EXPECT_GT(jinv.row(i).head<2>().dot(away.head<2>()), 0.0);
  }
  // For the taut cables, pay-out rate ~ Jinv Bdot (free span + wrap: the classical tangent
  // result). Compared with finite differences of the IK pay-outs at the FK pose; they differ
  // by the change of stretch and sag with the tensions (L dT / EA ~ 1e-3).
  const Eigen::Matrix<double, kNumCables, 3> jinv_ik = [&]
  {
    RobotState at_b;
    at_b.b_m = b;
    const IkResult ik = solveIk(m, b, mass);
    at_b.fx_n.fill(1.0);
    at_b.fz_n.fill(-1.0);
    for (int k = 0; k < 3; ++k)
    {
      at_b.fx_n[ik.solutions[0].taut[k]] = ik.solutions[0].cables[k].fx_n;
      at_b.fz_n[ik.solutions[0].taut[k]] = ik.solutions[0].cables[k].fz_n;
    }
    return inverseJacobian(m, at_b);
  }();
  const double h = 1e-5;
  int checked = 0;
  for (int axis = 0; axis < 3; ++axis)
  {
    Eigen::Vector3d db = Eigen::Vector3d::Zero();
    db(axis) = h;
    const IkResult ip = solveIk(m, b + db, mass);
    const IkResult im = solveIk(m, b - db, mass);
    ASSERT_TRUE(ip.ok() && im.ok());
    for (int k = 0; k < 3; ++k)
    {
      ASSERT_EQ(ip.solutions[0].taut, taut);
      const int i = taut[k];
      // A nearly unloaded cable of the triplet is in the sag regime, where L0 changes far
      // faster than the tangent says: the tangent row is meaningful for loaded cables.
      if (ip.solutions[0].cables[k].tension_b_n < 20.0)
      {
        continue;
      }
      ++checked;
      const double rate =
          (ip.solutions[0].cables[k].payout_m - im.solutions[0].cables[k].payout_m) / (2 * h);
      EXPECT_NEAR(rate, jinv_ik(i, axis), 2e-3) << "cable " << i << " axis " << axis;
    }
  }
  EXPECT_GE(checked, 6);
}

TEST(ForwardKinematics, BadInputsGiveErrors)
{
  const KinematicsModel m = model();
  const CableArray good{{4.7, 4.7, 4.9, 5.0}};
  const Eigen::Vector3d guess(0.0, 0.3, 1.0);
  CableArray bad = good;
  bad[2] = NAN;
  EXPECT_EQ(solveFkFromPose(m, bad, 35.0, guess).status, KinematicsStatus::kInvalidInput);
  bad[2] = 0.0;
  EXPECT_EQ(solveFkFromPose(m, bad, 35.0, guess).status, KinematicsStatus::kInvalidInput);
  bad[2] = -1.0;
  EXPECT_EQ(solveFkFromPose(m, bad, 35.0, guess).status, KinematicsStatus::kInvalidInput);
  EXPECT_EQ(solveFkFromPose(m, good, 0.0, guess).status, KinematicsStatus::kInvalidInput);
  EXPECT_EQ(solveFkFromPose(m, good, 35.0, Eigen::Vector3d(NAN, 0.0, 1.0)).status,
            KinematicsStatus::kInvalidInput);
  RobotState s;
  s.b_m = guess;
  s.fx_n = {{NAN, 1.0, 1.0, 1.0}};
  s.fz_n = {{-1.0, -1.0, -1.0, -1.0}};
  const FkResult r = solveFk(m, good, 35.0, s);
  EXPECT_FALSE(r.ok());
  // Every cable 20 m: the drum would hang below the floor; not a usable pose.
  const FkResult impossible = solveFkFromPose(m, CableArray{{20.0, 20.0, 20.0, 20.0}}, 35.0, guess);
  EXPECT_FALSE(impossible.ok());
  EXPECT_FALSE(impossible.in_workspace);
  EXPECT_STRNE(impossible.message, "");
}
