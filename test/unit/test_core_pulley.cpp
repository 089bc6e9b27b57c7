// Swivel pulley: ideal tangent geometry, closure Jacobian, and the B + L0 -> forces solver
// for slack, near-straight (two-root) and taut cables.
#include "cdpr_printer/core/pulley.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cdpr_printer::core;

namespace
{
const CableParameters kCable{1.0e11 * M_PI * 0.003 * 0.003 / 4.0, 6.8e-3 * 9.81};
const double kRadius = 0.0375;
}  // namespace

TEST(Pulley, PlaneAndIdealTangent)
{
  const CablePlane p = cablePlane(Eigen::Vector3d(-2.4, 2.9, 4.2), Eigen::Vector3d(0.6, -1.1, 1.0));
  EXPECT_NEAR(p.rho_m, 5.0, 1e-14);  // 3-4-5 triangle
  EXPECT_NEAR(p.cos_beta, 0.6, 1e-15);
  EXPECT_NEAR(p.sin_beta, -0.8, 1e-15);
  EXPECT_NEAR(p.height_m, -3.2, 1e-15);
  const IdealPulleyCable ideal = idealPulleyCable(p, kRadius);
  ASSERT_TRUE(ideal.ok);
  // U on the wheel, CU perpendicular to UB, U above the centre (cable wraps over the top).
  const Eigen::Vector2d c(kRadius, 0.0);
  EXPECT_NEAR((ideal.exit_point - c).norm(), kRadius, 1e-15);
  EXPECT_NEAR((ideal.exit_point - c).dot(ideal.direction), 0.0, 1e-15);
  EXPECT_GT(ideal.exit_point.y(), 0.0);
  EXPECT_NEAR(ideal.length_m, (Eigen::Vector2d(5.0, -3.2) - ideal.exit_point).norm(), 1e-14);
  EXPECT_NEAR(pulleyWrapLength(ideal.alpha_rad, kRadius), kRadius * (M_PI - ideal.alpha_rad), 0);
}

TEST(Pulley, ResidualJacobianMatchesFiniteDifferences)
{
  const CablePlane p{0.6, -0.8, 4.0, -3.0};
  for (const auto& f : {Eigen::Vector3d(150.0, -120.0, 4.99), Eigen::Vector3d(0.3, 0.02, 5.3)})
  {
    Eigen::Matrix<double, 2, 3> j;
    pulleyCableResidual(f(0), f(1), f(2), p, kRadius, kCable, &j);
    for (int k = 0; k < 3; ++k)
    {
      Eigen::Vector3d d = Eigen::Vector3d::Zero();
      d(k) = k < 2 ? 1e-6 * f.head<2>().norm() : 1e-6;
      const Eigen::Vector3d a = f + d, b = f - d;
      const Eigen::Vector2d fd = (pulleyCableResidual(a(0), a(1), a(2), p, kRadius, kCable) -
                                  pulleyCableResidual(b(0), b(1), b(2), p, kRadius, kCable)) /
                                 (2 * d(k));
      // Central differences: relative agreement ~1e-8 of the column scale.
      const double scale = j.col(k).norm();
      EXPECT_NEAR(j(0, k), fd(0), 1e-7 * scale) << k;
      EXPECT_NEAR(j(1, k), fd(1), 1e-7 * scale) << k;
    }
  }
}

TEST(Pulley, SolveFromSlackToTaut)
{
  const CablePlane p{1.0, 0.0, 3.5, -3.1};
  const double straight = idealPulleyCable(p, kRadius).length_m;
  // From 30 cm slack through the near-straight regime (where two roots can exist) to 1 mm
  // stretched (~150 N).
  for (double delta : {0.3, 0.05, 0.01, 1e-3, 2e-4, 5e-5, 0.0, -5e-5, -2e-4, -1e-3})
  {
    const double l0 = straight + delta;
    const CatenarySolution s = solvePulleyCable(p, l0, kRadius, kCable);
    ASSERT_TRUE(s.ok()) << delta << ": " << s.message;
    const double alpha = pulleyExitAngle(s.fx_n, s.fz_n, l0, kCable.weight_per_length_n_per_m);
    const Eigen::Vector2d u = pulleyExitPoint(alpha, kRadius);
    const Eigen::Vector2d end = catenaryEnd(s.fx_n, s.fz_n, l0, kCable);
    EXPECT_NEAR(u.x() + end.x(), p.rho_m, 1e-10) << delta;
    EXPECT_NEAR(u.y() + end.y(), p.height_m, 1e-10) << delta;
  }
  // Stretched 1 mm over ~4.7 m: T ~ EA * 1e-3 / 4.7 ~ 150 N.
  const CatenarySolution taut = solvePulleyCable(p, straight - 1e-3, kRadius, kCable);
  EXPECT_NEAR(std::hypot(taut.fx_n, taut.fz_n), kCable.axial_stiffness_n * 1e-3 / straight, 5.0);
  EXPECT_FALSE(solvePulleyCable(p, -1.0, kRadius, kCable).ok());
  EXPECT_FALSE(solvePulleyCable(CablePlane{1.0, 0.0, 0.01, 0.0}, 2.0, kRadius, kCable).ok());
}
