// The drum as a pendulum below B: small-oscillation period, damping, tilt under a constant
// acceleration of B, the bounded slow yaw, and the mass properties.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/drum_pendulum.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <string>
#include <vector>

using cdpr_printer::sim::DrumDynamicsConfig;
using cdpr_printer::sim::DrumMassProperties;
using cdpr_printer::sim::DrumPendulum;

namespace
{
DrumDynamicsConfig quietDrum()
{
  DrumDynamicsConfig c;
  c.swing_damping_ratio = 0.0;
  c.yaw_amplitude_rad = 0.0;
  c.integrator_step_s = 0.002;
  return c;
}

// Times of the downward zero crossings of the x tilt component, linearly interpolated.
std::vector<double> crossings(DrumPendulum* p, double duration_s, double dt)
{
  std::vector<double> out;
  double prev = (p->attitude() * Eigen::Vector3d::UnitZ()).x();
  for (double t = 0.0; t < duration_s; t += dt)
  {
    p->step(t, dt, Eigen::Vector3d::Zero());
    const double x = (p->attitude() * Eigen::Vector3d::UnitZ()).x();
    if (prev > 0.0 && x <= 0.0)
    {
      out.push_back(t + dt * prev / (prev - x));
    }
    prev = x;
  }
  return out;
}
}  // namespace

// Empty drum (10 kg solid cylinder R = 0.20 m, H = 0.70 m, top at B), by hand:
// I_B / m = (3 R^2 + H^2) / 12 + (H/2)^2 = 0.050833 + 0.1225 = 0.173333 m^2, l = 0.35 m.
TEST(SimDrumPendulum, MassPropertiesByHand)
{
  const DrumMassProperties e = cdpr_printer::sim::drumMassProperties(
      cdpr_printer::test::referenceGeometry().platform, 0.0, 1500.0);
  EXPECT_NEAR(e.mass_kg, 10.0, 1e-12);
  EXPECT_NEAR(e.com_below_pivot_m, 0.35, 1e-12);
  EXPECT_NEAR(e.inertia_transverse_kg_m2, 1.733333333333, 1e-9);
  EXPECT_NEAR(e.inertia_axial_kg_m2, 0.5 * 10.0 * 0.04, 1e-12);
  // 50 kg of powder: column 50 / (1500 pi 0.04) = 0.26526 m, centre 0.70 - 0.13263 below B.
  const DrumMassProperties f = cdpr_printer::sim::drumMassProperties(
      cdpr_printer::test::referenceGeometry().platform, 50.0, 1500.0);
  const double hp = 50.0 / (1500.0 * M_PI * 0.04);
  EXPECT_NEAR(f.com_below_pivot_m, (10.0 * 0.35 + 50.0 * (0.7 - 0.5 * hp)) / 60.0, 1e-12);
}

// Small-oscillation period 2 pi sqrt(I_B / (m g l)) = 1.4118 s (empty) — compared over 10
// periods at 1 degree. Finite-amplitude correction (1 + theta^2/16) = 1.00002, RK4 error at
// 2 ms ~1e-8, crossing interpolation ~1e-5 s: 0.1 % tolerance.
TEST(SimDrumPendulum, SmallOscillationPeriod)
{
  for (double powder : {0.0, 30.0})
  {
    DrumPendulum p(quietDrum(), cdpr_printer::test::referenceGeometry().gravity_m_per_s2, 1);
    const DrumMassProperties m = cdpr_printer::sim::drumMassProperties(
        cdpr_printer::test::referenceGeometry().platform, powder, 1500.0);
    p.setMassProperties(m);
    p.reset(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 180.0, Eigen::Vector3d::UnitY())),
            Eigen::Vector3d::Zero());
    const double expected =
        2.0 * M_PI *
        std::sqrt(m.inertia_transverse_kg_m2 / (m.mass_kg * 9.81 * m.com_below_pivot_m));
    if (powder == 0.0)
    {
      EXPECT_NEAR(expected, 2.0 * M_PI * std::sqrt(0.173333333 / (9.81 * 0.35)), 1e-6);
    }
    const auto c = crossings(&p, 12.0 * expected, 0.01);
    ASSERT_GE(c.size(), 11u);
    const double period = (c[10] - c[0]) / 10.0;
    EXPECT_NEAR(period, expected, 1e-3 * expected) << "powder " << powder;
    // No damping: amplitude conserved (energy), tilt stays <= 1 degree.
    EXPECT_LT(p.tilt(), M_PI / 180.0 * 1.0001);
  }
}

// Damping ratio zeta: amplitude ratio over one period exp(-2 pi zeta / sqrt(1 - zeta^2)).
TEST(SimDrumPendulum, DampingRatio)
{
  DrumDynamicsConfig c = quietDrum();
  c.swing_damping_ratio = 0.05;
  DrumPendulum p(c, cdpr_printer::test::referenceGeometry().gravity_m_per_s2, 1);
  p.setMassProperties(cdpr_printer::sim::drumMassProperties(
      cdpr_printer::test::referenceGeometry().platform, 0.0, 1500.0));
  p.reset(Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY())),
          Eigen::Vector3d::Zero());
  // Record successive maxima of the x tilt component.
  std::vector<double> peaks;
  double a = 0.0, b = 0.0;
  for (double t = 0.0; t < 8.0; t += 0.002)
  {
    p.step(t, 0.002, Eigen::Vector3d::Zero());
    const double x = (p.attitude() * Eigen::Vector3d::UnitZ()).x();
    if (b > a && b > x && b > 0.0)
    {
      peaks.push_back(b);
    }
    a = b;
    b = x;
  }
  ASSERT_GE(peaks.size(), 4u);
  const double expected = std::exp(-2.0 * M_PI * 0.05 / std::sqrt(1.0 - 0.05 * 0.05));
  // Peak sampling at 2 ms on a 1.41 s period: ~1e-5 relative error; 1 % tolerance.
  EXPECT_NEAR(peaks[2] / peaks[1], expected, 0.01 * expected);
}

// A constant horizontal acceleration a of B tilts the drum to atan(a / g), the COM trailing.
TEST(SimDrumPendulum, TiltsUnderConstantAcceleration)
{
  DrumDynamicsConfig c = quietDrum();
  c.swing_damping_ratio = 0.5;
  DrumPendulum p(c, cdpr_printer::test::referenceGeometry().gravity_m_per_s2, 1);
  p.setMassProperties(cdpr_printer::sim::drumMassProperties(
      cdpr_printer::test::referenceGeometry().platform, 20.0, 1500.0));
  p.reset(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d acc(0.3, 0.0, 0.0);
  for (double t = 0.0; t < 20.0; t += 0.01)
  {
    p.step(t, 0.01, acc);
  }
  const Eigen::Vector3d axis = p.attitude() * Eigen::Vector3d::UnitZ();
  // Axis (up, from COM to B) leans towards +x when B accelerates towards +x.
  EXPECT_NEAR(std::atan2(axis.x(), axis.z()), std::atan(0.3 / 9.81), 1e-6);
}

// The slow rotation about the vertical stays within the configured amplitude and moves.
TEST(SimDrumPendulum, YawIsBoundedAndSlow)
{
  DrumDynamicsConfig c = quietDrum();
  c.yaw_amplitude_rad = 3.0 * M_PI / 180.0;
  c.yaw_period_s = 60.0;
  c.integrator_step_s = 0.01;
  DrumPendulum p(c, cdpr_printer::test::referenceGeometry().gravity_m_per_s2, 42);
  p.setMassProperties(cdpr_printer::sim::drumMassProperties(
      cdpr_printer::test::referenceGeometry().platform, 20.0, 1500.0));
  p.reset(Eigen::Quaterniond(Eigen::AngleAxisd(p.yawTarget(0.0), Eigen::Vector3d::UnitZ())),
          Eigen::Vector3d(0.0, 0.0, p.yawTargetRate(0.0)));
  double lo = 1.0, hi = -1.0, max_rate = 0.0;
  for (double t = 0.0; t < 200.0; t += 0.05)
  {
    p.step(t, 0.05, Eigen::Vector3d::Zero());
    lo = std::min(lo, p.yaw());
    hi = std::max(hi, p.yaw());
    max_rate = std::max(max_rate, std::abs(p.angularVelocityWorld().z()));
  }
  // Bounded by the amplitude (started on the target: tracking error ~RK4 only; 1 %), and it
  // actually varies.
  EXPECT_LT(hi, c.yaw_amplitude_rad * 1.01);
  EXPECT_GT(lo, -c.yaw_amplitude_rad * 1.01);
  EXPECT_GT(hi - lo, 0.5 * c.yaw_amplitude_rad);
  // Slow: well below 2 pi A / (0.29 T) ~ 0.02 rad/s.
  EXPECT_LT(max_rate, 0.02);
  EXPECT_FALSE(p.step(0.0, std::nan(""), Eigen::Vector3d::Zero()));
}
