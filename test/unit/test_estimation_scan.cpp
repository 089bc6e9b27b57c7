// Scan preprocessing and the lidar estimators' configuration: dropped rays counted per
// reason, levelling from the gravity direction, ray times of a clockwise head, the loaders.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/scan.h"
#include "cdpr_printer/estimation/gravity_history.h"
#include "cdpr_printer/estimation/motion_history.h"

#include <gtest/gtest.h>

#include "test_estimation_scan_sim.h"

#include <cmath>
#include <limits>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;
using Eigen::Vector3d;

namespace
{
constexpr double kDeg = M_PI / 180.0;
const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();
}  // namespace

TEST(Scan, LevellingRotationMatchesTheDrumAttitude)
{
  for (double yaw : {0.0, 0.3, -2.0})
  {
    for (double roll : {0.0, 2.0 * kDeg, -5.0 * kDeg})
    {
      for (double pitch : {0.0, 3.0 * kDeg})
      {
        const sim::DrumPose pose = test::drumPose(Vector3d(0, 0, 1), yaw, roll, pitch);
        Eigen::Matrix3d level;
        std::string why;
        ASSERT_TRUE(levellingRotation(test::gravityDrum(pose) * 9.81, 20.0, &level, &why)) << why;
        // world = Rz(yaw) * level * drum, for every drum vector.
        const Eigen::Matrix3d rz(Eigen::AngleAxisd(test::yawOf(pose), Vector3d::UnitZ()));
        const Eigen::Matrix3d drum_to_world = pose.drum_to_world.toRotationMatrix();
        EXPECT_LT((rz * level - drum_to_world).norm(), 1e-12);
      }
    }
  }
  Eigen::Matrix3d level;
  std::string why;
  EXPECT_FALSE(levellingRotation(Vector3d(0, 0, 0), 20.0, &level, &why));
  EXPECT_NE(why.find("non-zero"), std::string::npos);
  EXPECT_FALSE(levellingRotation(Vector3d(NAN, 0, -1), 20.0, &level, &why));
  EXPECT_FALSE(levellingRotation(Vector3d(std::sin(25 * kDeg), 0, -std::cos(25 * kDeg)), 20.0,
                                 &level, &why));
  EXPECT_NE(why.find("25.0 deg from the drum axis (limit 20.0 deg)"), std::string::npos) << why;
  // Gravity pointing up the drum axis: the IMU (or its sign) is wrong.
  EXPECT_FALSE(levellingRotation(Vector3d(0, 0, 1), 20.0, &level, &why));
}

TEST(Scan, DroppedRaysAreCountedPerReason)
{
  const core::Geometry& g = test::referenceGeometry();
  LidarModelConfig model;
  LaserScan scan;
  scan.lidar = LidarId::kNorth;
  scan.angle_min = -M_PI / 2;  // looking -y first: the drum core is there
  scan.angle_increment = 0.01;
  scan.range_min = 0.15;
  scan.range_max = 12.0;
  // Ray 0 looks straight at the drum axis from the NORTH lidar (0.12 m away): 0.20 m is
  // behind the axis, on the drum.
  scan.ranges = {0.20f, kNaN, kInf, 0.0f, -kInf, 0.1f, 12.5f, 3.0f, 2.0f};
  std::vector<PlanarPoint> points;
  DropCounts drops;
  preprocessHorizontal(scan, g.platform.lidar_north.position_m, Eigen::Matrix3d::Identity(),
                       g.platform, model, &points, &drops);
  EXPECT_EQ(drops.on_drum, 1);
  EXPECT_EQ(drops.no_return, 4);
  EXPECT_EQ(drops.below_min, 1);
  EXPECT_EQ(drops.above_max, 1);
  EXPECT_EQ(drops.total(), 7);
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[0].index, 7);
  const double a = scan.angle(7);
  EXPECT_NEAR(points[0].q.x(), 3.0 * std::cos(a), 1e-6);
  EXPECT_NEAR(points[0].q.y(), 0.12 + 3.0 * std::sin(a), 1e-6);
  EXPECT_NEAR(points[0].z_m, -0.30, 1e-12);
  EXPECT_NEAR(points[0].sigma_m, std::hypot(0.002, 0.03), 1e-12);
  // A scan's own limits are tighter than the model's: both apply.
  scan.range_max = 2.5;
  DropCounts d2;
  preprocessHorizontal(scan, g.platform.lidar_north.position_m, Eigen::Matrix3d::Identity(),
                       g.platform, model, &points, &d2);
  EXPECT_EQ(d2.above_max, 2);
}

TEST(Scan, TiltCorrectedPointsLieOnTheWalls)
{
  // Noiseless simulated scan of a tilted drum: every levelled point, turned by the yaw and
  // moved to B, is on a wall plane (or the floor/ceiling for none of them: horizontal lidar).
  const core::Geometry& g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 1);
  const sim::DrumPose pose = test::drumPose(Vector3d(0.5, -0.4, 1.3), 0.05, 4 * kDeg, -3 * kDeg);
  const LaserScan scan = test::simulateScan(
      LidarId::kSouth, 0.0, [&](double) { return pose; }, room, 1, false);
  Eigen::Matrix3d level;
  std::string why;
  ASSERT_TRUE(levellingRotation(test::gravityDrum(pose), 20.0, &level, &why));
  std::vector<PlanarPoint> points;
  DropCounts drops;
  preprocessHorizontal(scan, g.platform.lidar_south.position_m, level, g.platform,
                       LidarModelConfig(), &points, &drops);
  ASSERT_GT(points.size(), 300u);
  const double yaw = test::yawOf(pose);
  int on_wall = 0, checked = 0;
  for (const PlanarPoint& p : points)
  {
    // Far rays of the tilted scan plane reach the floor of the open SOUTH side.
    if (p.range_m > 6.0)
    {
      continue;
    }
    ++checked;
    const Eigen::Vector2d w =
        pose.b_world.head<2>() + Eigen::Rotation2Dd(yaw).toRotationMatrix() * p.q;
    double best = 1e9;
    for (const core::WallPlane* plane : {&g.walls.west, &g.walls.east, &g.walls.north})
    {
      best = std::min(best, std::abs(plane->signedDistance(Vector3d(w.x(), w.y(), 0.0))));
    }
    // The EAST window's recess.
    best = std::min(best, std::abs(g.walls.east.signedDistance(Vector3d(w.x(), w.y(), 0.0)) +
                                   g.walls.east_window.depth_m));
    on_wall += best < 1e-5 ? 1 : 0;
  }
  // Every other return is a wall or the window's recess (a ray may hit the recess's side).
  EXPECT_GT(checked, 300);
  EXPECT_GE(on_wall, checked - 2);
}

TEST(Scan, RayTimesOfAClockwiseHead)
{
  LaserScan scan;
  scan.ranges.assign(720, 1.0f);
  scan.stamp_s = 10.0;
  setRayTimes(1.0 / 719.0, true, &scan);
  EXPECT_DOUBLE_EQ(scan.rayTime(719), 10.0);
  EXPECT_NEAR(scan.rayTime(0), 11.0, 1e-6);
  setRayTimes(1.0 / 719.0, false, &scan);
  EXPECT_DOUBLE_EQ(scan.rayTime(0), 10.0);
  EXPECT_NEAR(scan.rayTime(719), 11.0, 1e-6);
  LidarId id;
  EXPECT_TRUE(parseLidarName("vertical", &id));
  EXPECT_EQ(id, LidarId::kVertical);
  EXPECT_FALSE(parseLidarName("North", &id));
}

TEST(EstimationConfig, ShippedFileLoads)
{
  const LidarEstimationConfig& c = test::shippedEstimationConfig();
  EXPECT_NEAR(c.wall_localizer.yaw_range_rad[0], -15.0 * kDeg, 1e-12);
  EXPECT_EQ(c.wall_localizer.scans_per_fix, 3);
  EXPECT_NEAR(c.height_estimator.cone_half_angle_rad, 20.0 * kDeg, 1e-12);
  EXPECT_DOUBLE_EQ(c.structure.period_s, 2.0);
  EXPECT_DOUBLE_EQ(c.lidar.range_sigma_rel, 0.01);
  // Sections of the other estimators may sit in the same file: not ours to check.
  const LidarEstimationConfig other =
      loadLidarEstimationConfigString("slack_detector: {any: 1}\n", "e.yaml");
  EXPECT_DOUBLE_EQ(other.structure.period_s, 2.0);
}

TEST(EstimationConfig, EverySectionOfTheFileIsRead)
{
  // Reading one section must not replace the file's root with it: the shipped file's values
  // that differ from the defaults are read, and a bad value in a later section is refused.
  // (Before, every section after `lidar` was silently left at its defaults.)
  const LidarEstimationConfig& c = test::shippedEstimationConfig();
  EXPECT_EQ(c.height_estimator.min_floor_points, 20);
  EXPECT_NE(c.height_estimator.min_floor_points, HeightEstimatorConfig().min_floor_points);
  EXPECT_DOUBLE_EQ(c.structure.z_range_m[0], -0.03);
  EXPECT_NE(c.structure.z_range_m[0], StructureConfig().z_range_m[0]);
  const LidarEstimationConfig read = loadLidarEstimationConfigString(
      "lidar: {range_sigma_abs: 0.003}\nwall_localizer: {scans_per_fix: 5}\n"
      "height_estimator: {min_floor_points: 12}\nstructure: {period: 4.0}\n",
      "e.yaml");
  EXPECT_DOUBLE_EQ(read.lidar.range_sigma_abs_m, 0.003);
  EXPECT_EQ(read.wall_localizer.scans_per_fix, 5);
  EXPECT_EQ(read.height_estimator.min_floor_points, 12);
  EXPECT_DOUBLE_EQ(read.structure.period_s, 4.0);
  try
  {
    loadLidarEstimationConfigString(
        "lidar: {range_sigma_abs: 0.003}\nstructure: {voxel_size: 0}\n", "e.yaml");
    ADD_FAILURE() << "a bad value in the second section was accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.key(), "structure.voxel_size") << e.what();
  }
}

TEST(EstimationConfig, BadValuesNameFileKeyValueAndReason)
{
  struct Case
  {
    const char* yaml;
    const char* key;
    const char* value;
    const char* reason;
  };
  const Case cases[] = {
      {"wall_localizer: {yaw_range_deg: [10, -10]}", "wall_localizer.yaw_range_deg", "[10, -10]",
       "min < max"},
      {"wall_localizer: {yaw_range_deg: [-200, 10]}", "wall_localizer.yaw_range_deg", "[-200, 10]",
       "within [-180, 180]"},
      {"wall_localizer: {scans_per_fix: 0}", "wall_localizer.scans_per_fix", "0", "integer"},
      {"wall_localizer: {max_gap: -1}", "wall_localizer.max_gap", "-1", "> 0"},
      {"wall_localizer: {max_gap: .nan}", "wall_localizer.max_gap", ".nan", "finite"},
      {"wall_localizer: {max_gapp: 0.1}", "wall_localizer.max_gapp", "0.1", "unknown key"},
      {"wall_localizer: {confirm_max_distance: \"far\"}", "wall_localizer.confirm_max_distance",
       "far", "number"},
      {"lidar: {range: [0.5, 0.1]}", "lidar.range", "[0.5, 0.1]", "min < max"},
      {"lidar: {range_sigma_rel: 2}", "lidar.range_sigma_rel", "2", "<= 0.2"},
      {"height_estimator: {cone_half_angle_deg: 90}", "height_estimator.cone_half_angle_deg", "90",
       "must be in [1,"},
      {"height_estimator: {min_floor_points: 2.5}", "height_estimator.min_floor_points", "2.5",
       "integer"},
      {"height_estimator: {min_floor_points: 1}", "height_estimator.min_floor_points", "1",
       "integer in [2,"},
      {"structure: {voxel_size: 0}", "structure.voxel_size", "0", "must be in [0.001,"},
      {"structure: {track_revisit_time: 0}", "structure.track_revisit_time", "0", "must be in [1,"},
      {"height_estimator: {wide_cone_half_angle_deg: 10}",
       "height_estimator.wide_cone_half_angle_deg", "10", "narrower than cone_half_angle_deg"},
      {"lidar: {level_at_start: -1}", "lidar.level_at_start", "-1", "must be in [0,"},
      {"structure: 3", "structure", "3", "map"},
      {"structure: {height_map_cell: 0.05}", "structure.height_map_cell", "0.05", "must be in [0.002, 0.02]"},
      {"structure: {height_map_returns: 2.5}", "structure.height_map_returns", "2.5", "integer"},
      {"structure: {height_map_returns: 4, height_map_min_returns: 5}", "structure.height_map_min_returns",
       "5", "integer in [1, 4]"},
  };
  for (const Case& c : cases)
  {
    try
    {
      loadLidarEstimationConfigString(c.yaml, "est.yaml");
      ADD_FAILURE() << c.yaml << " was accepted";
    }
    catch (const core::ConfigError& e)
    {
      EXPECT_EQ(e.file(), "est.yaml") << c.yaml;
      EXPECT_EQ(e.key(), c.key) << c.yaml << ": " << e.what();
      EXPECT_EQ(e.value(), c.value) << c.yaml << ": " << e.what();
      EXPECT_NE(e.reason().find(c.reason), std::string::npos) << c.yaml << ": " << e.what();
    }
  }
}

TEST(ScanHistory, GravityMeanOverAScan)
{
  GravityHistory h(4);
  EXPECT_FALSE(h.mean(0.0, 1.0, nullptr));
  EXPECT_TRUE(h.add(0.0, Vector3d(0, 0, -9.8)));
  EXPECT_TRUE(h.add(0.5, Vector3d(0.1, 0, -1)));
  EXPECT_FALSE(h.add(0.4, Vector3d(0, 0, -1)));  // out of order
  EXPECT_FALSE(h.add(0.6, Vector3d(0, 0, 0)));
  EXPECT_FALSE(h.add(0.6, Vector3d(NAN, 0, -1)));
  Vector3d g;
  ASSERT_TRUE(h.mean(0.0, 1.0, &g));
  EXPECT_NEAR(g.norm(), 1.0, 1e-12);
  const Vector3d expected =
      (Vector3d(0, 0, -1) + Vector3d(0.1, 0, -1).normalized()).normalized();  // mean direction
  EXPECT_NEAR((g - expected).norm(), 0.0, 1e-12);
  // No sample inside: the latest before.
  ASSERT_TRUE(h.mean(0.7, 2.0, &g));
  EXPECT_NEAR(g.x(), 0.1 / std::sqrt(1.01), 1e-12);
  // Capacity 4: the oldest samples go.
  for (int k = 1; k <= 4; ++k)
  {
    h.add(1.0 + k, Vector3d(0, 0.2, -1));
  }
  EXPECT_EQ(h.size(), 4u);
  EXPECT_FALSE(h.mean(-1.0, 0.9, &g));
  ASSERT_TRUE(h.mean(0.0, 10.0, &g));
  EXPECT_NEAR((g - Vector3d(0, 0.2, -1).normalized()).norm(), 0.0, 1e-12);
}

TEST(ScanHistory, LevellingAtRestRemovesTheAccelerometersBias)
{
  // The drum hangs plumb at rest; the accelerometer reads it 3 mrad off (its bias). Levelled
  // over the first 2 s, a later sample of the plumb drum reads plumb and a true 10 mrad tilt
  // reads 10 mrad; before levelling the samples are kept as measured.
  const Vector3d bias_dir = Vector3d(0.003, -0.002, -1.0).normalized();
  GravityHistory h(512);
  h.levelAtStart(2.0);
  for (int k = 0; k <= 200; ++k)
  {
    ASSERT_TRUE(h.add(0.01 * k, bias_dir));
  }
  EXPECT_FALSE(h.levelled());
  Vector3d g;
  ASSERT_TRUE(h.mean(0.0, 2.0, &g));
  EXPECT_NEAR((g - bias_dir).norm(), 0.0, 1e-12);
  ASSERT_TRUE(h.add(2.05, bias_dir));
  EXPECT_TRUE(h.levelled());
  EXPECT_NEAR(h.levelledTilt(), std::acos(-bias_dir.z()), 1e-9);
  ASSERT_TRUE(h.mean(2.04, 2.06, &g));
  EXPECT_NEAR((g - Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
  // A real tilt of 10 mrad about the drum's y axis, measured with the same bias.
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.01, Vector3d::UnitY()).toRotationMatrix();
  const Eigen::Matrix3d bias =
      Eigen::Quaterniond::FromTwoVectors(Vector3d(0, 0, -1), bias_dir).toRotationMatrix();
  ASSERT_TRUE(h.add(3.0, bias * tilt.transpose() * Vector3d(0, 0, -1)));
  ASSERT_TRUE(h.mean(2.9, 3.1, &g));
  EXPECT_NEAR(std::acos(-g.z()), 0.01, 1e-6);
  // Off: as measured.
  GravityHistory raw(8);
  raw.levelAtStart(0.0);
  ASSERT_TRUE(raw.add(0.0, bias_dir));
  ASSERT_TRUE(raw.add(5.0, bias_dir));
  ASSERT_TRUE(raw.mean(4.0, 6.0, &g));
  EXPECT_FALSE(raw.levelled());
  EXPECT_NEAR((g - bias_dir).norm(), 0.0, 1e-12);
}

TEST(ScanHistory, LevellingFollowsAWalkingBias)
{
  // The accelerometer's bias walks 2 mrad in an hour; the drum stays plumb. Levelled once, the
  // drum reads 2 mrad tilted at the end; following the mean over 600 s, a small lag only.
  for (const double tau : {0.0, 600.0})
  {
    GravityHistory h(64);
    h.levelAtStart(2.0, tau);
    Vector3d g;
    for (int k = 0; k <= 36000; ++k)
    {
      const double t = 0.1 * k;
      const double bias = 0.002 * t / 3600.0;
      ASSERT_TRUE(h.add(t, Vector3d(bias, 0.0, -1.0)));
    }
    ASSERT_TRUE(h.mean(3599.0, 3600.0, &g));
    const double tilt = std::atan2(std::hypot(g.x(), g.y()), -g.z());
    if (tau == 0.0)
    {
      EXPECT_NEAR(tilt, 0.002, 1e-4);
    }
    else
    {
      EXPECT_LT(tilt, 0.0004);  // the lag: bias rate x tau = 0.33 mrad
    }
  }
}

TEST(ScanHistory, MotionInterpolatesWithinItsSpan)
{
  MotionHistory m(3);
  DrumMotionSample s;
  EXPECT_FALSE(m.at(0.0, &s));
  EXPECT_TRUE(m.add(0.0, Vector3d(0, 0, 1)));
  EXPECT_TRUE(m.add(1.0, Vector3d(1, 0, 1)));
  EXPECT_FALSE(m.add(1.0, Vector3d(5, 0, 1)));  // not after the last
  EXPECT_FALSE(m.add(2.0, Vector3d(NAN, 0, 1)));
  ASSERT_TRUE(m.at(0.25, &s));
  EXPECT_NEAR(s.b_world.x(), 0.25, 1e-12);
  ASSERT_TRUE(m.at(1.2, &s));  // extrapolated within the limit
  EXPECT_NEAR(s.b_world.x(), 1.2, 1e-12);
  EXPECT_FALSE(m.at(1.6, &s));
  EXPECT_FALSE(m.at(-0.6, &s));
  m.add(2.0, Vector3d(1, 2, 1));
  m.add(3.0, Vector3d(1, 4, 1));  // capacity 3: t = 0 is gone
  EXPECT_EQ(m.size(), 3u);
  EXPECT_FALSE(m.at(0.25, &s));
  ASSERT_TRUE(m.at(2.5, &s));
  EXPECT_NEAR(s.b_world.y(), 3.0, 1e-12);
  ASSERT_TRUE(m.at(1.5, &s));
  EXPECT_NEAR(s.b_world.y(), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(m.latestTime(), 3.0);
}
