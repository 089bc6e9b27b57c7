// Clustering and line fits on scans built by hand (walls as lines, a person as a circle,
// dropouts, the +-pi seam) and on simulated ones.
#include "cdpr_printer/estimation/lines.h"
#include "cdpr_printer/estimation/wall_localizer.h"
#include "cdpr_printer/estimation/scan.h"
#include "cdpr_printer/sim/noise.h"

#include <gtest/gtest.h>

#include "test_estimation_scan_sim.h"

#include <cmath>
#include <cstdio>
#include <limits>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;
using Eigen::Vector2d;

namespace
{
const float kInf = std::numeric_limits<float>::infinity();

struct Segment
{
  Vector2d a, b;
};
struct Circle
{
  Vector2d c;
  double r;
};

/// A hand-made scan from the origin (rplidar layout: 720 rays over [-pi, pi]): nearest hit
/// on the segments and circles, range noise sigma (0: exact).
LaserScan handScan(const std::vector<Segment>& segments, const std::vector<Circle>& circles,
                   double sigma = 0.0, std::uint64_t seed = 1)
{
  sim::NoiseRng rng(seed);
  LaserScan s;
  s.lidar = LidarId::kNorth;
  s.angle_min = -M_PI;
  s.angle_increment = 2.0 * M_PI / 719.0;
  s.range_min = 0.15;
  s.range_max = 12.0;
  for (int i = 0; i < 720; ++i)
  {
    const Vector2d u(std::cos(s.angle(i)), std::sin(s.angle(i)));
    double best = kInf;
    for (const Segment& seg : segments)
    {
      const Vector2d d = seg.b - seg.a;
      const double den = u.x() * d.y() - u.y() * d.x();
      if (std::abs(den) < 1e-12)
      {
        continue;
      }
      const double t = (seg.a.x() * d.y() - seg.a.y() * d.x()) / den;
      const double v = (seg.a.x() * u.y() - seg.a.y() * u.x()) / den;
      if (t > 0 && v >= 0 && v <= 1)
      {
        best = std::min(best, t);
      }
    }
    for (const Circle& c : circles)
    {
      const double b = u.dot(c.c);
      const double disc = b * b - (c.c.squaredNorm() - c.r * c.r);
      if (disc >= 0 && b - std::sqrt(disc) > 0)
      {
        best = std::min(best, b - std::sqrt(disc));
      }
    }
    const double noise = sigma > 0 ? rng.gaussian(sigma) : 0.0;
    s.ranges.push_back(std::isfinite(best) ? static_cast<float>(best + noise) : kInf);
  }
  return s;
}

std::vector<PlanarPoint> pointsOf(const LaserScan& scan)
{
  const core::Geometry& g = test::referenceGeometry();
  LidarModelConfig model;
  model.drum_exclusion_radius_m = 0.0;  // hand-made scans: no drum
  std::vector<PlanarPoint> points;
  DropCounts drops;
  preprocessHorizontal(scan, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), g.platform,
                       model, &points, &drops);
  return points;
}

std::vector<LineFit> linesOf(const LaserScan& scan, std::vector<Cluster>* clusters = nullptr)
{
  const std::vector<PlanarPoint> points = pointsOf(scan);
  std::vector<Cluster> c;
  std::vector<LineFit> lines;
  extractLines(points, scan.angle_increment, scan.size(), Vector2d::Zero(), scan.lidar,
               test::shippedEstimationConfig().wall_localizer, &c, &lines);
  if (clusters)
  {
    *clusters = c;
  }
  return lines;
}

const Segment kWestWall{{-2.0, -4.0}, {-2.0, 3.0}};
const Segment kNorthWall{{-2.0, 3.0}, {2.5, 3.0}};
}  // namespace

TEST(Lines, TotalLeastSquaresOfExactAndNoisyPoints)
{
  Moments2 m;
  const Vector2d n = Vector2d(1.0, 2.0).normalized();
  const Vector2d t(-n.y(), n.x());
  for (int k = 0; k < 50; ++k)
  {
    m.add(1.5 * n + (k * 0.04 - 1.0) * t);
  }
  const LineFit exact = lineFromMoments(m, Vector2d::Zero(), LidarId::kNorth);
  EXPECT_NEAR(exact.normal.dot(n), 1.0, 1e-12);
  EXPECT_NEAR(exact.offset, 1.5, 1e-12);
  EXPECT_NEAR(exact.variance, 0.0, 1e-12);
  EXPECT_NEAR(exact.length, 2.0, 0.05);
  // Seen from beyond the line, the normal turns round (it points away from the viewer).
  const LineFit other = lineFromMoments(m, 3.0 * n, LidarId::kNorth);
  EXPECT_NEAR(other.normal.dot(n), -1.0, 1e-12);

  sim::NoiseRng rng(4);
  Moments2 noisy;
  for (int k = 0; k < 4000; ++k)
  {
    noisy.add((1.5 + rng.gaussian(0.01)) * n + (k * 0.0005 - 1.0) * t);
  }
  const LineFit fit = lineFromMoments(noisy, Vector2d::Zero(), LidarId::kNorth);
  // Variance of the point-to-line distances = the noise variance (n = 4000: +-5 %).
  EXPECT_NEAR(fit.variance, 1e-4, 1e-5);
  EXPECT_NEAR(fit.offset, 1.5, 1e-3);
}

TEST(Lines, AWallAcrossTheSeamIsOneCluster)
{
  // From the origin the WEST wall x = -2 lies around the +-pi seam of the scan.
  for (double sigma : {0.0, 0.02})
  {
    std::vector<Cluster> clusters;
    const LaserScan scan = handScan({kWestWall}, {}, sigma, 3);
    const std::vector<LineFit> lines = linesOf(scan, &clusters);
    ASSERT_EQ(clusters.size(), 1u) << sigma;
    ASSERT_EQ(lines.size(), 1u) << sigma;
    // It holds the first and the last rays.
    const std::vector<PlanarPoint> points = pointsOf(scan);
    const Cluster& c = clusters[0];
    bool has_first = false, has_last = false;
    for (int j = 0; j < c.count; ++j)
    {
      const int index = points[(c.begin + j) % points.size()].index;
      has_first = has_first || index == 0;
      has_last = has_last || index == 719;
    }
    EXPECT_TRUE(has_first && has_last);
    EXPECT_NEAR(lines[0].normal.x(), -1.0, sigma > 0 ? 2e-3 : 1e-9);
    EXPECT_NEAR(lines[0].offset, 2.0, sigma > 0 ? 5e-3 : 1e-6);
  }
}

TEST(Lines, ACornerSplitsTwoWalls)
{
  for (double sigma : {0.0, 0.025})
  {
    const std::vector<LineFit> lines = linesOf(handScan({kWestWall, kNorthWall}, {}, sigma, 5));
    ASSERT_EQ(lines.size(), 2u) << sigma;
    int west = 0, north = 0;
    for (const LineFit& l : lines)
    {
      if (l.normal.x() < -0.999)
      {
        ++west;
        EXPECT_NEAR(l.offset, 2.0, sigma > 0 ? 6e-3 : 1e-6);
      }
      if (l.normal.y() > 0.999)
      {
        ++north;
        EXPECT_NEAR(l.offset, 3.0, sigma > 0 ? 6e-3 : 1e-6);
      }
    }
    EXPECT_EQ(west, 1) << sigma;
    EXPECT_EQ(north, 1) << sigma;
  }
}

TEST(Lines, APersonInFrontOfAWallDoesNotPullIt)
{
  // A visitor (radius 0.2 m) 0.3 m in front of the NORTH wall, right in the middle of it.
  for (double sigma : {0.0, 0.025})
  {
    const std::vector<LineFit> lines = linesOf(
        handScan({kWestWall, kNorthWall}, {Circle{Vector2d(0.3, 2.5), 0.2}}, sigma, 8));
    std::vector<LineFit> merged;
    mergeLines(lines, Vector2d::Zero(), test::shippedEstimationConfig().wall_localizer, &merged);
    int north = 0;
    for (const LineFit& l : merged)
    {
      if (l.normal.y() > 0.99)
      {
        ++north;
        EXPECT_NEAR(l.offset, 3.0, sigma > 0 ? 6e-3 : 1e-6) << sigma;
        EXPECT_NEAR(l.normal.y(), 1.0, 1e-3);
      }
    }
    EXPECT_EQ(north, 1) << sigma;
  }
}

TEST(Lines, DropoutsAreBridgedOrSplitThenMerged)
{
  LaserScan scan = handScan({kNorthWall}, {}, 0.0);
  // Two missing rays inside the wall: one cluster.
  scan.ranges[540] = scan.ranges[541] = kInf;
  std::vector<Cluster> clusters;
  EXPECT_EQ(linesOf(scan, &clusters).size(), 1u);
  EXPECT_EQ(clusters.size(), 1u);
  // Ten: two clusters, the same wall; merging makes it one line with all points.
  for (int i = 530; i < 550; ++i)
  {
    scan.ranges[i] = std::numeric_limits<float>::quiet_NaN();
  }
  const std::vector<LineFit> lines = linesOf(scan, &clusters);
  ASSERT_EQ(lines.size(), 2u);
  std::vector<LineFit> merged;
  mergeLines(lines, Vector2d::Zero(), test::shippedEstimationConfig().wall_localizer, &merged);
  ASSERT_EQ(merged.size(), 1u);
  EXPECT_EQ(merged[0].points, lines[0].points + lines[1].points);
  EXPECT_EQ(merged[0].scans, 2);
  EXPECT_NEAR(merged[0].offset, 3.0, 1e-6);
}

TEST(Lines, SimulatedScanOfTheRoomGivesItsWalls)
{
  // The NORTH lidar of the reference drum at the middle of the workspace: WEST (across the
  // seam), NORTH, EAST.
  const core::Geometry& g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 1);
  const sim::DrumPose pose = test::drumPose(Eigen::Vector3d(0.2, 0.3, 1.0), 0.0);
  const LaserScan scan = test::simulateScan(
      LidarId::kNorth, 0.0, [&](double) { return pose; }, room, 12);
  std::vector<PlanarPoint> points;
  DropCounts drops;
  preprocessHorizontal(scan, g.platform.lidar_north.position_m, Eigen::Matrix3d::Identity(),
                       g.platform, test::shippedEstimationConfig().lidar, &points, &drops);
  EXPECT_GT(drops.on_drum + drops.no_return, 100);  // the drum core hides the view south
  std::vector<Cluster> clusters;
  std::vector<LineFit> lines;
  extractLines(points, scan.angle_increment, scan.size(), Vector2d(0.0, 0.12), LidarId::kNorth,
               test::shippedEstimationConfig().wall_localizer, &clusters, &lines);
  int west = 0, east = 0, north = 0;
  for (const LineFit& l : lines)
  {
    // Levelled frame = world turned by the yaw (0) and moved to B.
    const double world_offset = l.offset + l.normal.dot(pose.b_world.head<2>());
    if (l.normal.x() < -0.99)
    {
      ++west;
      EXPECT_NEAR(world_offset, 2.60, 0.01);
    }
    else if (l.normal.x() > 0.99)
    {
      ++east;
    }
    else if (l.normal.y() > 0.99)
    {
      ++north;
      EXPECT_NEAR(world_offset, 3.15, 0.01);
    }
  }
  EXPECT_EQ(west, 1);
  EXPECT_GE(east, 1);  // the window's recess may split it
  EXPECT_EQ(north, 1);
}

TEST(WallLocalizer, AnyScanDensityFindsTheWalls)
{
  // The same room scanned with 720 to 8000 rays per turn, perfect and with the datasheet
  // noise: the corner test looks at a fixed angle, not a fixed count of points (at 14 points,
  // above ~1750 rays the three points of the test were too close to tell a corner).
  const core::Geometry& g = test::referenceGeometry();
  const LidarEstimationConfig& c = test::shippedEstimationConfig();
  WallLocalizer localizer(g, c.lidar, c.wall_localizer);
  const sim::Room room(g, test::emptyRoom(), 1);
  const sim::DrumPose pose = test::drumPose(Eigen::Vector3d(-0.4, 0.7, 1.2), 3.0 * M_PI / 180.0,
                                            0.3 * M_PI / 180.0, -0.2 * M_PI / 180.0);
  for (int rays : {720, 1440, 2160, 4000, 8000})
  {
    for (bool noisy : {false, true})
    {
      std::vector<LaserScan> scans;
      for (int k = 0; k < 3; ++k)
      {
        for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
        {
          scans.push_back(test::simulateScan(
              id, k * 1.0, [&](double) { return pose; }, room, 40 + 7 * k + static_cast<int>(id),
              noisy, rays));
        }
      }
      std::vector<ScanInput> inputs;
      for (const LaserScan& s : scans)
      {
        inputs.push_back(ScanInput{&s, test::gravityDrum(pose)});
      }
      const LocalizeResult r = localizer.localize(inputs, LocalizeOptions());
      ASSERT_TRUE(r.ok) << rays << " rays, noisy " << noisy << ": " << r.message;
      const Candidate& best = r.candidates.front();
      EXPECT_EQ(best.c.wall, Wall::kNorth) << rays;
      EXPECT_TRUE(best.d.wall == Wall::kWest || best.d.wall == Wall::kEast) << rays;
      const double error = std::hypot(best.pose.x + 0.4, best.pose.y - 0.7);
      EXPECT_LT(error, noisy ? 0.008 : 1e-4) << rays << " rays, noisy " << noisy;
      EXPECT_LT(std::abs(best.pose.yaw - test::yawOf(pose)), 0.2 * M_PI / 180.0) << rays;
      std::printf("%5d rays, %s: (x, y) error %.3f mm\n", rays, noisy ? "noisy  " : "perfect",
                  error * 1e3);
    }
  }
}

TEST(WallLocalizer, TheOldStrideInPointsIsRefusedWithItsReplacement)
{
  try
  {
    loadLidarEstimationConfigString("wall_localizer:\n  alignment_stride: 14\n", "old.yaml");
    ADD_FAILURE() << "alignment_stride accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.key(), "wall_localizer.alignment_stride");
    EXPECT_NE(e.reason().find("alignment_angle_deg"), std::string::npos) << e.what();
  }
  EXPECT_NEAR(loadLidarEstimationConfigString("wall_localizer:\n  alignment_angle_deg: 3.5\n",
                                              "new.yaml")
                  .wall_localizer.alignment_angle_rad,
              3.5 * M_PI / 180.0, 1e-12);
}
