// Elastic catenary: closed-form limits, Jacobian against finite differences, and the
// two-point problem over a grid from strongly slack to stretched.
#include "cdpr_printer/core/catenary.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cdpr_printer::core;

namespace
{
// Reference cable: 3 mm Dyneema, E = 100 GPa, 6.8 g/m.
const CableParameters kCable{1.0e11 * M_PI * 0.003 * 0.003 / 4.0, 6.8e-3 * 9.81};
}  // namespace

TEST(Catenary, ZeroWeightIsStraightElasticBar)
{
  // w = 0: a straight bar along (fx, fz), stretched by T/EA.
  const CableParameters bar{kCable.axial_stiffness_n, 0.0};
  const double fx = 120.0, fz = -250.0, l0 = 3.7;
  const double t = std::hypot(fx, fz);
  CatenaryJacobian jac;
  const Eigen::Vector2d end = catenaryEnd(fx, fz, l0, bar, &jac);
  const double stretched = l0 * (1.0 + t / bar.axial_stiffness_n);
  // Exact formulas on both sides: only rounding (1e-15 relative) separates them.
  EXPECT_NEAR(end(0), stretched * fx / t, 1e-14);
  EXPECT_NEAR(end(1), stretched * fz / t, 1e-14);
  // d x/d fx of the bar: L0/EA + L0 fz^2 / T^3.
  EXPECT_NEAR(jac.d_force(0, 0), l0 / bar.axial_stiffness_n + l0 * fz * fz / (t * t * t), 1e-15);
  EXPECT_NEAR(jac.d_force(0, 1), -l0 * fx * fz / (t * t * t), 1e-15);
  // Mid point is half way.
  const Eigen::Vector2d mid = catenaryPoint(fx, fz, l0, 0.5 * l0, bar);
  EXPECT_NEAR(mid(0), 0.5 * end(0), 1e-14);
  EXPECT_NEAR(mid(1), 0.5 * end(1), 1e-14);
}

TEST(Catenary, TinyWeightTendsToTheBar)
{
  // w = 1e-12 N/m: the sag is ~w L0^2/T ~ 1e-13 m; the cancellation-free formulas must
  // not amplify rounding by 1/w.
  const CableParameters light{kCable.axial_stiffness_n, 1e-12};
  const CableParameters bar{kCable.axial_stiffness_n, 0.0};
  const double fx = 50.0, fz = -80.0, l0 = 4.2;
  const Eigen::Vector2d a = catenaryEnd(fx, fz, l0, light);
  const Eigen::Vector2d b = catenaryEnd(fx, fz, l0, bar);
  EXPECT_NEAR(a(0), b(0), 1e-12);
  EXPECT_NEAR(a(1), b(1), 1e-12);
  const CatenarySolution sol = solveCatenaryTwoPoint(b(0), b(1), l0, light);
  ASSERT_TRUE(sol.ok()) << sol.message;
  EXPECT_NEAR(sol.fx_n, fx, 1e-5);
  EXPECT_NEAR(sol.fz_n, fz, 1e-5);
}

TEST(Catenary, HugeStiffnessMatchesInextensibleCatenary)
{
  // EA = 1e18 N: the inextensible catenary y = c cosh(x/c) through the lowest point.
  // Take the lowest point at s0 from the near end: V(s0) = 0, fx = w c.
  const CableParameters rigid{1e18, 0.5};
  const double c = 3.0;  // catenary parameter (m)
  const double fx = rigid.weight_per_length_n_per_m * c;
  const double s0 = 1.0, l0 = 4.0;
  const double fz = rigid.weight_per_length_n_per_m * (l0 - s0);  // V(L0) = w (L0 - s0)
  const Eigen::Vector2d end = catenaryEnd(fx, fz, l0, rigid);
  // Arc length from the vertex: s = c sinh(x/c); height = c (cosh(x/c) - 1).
  const double x_near = -c * std::asinh(s0 / c);
  const double x_far = c * std::asinh((l0 - s0) / c);
  const double z_near = c * (std::cosh(x_near / c) - 1.0);
  const double z_far = c * (std::cosh(x_far / c) - 1.0);
  // Elastic terms are ~1e-18 m; the rest is double rounding on metre-sized numbers.
  EXPECT_NEAR(end(0), x_far - x_near, 1e-13);
  EXPECT_NEAR(end(1), z_far - z_near, 1e-13);
  EXPECT_NEAR(catenaryTangentAngle(fx, fz, l0, s0, rigid), 0.0, 1e-15);
}

TEST(Catenary, JacobianMatchesFiniteDifferences)
{
  // Central differences with h = 1e-6 relative: truncation ~h^2, rounding ~1e-16/h, so
  // agreement to ~1e-8 of the entry scale.
  const double cases[][3] = {
      {120.0, -250.0, 3.7}, {0.3, 0.05, 6.0}, {5.0, -4.0, 3.4}, {40.0, 2.0, 2.5}};
  for (const auto& c : cases)
  {
    const double fx = c[0], fz = c[1], l0 = c[2];
    CatenaryJacobian jac;
    catenaryEnd(fx, fz, l0, kCable, &jac);
    const double hf = 1e-6 * std::hypot(fx, fz);
    const double hl = 1e-6 * l0;
    const Eigen::Vector2d dfx =
        (catenaryEnd(fx + hf, fz, l0, kCable) - catenaryEnd(fx - hf, fz, l0, kCable)) / (2 * hf);
    const Eigen::Vector2d dfz =
        (catenaryEnd(fx, fz + hf, l0, kCable) - catenaryEnd(fx, fz - hf, l0, kCable)) / (2 * hf);
    const Eigen::Vector2d dl =
        (catenaryEnd(fx, fz, l0 + hl, kCable) - catenaryEnd(fx, fz, l0 - hl, kCable)) / (2 * hl);
    const double scale = jac.d_force.cwiseAbs().maxCoeff();
    EXPECT_NEAR(jac.d_force(0, 0), dfx(0), 1e-7 * scale) << fx;
    EXPECT_NEAR(jac.d_force(1, 0), dfx(1), 1e-7 * scale) << fx;
    EXPECT_NEAR(jac.d_force(0, 1), dfz(0), 1e-7 * scale) << fx;
    EXPECT_NEAR(jac.d_force(1, 1), dfz(1), 1e-7 * scale) << fx;
    EXPECT_NEAR(jac.d_length(0), dl(0), 1e-7);
    EXPECT_NEAR(jac.d_length(1), dl(1), 1e-7);
  }
}

TEST(Catenary, PointAtFullLengthIsTheEnd)
{
  const Eigen::Vector2d end = catenaryEnd(3.0, -1.0, 5.0, kCable);
  const Eigen::Vector2d p = catenaryPoint(3.0, -1.0, 5.0, 5.0, kCable);
  EXPECT_NEAR((end - p).norm(), 0.0, 1e-15);
  const Eigen::Vector2d origin = catenaryPoint(3.0, -1.0, 5.0, 0.0, kCable);
  EXPECT_EQ(origin.norm(), 0.0);
}

TEST(Catenary, TwoPointGridFromSlackToStretched)
{
  // Chord directions like the robot's cables (down from a pulley), L0 from 1.3 chord (slack)
  // to 0.999 chord (stretched, ~700 N): solve without a guess, then check the end point.
  int solved = 0;
  for (double angle_deg = -85.0; angle_deg <= 30.0; angle_deg += 5.0)
  {
    for (double chord : {0.5, 2.0, 4.0, 7.0})
    {
      for (double ratio : {1.3, 1.1, 1.02, 1.005, 1.0005, 1.0, 0.9999, 0.999})
      {
        const double x = chord * std::cos(angle_deg * M_PI / 180.0);
        const double z = chord * std::sin(angle_deg * M_PI / 180.0);
        const double l0 = ratio * chord;
        const CatenarySolution sol = solveCatenaryTwoPoint(x, z, l0, kCable);
        ASSERT_TRUE(sol.ok()) << "angle " << angle_deg << " chord " << chord << " ratio " << ratio
                              << ": " << sol.message;
        EXPECT_GT(sol.fx_n, 0.0);
        const Eigen::Vector2d end = catenaryEnd(sol.fx_n, sol.fz_n, l0, kCable);
        // The solver's own tolerance is 1e-13 max(chord, 1) (rounding floor ~1e-15 m).
        EXPECT_NEAR(end(0), x, 1e-12);
        EXPECT_NEAR(end(1), z, 1e-12);
        EXPECT_LT(sol.iterations, 60);
        ++solved;
      }
    }
  }
  EXPECT_EQ(solved, 24 * 4 * 8);
}

TEST(Catenary, StretchedBarTension)
{
  // Horizontal, 0.1 % shorter than the chord: T ~ EA * 1e-3 ~ 707 N, sag negligible.
  const CatenarySolution sol = solveCatenaryTwoPoint(3.0, 0.0, 3.0 / 1.001, kCable);
  ASSERT_TRUE(sol.ok());
  // Sag correction to the tension is ~ w^2 L^2 EA / (24 T^2) ~ 1e-3 N (relative 1e-6).
  EXPECT_NEAR(sol.fx_n, kCable.axial_stiffness_n * 1e-3, 0.01);
  EXPECT_NEAR(sol.fz_n, 0.5 * kCable.weight_per_length_n_per_m * 3.0 / 1.001, 1e-4);
}

TEST(Catenary, BadInputsAreRejected)
{
  EXPECT_EQ(solveCatenaryTwoPoint(NAN, -1.0, 2.0, kCable).status, CatenaryStatus::kInvalidInput);
  EXPECT_EQ(solveCatenaryTwoPoint(1.0, -1.0, 0.0, kCable).status, CatenaryStatus::kInvalidInput);
  EXPECT_EQ(solveCatenaryTwoPoint(1.0, -1.0, -2.0, kCable).status, CatenaryStatus::kInvalidInput);
  EXPECT_EQ(solveCatenaryTwoPoint(0.0, -1.0, 2.0, kCable).status, CatenaryStatus::kInvalidInput);
  const CableParameters bar{kCable.axial_stiffness_n, 0.0};
  EXPECT_EQ(solveCatenaryTwoPoint(1.0, -1.0, 2.0, bar).status, CatenaryStatus::kInvalidInput);
  EXPECT_STRNE(solveCatenaryTwoPoint(1.0, -1.0, 0.0, kCable).message, "");
}
