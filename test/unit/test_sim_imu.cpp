// Drum IMU: specific force with gravity, rotation, centripetal terms, bias and noise.
#include "cdpr_printer/sim/imu_sim.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cdpr_printer::sim;
using Eigen::Vector3d;

namespace
{
constexpr double kG = 9.81;

struct Stats
{
  Vector3d mean = Vector3d::Zero();
  Vector3d var = Vector3d::Zero();
};

Stats run(ImuSim& imu, DrumKinematics kin, int n, bool gyro)
{
  Stats s;
  std::vector<Vector3d> v;
  ImuSample out;
  for (int k = 0; k < n; ++k)
  {
    kin.time_s = k * 0.01;
    EXPECT_TRUE(imu.step(kin, &out));
    v.push_back(gyro ? out.angular_velocity : out.linear_acceleration);
    s.mean += v.back() / n;
  }
  for (const Vector3d& x : v)
  {
    s.var += (x - s.mean).cwiseAbs2() / (n - 1);
  }
  return s;
}
}  // namespace

TEST(Imu, AtRestMeasuresPlusGUpWithTheConfiguredBias)
{
  ImuConfig c;
  ImuSim imu(c, kG, 3);
  DrumKinematics kin;
  const int n = 2000;
  const Stats s = run(imu, kin, n, false);
  // White noise 2.94e-3 * sqrt(100) = 0.0294 m/s^2 -> mean error 0.0294/sqrt(2000) = 6.6e-4;
  // bias random walk over 20 s: 1e-4 * sqrt(20) = 4.5e-4. Tolerance 3e-3 (> 4 sigma).
  EXPECT_NEAR(s.mean.x(), c.accel_bias.x(), 3e-3);
  EXPECT_NEAR(s.mean.y(), c.accel_bias.y(), 3e-3);
  EXPECT_NEAR(s.mean.z(), kG + c.accel_bias.z(), 3e-3);
  // Per-sample sigma = density * sqrt(rate) (+-10 %: chi-square with 2000 dof is +-3 %).
  for (int k = 0; k < 3; ++k)
  {
    EXPECT_NEAR(std::sqrt(s.var[k]), 0.0294, 0.003) << k;
  }
  ImuSim gyro(c, kG, 4);
  const Stats g = run(gyro, kin, n, true);
  // 1.75e-3 rad/s per sample / sqrt(2000) = 4e-5; walk 2e-5 * sqrt(20) = 9e-5.
  EXPECT_NEAR(g.mean.x(), c.gyro_bias.x(), 4e-4);
  EXPECT_NEAR(g.mean.y(), c.gyro_bias.y(), 4e-4);
  EXPECT_NEAR(g.mean.z(), c.gyro_bias.z(), 4e-4);
}

TEST(Imu, TiltRotationAndCentripetalTerms)
{
  ImuConfig c;
  c.accel_noise_density = c.gyro_noise_density = 0.0;
  c.accel_bias_random_walk = c.gyro_bias_random_walk = 0.0;
  c.accel_bias.setZero();
  c.gyro_bias.setZero();
  c.orientation_sigma_rad = 0.0;
  c.position_drum = Vector3d(0.1, 0.0, 0.0);
  ImuSim imu(c, kG, 1);
  DrumKinematics kin;
  // Drum rolled by 10 deg about world x: gravity seen as (0, g sin 10, g cos 10).
  const double roll = 10.0 * M_PI / 180.0;
  kin.pose.drum_to_world = Eigen::AngleAxisd(roll, Vector3d::UnitX());
  ImuSample out;
  ASSERT_TRUE(imu.step(kin, &out));
  EXPECT_NEAR(out.linear_acceleration.x(), 0.0, 1e-12);
  EXPECT_NEAR(out.linear_acceleration.y(), kG * std::sin(roll), 1e-12);
  EXPECT_NEAR(out.linear_acceleration.z(), kG * std::cos(roll), 1e-12);
  EXPECT_TRUE(out.orientation.isApprox(kin.pose.drum_to_world, 1e-12));
  // Level, spinning at 2 rad/s about z with the IMU 0.1 m off axis: centripetal -w^2 r.
  ImuSim spin(c, kG, 1);
  DrumKinematics k2;
  k2.angular_velocity_world = Vector3d(0.0, 0.0, 2.0);
  ASSERT_TRUE(spin.step(k2, &out));
  EXPECT_NEAR(out.linear_acceleration.x(), -4.0 * 0.1, 1e-12);
  EXPECT_NEAR(out.linear_acceleration.z(), kG, 1e-12);
  EXPECT_NEAR(out.angular_velocity.z(), 2.0, 1e-12);
  // B accelerating east at 1 m/s^2 with the drum yawed 90 deg: IMU x is world y, so the
  // force appears on -y of the IMU.
  ImuSim yawed(c, kG, 1);
  DrumKinematics k3;
  k3.pose.drum_to_world = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ());
  k3.b_acceleration_world = Vector3d(1.0, 0.0, 0.0);
  ASSERT_TRUE(yawed.step(k3, &out));
  EXPECT_NEAR(out.linear_acceleration.x(), 0.0, 1e-12);
  EXPECT_NEAR(out.linear_acceleration.y(), -1.0, 1e-12);
  // Non-finite input: no sample.
  k3.time_s = 1.0;
  k3.b_acceleration_world.x() = NAN;
  EXPECT_FALSE(yawed.step(k3, &out));
}

TEST(Imu, RateAndDeterminism)
{
  ImuConfig c;
  c.rate_hz = 50.0;
  ImuSim a(c, kG, 9), b(c, kG, 9);
  DrumKinematics kin;
  ImuSample sa, sb;
  int samples = 0;
  for (int k = 0; k < 100; ++k)
  {
    kin.time_s = k * 0.01;
    const bool got = a.step(kin, &sa);
    ASSERT_EQ(got, b.step(kin, &sb));
    if (got)
    {
      ++samples;
      ASSERT_EQ(sa.linear_acceleration, sb.linear_acceleration);
    }
  }
  EXPECT_EQ(samples, 50);
}
