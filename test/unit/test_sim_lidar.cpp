// Simulated RPLIDAR scans: conventions (rplidar_ros layout), ranges to the reference
// walls, time stamps along the revolution with a moving drum, dropouts, limits, masking.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/deposition.h"
#include "cdpr_printer/sim/drum_sensors.h"
#include "cdpr_printer/sim/lidar_sim.h"
#include "cdpr_printer/sim/room.h"
#include "cdpr_printer/sim/sensors_config.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>

using namespace cdpr_printer;
using namespace cdpr_printer::sim;
using Eigen::Vector3d;

namespace
{
LidarConfig exact(LidarConfig c)
{
  c.range_sigma_abs_m = 0.0;
  c.range_sigma_rel = 0.0;
  c.range_quantum_m = 0.0;
  c.dropout_probability = 0.0;
  c.grazing_angle_deg = 90.0;
  return c;
}

DrumPose poseAt(const Vector3d& b, double yaw_rad = 0.0)
{
  DrumPose p;
  p.b_world = b;
  p.drum_to_world = Eigen::AngleAxisd(yaw_rad, Vector3d::UnitZ());
  return p;
}

// NORTH wall 0.0025 x - y = -3.15 from (x0, y0) at world azimuth th.
double northRange(double x0, double y0, double th)
{
  return (3.15 + 0.0025 * x0 - y0) / (std::sin(th) - 0.0025 * std::cos(th));
}
}  // namespace

TEST(Lidar, RplidarLayout)
{
  const core::Geometry g = test::referenceGeometry();
  LidarSim lidar(defaultSensorsConfig(g).lidar_north, 1);
  const Room room(g, test::emptyRoom(), 1);
  LaserScanData scan;
  lidar.generateScan(
      0.0, [](double) { return poseAt(Vector3d(0, 0, 1.2)); }, room, &scan);
  ASSERT_EQ(scan.ranges.size(), 720u);
  EXPECT_FLOAT_EQ(scan.angle_min, static_cast<float>(-M_PI));
  EXPECT_FLOAT_EQ(scan.angle_max, static_cast<float>(M_PI));
  EXPECT_FLOAT_EQ(scan.angle_increment, static_cast<float>(2.0 * M_PI / 719.0));
  EXPECT_FLOAT_EQ(scan.scan_time, 1.0f);
  EXPECT_FLOAT_EQ(scan.time_increment, static_cast<float>(1.0 / 719.0));
  EXPECT_FLOAT_EQ(scan.range_min, 0.15f);
  EXPECT_FLOAT_EQ(scan.range_max, 12.0f);
  // Clockwise head: the last index is measured first.
  EXPECT_TRUE(scan.reverse_time_order);
  EXPECT_FLOAT_EQ(scan.time_offset_s[719], 0.0f);
  EXPECT_FLOAT_EQ(scan.time_offset_s[0], 1.0f);
  EXPECT_NEAR(scan.time_offset_s[360], 359.0 / 719.0, 1e-6);
}

TEST(Lidar, HorizontalScanSeesTheNorthWall)
{
  const core::Geometry g = test::referenceGeometry();
  LidarSim lidar(exact(defaultSensorsConfig(g).lidar_north), 1);
  const Room room(g, test::emptyRoom(), 1);
  const Vector3d b(0.3, 0.5, 1.2);
  // NORTH lidar at (0, 0.12, -0.30) in the drum frame: world (0.3, 0.62, 0.9).
  const double x0 = 0.3, y0 = 0.62;
  int best = -1;
  float best_range = 1e9f;
  for (int i = 0; i < lidar.size(); ++i)
  {
    const double a = lidar.angleOf(i);
    if (a < M_PI / 3 || a > 2 * M_PI / 3)
    {
      continue;
    }
    const float r = lidar.measure(i, poseAt(b), room, false);
    // float output: ~1e-7 relative.
    EXPECT_NEAR(r, northRange(x0, y0, a), 1e-6) << i;
    if (r < best_range)
    {
      best_range = r;
      best = i;
    }
  }
  // Closest point along the wall normal: azimuth 90 deg + atan(0.0025), within one step.
  EXPECT_NEAR(lidar.angleOf(best), M_PI / 2 + std::atan(0.0025), 2.0 * M_PI / 719.0);
  EXPECT_NEAR(best_range, (3.15 + 0.0025 * x0 - y0) / std::sqrt(1 + 0.0025 * 0.0025), 1e-4);
  // Index 0 (and N-1) looks along -x: the WEST wall x + 0.0015 y = -2.60.
  EXPECT_NEAR(lidar.measure(0, poseAt(b), room, false), x0 + 2.60 + 0.0015 * y0, 1e-6);
  // The drum turned by 90 deg: the lidar's +x now looks NORTH.
  const double yaw = M_PI / 2;
  const Vector3d lidar_world = poseAt(b, yaw).toWorld(Vector3d(0.0, 0.12, -0.30));
  const int i_zero = 0 + 359;  // angle -pi + 359 * 2pi/719 = -pi/719 (just below 0)
  EXPECT_NEAR(lidar.measure(i_zero, poseAt(b, yaw), room, false),
              northRange(lidar_world.x(), lidar_world.y(), lidar.angleOf(i_zero) + yaw), 1e-6);
}

TEST(Lidar, PointsAreStampedAlongTheRevolution)
{
  const core::Geometry g = test::referenceGeometry();
  LidarSim lidar(exact(defaultSensorsConfig(g).lidar_north), 1);
  const Room room(g, test::emptyRoom(), 1);
  const Vector3d b(0.0, 0.0, 1.2);
  const double w = 0.2;  // rad/s of yaw during the scan
  auto pose_at = [&](double t) { return poseAt(b, w * t); };
  LaserScanData scan;
  lidar.generateScan(0.0, pose_at, room, &scan);
  int checked = 0;
  for (int i = 0; i < lidar.size(); ++i)
  {
    // Index i measured at (N - 1 - i) / (N - 1) s: world azimuth = angle + w t, lidar centre
    // rotated by w t about B.
    const double t = (lidar.size() - 1 - i) / 719.0;
    const double yaw = w * t;
    const double az = lidar.angleOf(i) + yaw;
    if (std::sin(az) < 0.9)
    {
      continue;
    }
    const double x0 = -0.12 * std::sin(yaw), y0 = 0.12 * std::cos(yaw);
    EXPECT_NEAR(scan.ranges[i], northRange(x0, y0, az), 1e-5) << i;
    ++checked;
  }
  EXPECT_GT(checked, 100);
  // Skew: same index with a static drum differs by the rotation.
  const int i = 540;  // ~ +90 deg
  const double static_r = northRange(0.0, 0.12, lidar.angleOf(i));
  EXPECT_GT(std::abs(scan.ranges[i] - static_r), 1e-3);

  // Incremental generation at 100 Hz with the pose of each step gives the same scan.
  LidarSim inc(exact(defaultSensorsConfig(g).lidar_north), 1);
  inc.reset(0.0);
  int done = 0;
  for (int k = 0; k <= 150; ++k)
  {
    const double t = k * 0.01;
    done += inc.advance(t, pose_at(t), room) ? 1 : 0;
  }
  ASSERT_EQ(done, 1);
  const LaserScanData& s2 = inc.latestScan();
  EXPECT_DOUBLE_EQ(s2.stamp_s, 0.0);
  for (int j = 0; j < lidar.size(); ++j)
  {
    // Slerp between 10 ms poses of a constant-rate yaw is the exact intermediate yaw.
    ASSERT_EQ(std::isinf(s2.ranges[j]), std::isinf(scan.ranges[j])) << j;
    if (std::isfinite(scan.ranges[j]))
    {
      ASSERT_NEAR(s2.ranges[j], scan.ranges[j], 1e-5) << j;
    }
  }
}

TEST(Lidar, DropoutsAndRangeLimits)
{
  const core::Geometry g = test::referenceGeometry();
  const Room room(g, test::emptyRoom(), 1);
  LidarConfig c = exact(defaultSensorsConfig(g).lidar_north);
  c.dropout_probability = 0.2;
  LidarSim lidar(c, 5);
  LidarSim clean(exact(defaultSensorsConfig(g).lidar_north), 5);
  const DrumPose pose = poseAt(Vector3d(0.0, 0.0, 1.2));
  int returns = 0, dropped = 0;
  for (int rep = 0; rep < 5; ++rep)
  {
    for (int i = 0; i < lidar.size(); ++i)
    {
      if (!std::isfinite(clean.measure(i, pose, room, false)))
      {
        continue;
      }
      ++returns;
      dropped += std::isinf(lidar.measure(i, pose, room, true)) ? 1 : 0;
    }
  }
  // Binomial: sigma = sqrt(0.2 * 0.8 / n) ~ 0.008 for n ~ 2500; 5 sigma.
  EXPECT_NEAR(static_cast<double>(dropped) / returns, 0.2, 0.04);

  // Too close: B 0.10 m + ... from the WEST wall: lidar 0.10 m from it looking -x.
  const DrumPose near_west = poseAt(Vector3d(-2.5 - 0.0015 * 0.12, 0.0, 1.2));
  EXPECT_TRUE(std::isinf(clean.measure(0, near_west, room, false)));
  // Too far: range_max 2 m and the NORTH wall 3 m away.
  LidarConfig short_range = exact(c);
  short_range.range_max_m = 2.0;
  LidarSim s(short_range, 1);
  EXPECT_TRUE(std::isinf(s.measure(540, pose, room, false)));
  // Blackout fault.
  clean.setBlackout(true);
  EXPECT_TRUE(std::isinf(clean.measure(540, pose, room, false)));
}

TEST(Lidar, DrumMasksTheView)
{
  const core::Geometry g = test::referenceGeometry();
  const Room room(g, test::emptyRoom(), 1);
  const SensorsConfig sc = defaultSensorsConfig(g);
  LidarSim north(exact(sc.lidar_north), 1);
  const DrumPose pose = poseAt(Vector3d(0.0, 0.0, 1.2));
  // NORTH lidar at y = 0.12 in the drum, core radius 0.08: looking -y the core is 0.04 away
  // (below range_min: no return), masked within asin(0.08 / 0.12) = 41.8 deg of -y.
  const int i_south = 180;  // angle -pi + 180 * 2pi/719 ~ -89.9 deg
  const double delta = north.angleOf(i_south) + M_PI / 2;
  EXPECT_NEAR(north.maskRange(i_south),
              0.12 * std::cos(delta) - std::sqrt(0.08 * 0.08 - std::pow(0.12 * std::sin(delta), 2)),
              1e-9);
  const double half = std::asin(0.08 / 0.12);
  for (int i = 0; i < north.size(); ++i)
  {
    const double off = std::abs(std::remainder(north.angleOf(i) + M_PI / 2, 2 * M_PI));
    if (off < half - 0.01)
    {
      EXPECT_TRUE(std::isinf(north.measure(i, pose, room, false))) << i;
    }
    else if (off > half + 0.01)
    {
      EXPECT_TRUE(std::isinf(north.maskRange(i))) << i;
    }
  }
  // Vertical lidar at x = 0.22 outside the drum (r = 0.20): looking back (-x) the drum is
  // 2 cm away; looking down it sees the floor 0.75 m below (B at 1.2, lidar at -0.45).
  LidarSim vertical(exact(sc.lidar_vertical), 1);
  EXPECT_NEAR(vertical.maskRange(0), 0.02, 1e-9);
  EXPECT_TRUE(std::isinf(vertical.measure(0, pose, room, false)));
  const int i_down = 180;
  const double a = vertical.angleOf(i_down);  // lidar y is the drum's z: down is -90 deg
  EXPECT_NEAR(vertical.measure(i_down, pose, room, false), 0.75 / -std::sin(a), 1e-6);
}

TEST(Lidar, VerticalLidarSeesTheHeap)
{
  const core::Geometry g = test::referenceGeometry();
  Room room(g, test::emptyRoom(), 1);
  HeightMap map(-1.0, -1.0, 1.0, 1.0, 0.01, 22.0);
  // A 30 cm column under the vertical lidar (world x = 0.22).
  map.addVolume(0.225, 0.005, 0.3 * 1e-4);
  room.attachHeightMap(&map);
  LidarSim vertical(exact(defaultSensorsConfig(g).lidar_vertical), 1);
  const DrumPose pose = poseAt(Vector3d(0.005, 0.005, 1.2));
  const int i_down = 180;
  const double a = vertical.angleOf(i_down);
  // The ray leaves (0.225, 0.005, 0.75) almost straight down and lands on top (z = 0.3).
  EXPECT_NEAR(vertical.measure(i_down, pose, room, false), 0.45 / -std::sin(a), 1e-6);
}

TEST(Lidar, DeterministicForASeedAndNoisy)
{
  const core::Geometry g = test::referenceGeometry();
  SensorsConfig c = defaultSensorsConfig(g);
  c.seed = 11;
  DrumSensors a(g, c), b(g, c);
  c.seed = 12;
  DrumSensors other(g, c);
  DrumKinematics kin;
  kin.pose = poseAt(Vector3d(0.2, 0.3, 1.1));
  for (auto* s : {&a, &b, &other})
  {
    for (int k = 0; k <= 120; ++k)
    {
      kin.time_s = k * 0.01;
      s->step(kin, 0.0, 0.01);
    }
  }
  const LaserScanData& sa = a.scan(kLidarNorth);
  const LaserScanData& sb = b.scan(kLidarNorth);
  const LaserScanData& so = other.scan(kLidarNorth);
  ASSERT_EQ(sa.ranges.size(), 720u);
  int differ = 0;
  double sq = 0.0;
  int n = 0;
  LidarSim clean(exact(c.lidar_north), 1);
  for (int i = 0; i < 720; ++i)
  {
    ASSERT_EQ(std::isinf(sa.ranges[i]), std::isinf(sb.ranges[i]));
    if (std::isfinite(sa.ranges[i]))
    {
      ASSERT_EQ(sa.ranges[i], sb.ranges[i]);
      const float r0 = clean.measure(i, kin.pose, a.room(), false);
      if (std::isfinite(r0))
      {
        const double sigma = std::hypot(0.002, 0.01 * r0);
        sq += std::pow((sa.ranges[i] - r0) / sigma, 2);
        ++n;
      }
    }
    differ += (sa.ranges[i] != so.ranges[i]) ? 1 : 0;
  }
  EXPECT_GT(differ, 300);
  // Normalised noise has unit variance (n ~ 600: +-15 %).
  EXPECT_NEAR(sq / n, 1.0, 0.15);
}
