// Height of B and fictive height from simulated vertical scans (truth known): exactness
// without noise (tilt included), no bias with the datasheet noise where the literal "5
// lowest points" is biased, a powder heap under part of the cone, bad inputs.
#include "cdpr_printer/estimation/height_estimator.h"
#include "cdpr_printer/sim/deposition.h"

#include <gtest/gtest.h>

#include "test_estimation_scan_sim.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;
using Eigen::Vector3d;

namespace
{
constexpr double kDeg = M_PI / 180.0;

HeightEstimator makeEstimator()
{
  const LidarEstimationConfig& c = test::shippedEstimationConfig();
  return HeightEstimator(test::referenceGeometry(), c.lidar, c.height_estimator);
}

LaserScan verticalScan(const sim::DrumPose& pose, const sim::Room& room, std::uint64_t seed,
                       bool noisy = true)
{
  return test::simulateScan(
      LidarId::kVertical, 0.0, [&](double) { return pose; }, room, seed, noisy);
}
}  // namespace

TEST(HeightEstimator, ExactWithoutNoiseAndTilted)
{
  const core::Geometry& g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 1);
  HeightEstimator h = makeEstimator();
  for (double z : {0.65, 1.0, 1.75})
  {
    for (double roll : {0.0, 3.0 * kDeg})
    {
      const sim::DrumPose pose = test::drumPose(Vector3d(0.2, -0.3, z), 0.4, roll, -2.0 * kDeg);
      const HeightResult r = h.estimate(verticalScan(pose, room, 1, false), test::gravityDrum(pose));
      ASSERT_TRUE(r.ok) << r.message;
      EXPECT_NEAR(r.z_m, z, 1e-5) << z << " " << roll;
      EXPECT_GT(r.floor_points, 15);
      EXPECT_DOUBLE_EQ(r.fictive_height_m, 0.0);
    }
  }
}

TEST(HeightEstimator, ASmallTiltErrorCancelsUnderB)
{
  // The gravity direction 0.3 deg off (an accelerometer bias): the floor line turns about B,
  // so its level under B is unchanged; the points' mean level would be 1.5 mm off.
  const core::Geometry& g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 1);
  HeightEstimatorConfig c = test::shippedEstimationConfig().height_estimator;
  c.extrapolate_under_b = true;
  HeightEstimator h(g, test::shippedEstimationConfig().lidar, c);
  const sim::DrumPose pose = test::drumPose(Vector3d(0.0, 0.0, 1.0), 0.0);
  const Vector3d wrong = Eigen::AngleAxisd(0.3 * kDeg, Vector3d::UnitY()) * test::gravityDrum(pose);
  const HeightResult r = h.estimate(verticalScan(pose, room, 1, false), wrong);
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_NEAR(r.z_m, 1.0, 2e-4);
  EXPECT_NEAR(std::abs(r.floor_slope), std::tan(0.3 * kDeg), 1e-4);
  // The level fit (default) moves by the tilt error times the floor points' distance from B.
  HeightEstimator level = makeEstimator();
  const HeightResult l = level.estimate(verticalScan(pose, room, 1, false), wrong);
  ASSERT_TRUE(l.ok) << l.message;
  EXPECT_GT(std::abs(l.z_m - 1.0), 0.5e-3);
  EXPECT_LT(std::abs(l.z_m - 1.0), 0.45 * std::tan(0.3 * kDeg));
}

TEST(HeightEstimator, UnbiasedWithTheDatasheetNoise)
{
  const core::Geometry& g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 1);
  HeightEstimator h = makeEstimator();
  const double z = 1.05;
  const sim::DrumPose pose = test::drumPose(Vector3d(-0.4, 0.7, z), 0.1, 0.5 * kDeg);
  double sum = 0.0, sum_sq = 0.0, worst = 0.0, naive_sum = 0.0;
  const int n = 40;
  for (int k = 0; k < n; ++k)
  {
    const LaserScan scan = verticalScan(pose, room, 1000 + k);
    const HeightResult r = h.estimate(scan, test::gravityDrum(pose));
    ASSERT_TRUE(r.ok) << r.message;
    const double e = r.z_m - z;
    sum += e;
    sum_sq += e * e;
    worst = std::max(worst, std::abs(e));
    // The literal recipe: the mean of the 5 lowest points of the cone.
    std::vector<SpacePoint> points;
    DropCounts drops;
    std::string why;
    ASSERT_TRUE(h.levelledPoints(scan, test::gravityDrum(pose), &points, &drops, &why));
    std::vector<double> zs;
    for (const SpacePoint& p : points)
    {
      if (p.off_axis_rad <= 20.0 * kDeg)
      {
        zs.push_back(p.p.z());
      }
    }
    std::sort(zs.begin(), zs.end());
    naive_sum += -(zs[0] + zs[1] + zs[2] + zs[3] + zs[4]) / 5.0 - z;
  }
  const double bias = sum / n, rms = std::sqrt(sum_sq / n);
  std::printf("B height, %d scans: bias %.2f mm, RMS %.2f mm, max %.2f mm; 5 lowest points: bias "
              "%.2f mm\n",
              n, bias * 1e3, rms * 1e3, worst * 1e3, naive_sum / n * 1e3);
  EXPECT_LT(std::abs(bias), 1.0e-3);
  EXPECT_LT(rms, 2.0e-3);
  EXPECT_LT(worst, 5e-3);
  EXPECT_GT(naive_sum / n, 5e-3);  // the 5 lowest sit ~1.5 sigma below the floor
}

TEST(HeightEstimator, PowderHeapUnderPartOfTheCone)
{
  const core::Geometry& g = test::referenceGeometry();
  sim::Room room(g, test::emptyRoom(), 1);
  sim::HeightMap map(-1.0, -1.0, 1.0, 1.0, 0.01, 22.0);
  // B at x = 0; the lidar at x = 0.22 sees the floor from x ~ 0.18 to 0.42 in its cone; a
  // 12 cm heap covers x 0.30-0.45.
  for (double x = 0.305; x < 0.45; x += 0.01)
  {
    for (double y = -0.095; y < 0.1; y += 0.01)
    {
      map.addVolume(x, y, 0.12 * 1e-4);
    }
  }
  room.attachHeightMap(&map);
  HeightEstimator h = makeEstimator();
  const sim::DrumPose pose = test::drumPose(Vector3d(0.0, 0.0, 1.0), 0.0);
  const HeightResult exact = h.estimate(verticalScan(pose, room, 1, false), test::gravityDrum(pose));
  ASSERT_TRUE(exact.ok) << exact.message;
  EXPECT_NEAR(exact.z_m, 1.0, 1e-4);
  EXPECT_NEAR(exact.fictive_height_m, 0.12, 1e-3);
  for (int k = 0; k < 10; ++k)
  {
    const HeightResult r = h.estimate(verticalScan(pose, room, 50 + k), test::gravityDrum(pose));
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_NEAR(r.z_m, 1.0, 5e-3) << k;
    EXPECT_NEAR(r.fictive_height_m, 0.12, 0.015) << k;
    EXPECT_GE(r.structure_points, 3);
  }
}

TEST(HeightEstimator, LowHeapOverMostOfTheCone)
{
  // A heap only ~4 noise sigmas high under most of the cone (what the valve lays in 40 s):
  // its flanks must not lift the floor. Mean and worst error over 30 noisy scans.
  const core::Geometry& g = test::referenceGeometry();
  sim::Room room(g, test::emptyRoom(), 1);
  sim::HeightMap map(-1.0, -1.0, 1.0, 1.0, 0.005, 22.0);
  const double cx = 0.30, radius = 0.075, top = 0.030;
  for (double x = cx - radius; x <= cx + radius; x += 0.005)
  {
    for (double y = -radius; y <= radius; y += 0.005)
    {
      const double h = top - std::hypot(x - cx, y) * std::tan(22.0 * kDeg);
      if (h > 0.0)
      {
        map.addVolume(x, y, h * 0.005 * 0.005);
      }
    }
  }
  room.attachHeightMap(&map);
  HeightEstimator h = makeEstimator();
  const sim::DrumPose pose = test::drumPose(Vector3d(0.0, 0.0, 1.0), 0.0);
  double sum = 0.0, worst = 0.0;
  const int n = 30;
  for (int k = 0; k < n; ++k)
  {
    const HeightResult r = h.estimate(verticalScan(pose, room, 300 + k), test::gravityDrum(pose));
    ASSERT_TRUE(r.ok) << r.message;
    sum += r.z_m - 1.0;
    worst = std::max(worst, std::abs(r.z_m - 1.0));
  }
  std::printf("low heap under the cone: z bias %.2f mm, worst %.2f mm\n", sum / n * 1e3,
              worst * 1e3);
  EXPECT_LT(std::abs(sum / n), 1.0e-3);
  EXPECT_LT(worst, 5e-3);
}

TEST(HeightEstimator, TheLaidTrackUnderTheWholeConeIsLeftOut)
{
  // Layer after layer B passes over its own ridge; when the scan plane lies along it, every
  // cone return is on the ridge and the lowest level is its top. Told where the track is, the
  // estimator leaves those returns out and takes the floor beside the track in the wide cone.
  const core::Geometry& g = test::referenceGeometry();
  sim::Room room(g, test::emptyRoom(), 1);
  sim::HeightMap map(-1.0, -1.0, 1.0, 1.0, 0.005, 22.0);
  const double top = 0.012, half_width = top / std::tan(22.0 * kDeg), x0 = 0.15, x1 = 0.45;
  for (double x = x0; x <= x1; x += 0.005)
  {
    for (double y = -half_width; y <= half_width; y += 0.005)
    {
      const double h = top - std::abs(y) * std::tan(22.0 * kDeg);
      if (h > 0.0)
      {
        map.addVolume(x, y, h * 0.005 * 0.005);
      }
    }
  }
  room.attachHeightMap(&map);
  HeightEstimator h = makeEstimator();
  const sim::DrumPose pose = test::drumPose(Vector3d(0.0, 0.0, 1.0), 0.0);
  // B at the origin, yaw 0: a levelled point is its world position relative to B. The cone
  // sees x 0.18-0.41 (the drum hides the rest), the wide cone out to 0.62.
  const NearKnownStructure near_track = [&](const SpacePoint& pt) {
    return pt.p.x() >= x0 - 0.04 && pt.p.x() <= x1 + 0.04 && std::abs(pt.p.y()) <= half_width + 0.02;
  };
  const HeightResult blind = h.estimate(verticalScan(pose, room, 1, false), test::gravityDrum(pose));
  ASSERT_TRUE(blind.ok) << blind.message;
  EXPECT_LT(blind.z_m - 1.0, -0.008) << "the ridge's top taken for the floor";
  const HeightResult exact =
      h.estimate(verticalScan(pose, room, 1, false), test::gravityDrum(pose), near_track);
  ASSERT_TRUE(exact.ok) << exact.message;
  EXPECT_TRUE(exact.wide_cone);
  EXPECT_GT(exact.excluded_points, 0);
  EXPECT_NEAR(exact.z_m, 1.0, 1e-4);
  double sum = 0.0;
  const int n = 20;
  for (int k = 0; k < n; ++k)
  {
    const HeightResult r =
        h.estimate(verticalScan(pose, room, 700 + k), test::gravityDrum(pose), near_track);
    ASSERT_TRUE(r.ok) << r.message;
    EXPECT_NEAR(r.z_m, 1.0, 8e-3) << k;
    sum += r.z_m - 1.0;
  }
  EXPECT_LT(std::abs(sum / n), 2e-3);
}

TEST(HeightEstimator, ATrackAlongTheWholeWideConeHidesTheFloor)
{
  const core::Geometry& g = test::referenceGeometry();
  sim::Room room(g, test::emptyRoom(), 1);
  HeightEstimator h = makeEstimator();
  const sim::DrumPose pose = test::drumPose(Vector3d(0.0, 0.0, 1.0), 0.0);
  const HeightResult r = h.estimate(verticalScan(pose, room, 1, false), test::gravityDrum(pose),
                                    [](const SpacePoint&) { return true; });
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("floor hidden by the laid track"), std::string::npos) << r.message;
}

TEST(HeightEstimator, BadInputsAreReported)
{
  const core::Geometry& g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 1);
  HeightEstimator h = makeEstimator();
  const sim::DrumPose pose = test::drumPose(Vector3d(0.0, 0.0, 1.0), 0.0);
  LaserScan scan = verticalScan(pose, room, 1);
  scan.lidar = LidarId::kNorth;
  HeightResult r = h.estimate(scan, test::gravityDrum(pose));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("not the vertical lidar"), std::string::npos) << r.message;
  scan.lidar = LidarId::kVertical;
  std::fill(scan.ranges.begin(), scan.ranges.end(), std::numeric_limits<float>::infinity());
  r = h.estimate(scan, test::gravityDrum(pose));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("floor not found"), std::string::npos) << r.message;
  EXPECT_EQ(r.drops.no_return, scan.size());
  r = h.estimate(verticalScan(pose, room, 1), Vector3d(NAN, 0.0, -1.0));
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.message.find("gravity"), std::string::npos) << r.message;
}
