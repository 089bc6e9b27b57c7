// The 11x11 FK Jacobian that Newton and the Kantorovich certificate rely on, against central
// finite differences of the residual alone; and the certificate's second-derivative bound K
// against second differences of the residual (neither uses the analytic Jacobian).
// States: four cables taut, a slack cable of 5 cm, one of 30 cm (deep sag), near the
// workspace edge; at the root and 1 cm / a few newtons away from it.
#include "cdpr_printer/core/certificate.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace cdpr_printer
{
namespace core
{
namespace
{
struct Case
{
  Eigen::Vector3d b;
  double slack_m;
};

struct Solved
{
  CableArray l0{};
  RobotState state;
};

const KinematicsModel& model()
{
  static const KinematicsModel m = KinematicsModel::fromGeometry(test::referenceGeometry());
  return m;
}

constexpr double kMass = 35.0;

Solved solve(const Case& c)
{
  Solved s;
  const IkResult ik = solveIk(model(), c.b, kMass);
  EXPECT_TRUE(ik.ok()) << ik.message;
  const TripletIkSolution& t = ik.solutions[0];
  int f = 0 + 1 + 2 + 3;
  for (int k = 0; k < 3; ++k)
  {
    s.l0[t.taut[k]] = t.cables[k].l0_m;
    f -= t.taut[k];
  }
  s.l0[f] = idealPulleyCable(cablePlane(model().axis_points[f], c.b), model().pulley_radius_m)
                .length_m +
            c.slack_m;
  const FkResult fk = solveFkFromPose(model(), s.l0, kMass, c.b);
  EXPECT_TRUE(fk.ok()) << fk.message;
  s.state = fk.state;
  return s;
}

std::vector<Case> cases()
{
  return {{Eigen::Vector3d(0.3, 0.4, 1.1), 0.0},
          {Eigen::Vector3d(-0.7, 1.2, 0.9), 0.05},
          {Eigen::Vector3d(0.9, -1.5, 1.4), 0.30},
          {Eigen::Vector3d(1.75, 2.1, 0.65), 0.02}};
}

FkVector residual(const CableArray& l0, const FkVector& x)
{
  FkVector f;
  EXPECT_TRUE(fkResidual(model(), l0, kMass, x, &f, nullptr));
  return f;
}

/// Step per unknown: 1e-6 m on B, 1e-6 of the cable's force (at least 1e-6 N) on forces.
FkVector steps(const FkVector& x)
{
  FkVector h;
  for (int j = 0; j < kFkSize; ++j)
  {
    h(j) = j < 3 ? 1e-6 : 1e-6 * std::max(1.0, std::abs(x(j)));
  }
  return h;
}

void expectJacobianMatchesDifferences(const CableArray& l0, const FkVector& x,
                                      const std::string& what)
{
  FkVector f0;
  FkMatrix j;
  ASSERT_TRUE(fkResidual(model(), l0, kMass, x, &f0, &j)) << what;
  const FkVector h = steps(x);
  FkMatrix fd;
  for (int k = 0; k < kFkSize; ++k)
  {
    FkVector xp = x, xm = x;
    xp(k) += h(k);
    xm(k) -= h(k);
    fd.col(k) = (residual(l0, xp) - residual(l0, xm)) / (2.0 * h(k));
  }
  // Per entry: the central difference's truncation (h^2 f''' / 6) and rounding
  // (eps |terms| / h) stay below 1e-6 of the row's largest derivative times the column's
  // step ratio; checked in scaled form so that metres and newtons compare.
  const FkScaling sc = fkScaling(kMass, model().gravity_m_per_s2, unpackFkState(x));
  const FkMatrix js = sc.row.asDiagonal() * j * sc.col.asDiagonal();
  const FkMatrix fds = sc.row.asDiagonal() * fd * sc.col.asDiagonal();
  int nonzero = 0;
  for (int r = 0; r < kFkSize; ++r)
  {
    const double row_scale = js.row(r).cwiseAbs().maxCoeff();
    ASSERT_GT(row_scale, 0.0) << what << " row " << r;
    for (int k = 0; k < kFkSize; ++k)
    {
      EXPECT_NEAR(js(r, k), fds(r, k), 1e-6 * row_scale + 1e-9)
          << what << " d F" << r << " / d x" << k << ": analytic " << j(r, k) << ", differences "
          << fd(r, k);
      nonzero += std::abs(js(r, k)) > 1e-12 ? 1 : 0;
    }
  }
  // Structure: each cable's horizontal closure row depends on Bx, By and its own (fx, fz),
  // its vertical row on Bz and (fx, fz); the horizontal equilibrium rows on the four fx and
  // Bx, By (the azimuths), the vertical one on the four fz: 4 (4 + 3) + 6 + 6 + 4 = 44.
  EXPECT_EQ(nonzero, 44) << what;
}
}  // namespace

TEST(FkJacobian, MatchesCentralDifferencesAtRoots)
{
  for (const Case& c : cases())
  {
    const Solved s = solve(c);
    expectJacobianMatchesDifferences(s.l0, packFkState(s.state),
                                     "root, slack " + std::to_string(c.slack_m));
  }
}

TEST(FkJacobian, MatchesCentralDifferencesAwayFromRoots)
{
  // Newton evaluates the Jacobian at its iterates, not only at the root.
  for (const Case& c : cases())
  {
    const Solved s = solve(c);
    FkVector x = packFkState(s.state);
    x.head<3>() += Eigen::Vector3d(0.01, -0.008, 0.006);
    for (int i = 0; i < kNumCables; ++i)
    {
      x(3 + 2 * i) *= 1.05;
      x(4 + 2 * i) -= 2.0;
    }
    expectJacobianMatchesDifferences(s.l0, x, "off root, slack " + std::to_string(c.slack_m));
  }
}

TEST(FkJacobian, CertificateSecondDerivativeBoundCoversSecondDifferences)
{
  // K >= max_i sum_jk |d2 G_i / dy_j dy_k| over the box. The second derivatives at the centre
  // from second differences of G alone (4-point formula, step h in scaled units); K over a
  // box of radius 2h must cover them, and is not absurdly loose.
  const double h = 1e-4;
  for (const Case& c : cases())
  {
    const Solved s = solve(c);
    const FkScaling sc = fkScaling(kMass, model().gravity_m_per_s2, s.state);
    const FkVector y0 = packFkState(s.state).cwiseQuotient(sc.col);
    auto g = [&](const FkVector& y) -> FkVector
    { return sc.row.cwiseProduct(residual(s.l0, y.cwiseProduct(sc.col))); };
    Eigen::Matrix<double, kFkSize, 1> sums = Eigen::Matrix<double, kFkSize, 1>::Zero();
    for (int j = 0; j < kFkSize; ++j)
    {
      for (int k = 0; k < kFkSize; ++k)
      {
        FkVector pp = y0, pm = y0, mp = y0, mm = y0;
        pp(j) += h;
        pp(k) += h;
        pm(j) += h;
        pm(k) -= h;
        mp(j) -= h;
        mp(k) += h;
        mm(j) -= h;
        mm(k) -= h;
        const FkVector d2 = (g(pp) - g(pm) - g(mp) + g(mm)) / (4.0 * h * h);
        sums += d2.cwiseAbs();
      }
    }
    const double fd_max = sums.maxCoeff();
    const double k_bound = fkLipschitzBound(model(), s.l0, kMass, s.state, 2.0 * h);
    ASSERT_TRUE(std::isfinite(k_bound)) << "slack " << c.slack_m;
    // Rounding of the differences: eps * |G terms| (~10) / h^2 ~ 1e-7 per entry.
    EXPECT_LE(fd_max, k_bound * (1.0 + 1e-6) + 1e-4) << "slack " << c.slack_m;
    EXPECT_GT(fd_max, 0.01 * k_bound) << "slack " << c.slack_m << ": K = " << k_bound
                                      << ", second differences " << fd_max;
  }
}

}  // namespace core
}  // namespace cdpr_printer
