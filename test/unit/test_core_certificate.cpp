// Kantorovich certificate: certifies real roots, refuses points that are not roots, its box
// contains the root, and its K really bounds the variation of the Jacobian.
#include "cdpr_printer/core/certificate.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace cdpr_printer::core;

namespace
{
struct Solved
{
  KinematicsModel model;
  CableArray l0;
  double mass = 35.0;
  RobotState state;
};

Solved solved(const Eigen::Vector3d& b, double slack)
{
  Solved s;
  s.model = KinematicsModel::fromGeometry(loadGeometryFile(defaultGeometryPath()));
  const IkResult ik = solveIk(s.model, b, s.mass);
  EXPECT_TRUE(ik.ok() && ik.count >= 1);
  const TripletIkSolution& t = ik.solutions[0];
  int f = 0;
  while (f == t.taut[0] || f == t.taut[1] || f == t.taut[2])
  {
    ++f;
  }
  for (int k = 0; k < 3; ++k)
  {
    s.l0[t.taut[k]] = t.cables[k].l0_m;
  }
  s.l0[f] =
      idealPulleyCable(cablePlane(s.model.axis_points[f], b), s.model.pulley_radius_m).length_m +
      slack;
  FkOptions options;
  options.certify = false;  // certified below, by the code under test
  const FkResult fk = solveFkFromPose(s.model, s.l0, s.mass, b, options);
  EXPECT_TRUE(fk.ok()) << fk.message;
  s.state = fk.state;
  return s;
}
}  // namespace

TEST(Certificate, CertifiesConvergedRoots)
{
  for (double slack : {0.0, 0.05, 0.3})
  {
    const Solved s = solved(Eigen::Vector3d(-0.7, 1.2, 0.9), slack);
    const KantorovichCertificate c = certifyFk(s.model, s.l0, s.mass, s.state);
    EXPECT_TRUE(c.certified) << c.message;
    EXPECT_LE(c.h, 0.5);
    EXPECT_GT(c.beta0, 0.0);
    EXPECT_GT(c.lipschitz, 0.0);
    // Newton converged to the rounding floor: the unique root is within a nanometre.
    EXPECT_LT(c.radius_m, 1e-9);
    EXPECT_GE(c.radius_m, c.eta);  // t* >= eta always
  }
}

TEST(Certificate, RefusesPointsThatAreNotRoots)
{
  const Solved s = solved(Eigen::Vector3d(0.5, -0.6, 1.3), 0.05);
  ASSERT_TRUE(certifyFk(s.model, s.l0, s.mass, s.state).certified);
  // B off by 1 cm (x, y or z).
  for (int axis = 0; axis < 3; ++axis)
  {
    RobotState p = s.state;
    p.b_m(axis) += 0.01;
    const KantorovichCertificate c = certifyFk(s.model, s.l0, s.mass, p);
    EXPECT_FALSE(c.certified) << "axis " << axis;
    EXPECT_GT(c.h, 0.5);
  }
  // One force off by 10 N (taut or slack cable, horizontal or vertical).
  for (int i = 0; i < kNumCables; ++i)
  {
    RobotState p = s.state;
    p.fz_n[i] -= 10.0;
    EXPECT_FALSE(certifyFk(s.model, s.l0, s.mass, p).certified) << "cable " << i;
    p = s.state;
    p.fx_n[i] += 10.0;
    EXPECT_FALSE(certifyFk(s.model, s.l0, s.mass, p).certified) << "cable " << i;
  }
  // And a wrong load.
  EXPECT_FALSE(certifyFk(s.model, s.l0, s.mass + 1.0, s.state).certified);
}

TEST(Certificate, BoxContainsTheRootForSlightlyWrongPoints)
{
  // Points close to the root may be certified (Kantorovich certifies from inside the Newton
  // basin); when they are, the box must contain the converged root (known to ~1e-13 m).
  const Solved s = solved(Eigen::Vector3d(-0.2, 0.1, 1.0), 0.1);
  int certified = 0;
  for (double offset : {1e-9, 1e-7, 1e-5, 1e-4, 1e-3})
  {
    RobotState p = s.state;
    p.b_m.x() += offset;
    const KantorovichCertificate c = certifyFk(s.model, s.l0, s.mass, p);
    if (c.certified)
    {
      ++certified;
      EXPECT_GE(c.radius_m, offset - 1e-12) << offset;
      EXPECT_LE(c.radius_m, 2.0 * c.eta + 1e-300) << offset;  // t* <= 2 eta
    }
    else
    {
      EXPECT_GT(c.h, 0.5) << offset;
    }
  }
  EXPECT_GE(certified, 1);  // at least the 1 nm offset
}

TEST(Certificate, LipschitzBoundHoldsOnSampledPairs)
{
  // K is an interval bound of the second derivatives over a box; on any two points of the
  // box |G'(y1) - G'(y2)|_inf <= K |y1 - y2|_inf must hold. Sampled on a box of radius 1e-3
  // (scaled): large enough for the Jacobian differences to be far above rounding.
  const Solved s = solved(Eigen::Vector3d(0.9, 0.8, 1.4), 0.05);
  const double radius = 1e-3;
  const double k = fkLipschitzBound(s.model, s.l0, s.mass, s.state, radius);
  ASSERT_TRUE(std::isfinite(k));
  const FkScaling sc = fkScaling(s.mass, s.model.gravity_m_per_s2, s.state);
  const FkVector y0 = packFkState(s.state).cwiseQuotient(sc.col);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> uni(-radius, radius);
  double worst_ratio = 0.0;
  for (int trial = 0; trial < 200; ++trial)
  {
    FkVector y1, y2;
    for (int j = 0; j < kFkSize; ++j)
    {
      y1(j) = y0(j) + uni(rng);
      y2(j) = y0(j) + uni(rng);
    }
    FkMatrix j1, j2;
    ASSERT_TRUE(fkResidual(s.model, s.l0, s.mass, y1.cwiseProduct(sc.col), nullptr, &j1));
    ASSERT_TRUE(fkResidual(s.model, s.l0, s.mass, y2.cwiseProduct(sc.col), nullptr, &j2));
    const FkMatrix d = sc.row.asDiagonal() * (j1 - j2) * sc.col.asDiagonal();
    double norm = 0.0;
    for (int i = 0; i < kFkSize; ++i)
    {
      norm = std::max(norm, d.row(i).cwiseAbs().sum());
    }
    worst_ratio = std::max(worst_ratio, norm / (y1 - y2).lpNorm<Eigen::Infinity>());
  }
  EXPECT_LE(worst_ratio, k);
  // ... and it is not absurdly loose (the sampled ratio reaches a fair part of it).
  EXPECT_GT(worst_ratio, 0.05 * k);
}

TEST(Certificate, RefusesInvalidStates)
{
  const Solved s = solved(Eigen::Vector3d(0.0, 0.0, 1.0), 0.05);
  RobotState p = s.state;
  p.fx_n[0] = -1.0;
  EXPECT_FALSE(certifyFk(s.model, s.l0, s.mass, p).certified);
  p = s.state;
  p.b_m.y() = NAN;
  EXPECT_FALSE(certifyFk(s.model, s.l0, s.mass, p).certified);
  CableArray l0 = s.l0;
  l0[1] = 0.0;
  EXPECT_FALSE(certifyFk(s.model, l0, s.mass, s.state).certified);
}
