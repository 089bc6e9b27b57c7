// Cable accelerometers: the inclination of the cable recovered from gravity, vibration at
// the cable's natural frequency, slack cable, failure.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/cable_accel_sim.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <complex>

using namespace cdpr_printer;
using namespace cdpr_printer::sim;
using Eigen::Vector3d;

namespace
{
CableAccelConfig quiet()
{
  CableAccelConfig c;
  c.noise_density = 0.0;
  c.bias_sigma = 0.0;
  c.vibration_amplitude_m = 0.0;
  return c;
}

Vector3d tangent(double gamma_deg, double azimuth_deg)
{
  const double g = gamma_deg * M_PI / 180.0, a = azimuth_deg * M_PI / 180.0;
  return Vector3d(std::cos(g) * std::cos(a), std::cos(g) * std::sin(a), std::sin(g));
}
}  // namespace

TEST(CableAccel, RecoversTheCableAngleAtZeroNoise)
{
  const core::Geometry g = test::referenceGeometry();
  CableAccelConfig c = quiet();
  c.roll_deg = {0.0, 30.0, -45.0, 90.0};  // the roll about the cable must not matter
  CableAccelSim sim(c, g, 1);
  DrumKinematics kin;
  const double gammas[4] = {52.0, 35.0, 20.0, -4.0};  // the last one sags: slack
  for (int k = 0; k < 4; ++k)
  {
    kin.cables[k].tangent_world = tangent(gammas[k], 45.0 + 90.0 * k);
    kin.cables[k].tension_n = k == 3 ? 1.0 : 370.0;
    kin.cables[k].free_length_m = 3.0;
    kin.cables[k].slack = k == 3;
  }
  CableAccelSample out;
  ASSERT_TRUE(sim.step(kin, &out));
  for (int k = 0; k < 4; ++k)
  {
    ASSERT_TRUE(out.valid[k]);
    const Vector3d& f = out.specific_force[k];
    // At rest the specific force is +g up: its component along the cable is g sin(gamma).
    const double gamma_m = std::atan2(f.x(), f.tail<2>().norm()) * 180.0 / M_PI;
    EXPECT_NEAR(gamma_m, gammas[k], 1e-10) << k;
    EXPECT_NEAR(f.norm(), g.gravity_m_per_s2, 1e-12);
  }
  // The roll shows in the y/z split: roll 90 deg puts the cross-cable part on -y / z.
  const Vector3d f3 = out.specific_force[3];
  EXPECT_NEAR(f3.z(), 0.0, 1e-9);
}

TEST(CableAccel, VibratesAtTheNaturalFrequency)
{
  const core::Geometry g = test::referenceGeometry();
  CableAccelConfig c = quiet();
  c.rate_hz = 1000.0;
  c.vibration_amplitude_m = 5e-5;
  c.vibration_modulation_sigma = 0.0;
  c.low_pass_hz = 400.0;
  CableAccelSim sim(c, g, 2);
  DrumKinematics kin;
  for (auto& cs : kin.cables)
  {
    cs.tangent_world = tangent(40.0, 0.0);
    cs.tension_n = 370.0;
    cs.free_length_m = 2.5;
  }
  // f1 = 1 / (2 * 2.5) * sqrt(370 / 6.8e-3) = 46.65 Hz.
  const double f1 = 0.2 * std::sqrt(370.0 / 6.8e-3);
  EXPECT_NEAR(sim.naturalFrequency(1, 370.0, 2.5), f1, 1e-9);
  const int n = 2000;  // 2 s at 1 kHz
  std::vector<double> y(n);
  CableAccelSample out;
  for (int k = 0; k < n; ++k)
  {
    kin.time_s = k * 1e-3;
    ASSERT_TRUE(sim.step(kin, &out));
    y[k] = out.specific_force[0].y();
  }
  auto power = [&](double f)
  {
    std::complex<double> s = 0.0;
    for (int k = 0; k < n; ++k)
    {
      s += y[k] * std::exp(std::complex<double>(0.0, -2.0 * M_PI * f * k * 1e-3));
    }
    return std::abs(s) / n;
  };
  // Mode-1 amplitude at the sensor: (2 pi f1)^2 * A * sin(pi d / L), d = 0.2, L = 2.5,
  // low-pass 1/sqrt(1 + (f1/400)^2); the DFT of a sine gives half the amplitude.
  const double a1 = std::pow(2 * M_PI * f1, 2) * 5e-5 * std::sin(M_PI * 0.2 / 2.5) /
                    std::sqrt(1.0 + std::pow(f1 / 400.0, 2));
  EXPECT_NEAR(power(f1), 0.5 * a1, 0.05 * a1);
  EXPECT_LT(power(1.5 * f1), 0.05 * a1);
  EXPECT_GT(power(2 * f1), 0.2 * a1);  // mode 2 is present as well
}

TEST(CableAccel, BadTangentAndFailure)
{
  const core::Geometry g = test::referenceGeometry();
  CableAccelSim sim(quiet(), g, 1);
  DrumKinematics kin;
  kin.cables[0].tangent_world = Vector3d(NAN, 0, 0);
  kin.cables[1].tangent_world = Vector3d::Zero();
  sim.setFailed(2, true);
  CableAccelSample out;
  ASSERT_TRUE(sim.step(kin, &out));
  EXPECT_FALSE(out.valid[0]);
  EXPECT_FALSE(out.valid[1]);
  EXPECT_FALSE(out.valid[2]);
  EXPECT_TRUE(out.valid[3]);
  EXPECT_TRUE(std::isnan(out.specific_force[0].x()));
}
