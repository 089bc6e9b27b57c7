// Exact ray / primitive intersections against hand-computed distances.
#include "cdpr_printer/sim/height_map.h"
#include "cdpr_printer/sim/ray_cast.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cdpr_printer::sim;
using Eigen::Vector3d;

TEST(RayCast, PlaneAtKnownDistanceAndAngle)
{
  // Plane x = 2 (normal +x), ray from the origin at 30 deg from the normal: t = 2 / cos 30.
  const double a = 30.0 * M_PI / 180.0;
  const Ray ray{Vector3d::Zero(), Vector3d(std::cos(a), std::sin(a), 0.0)};
  EXPECT_NEAR(intersectPlane(ray, Vector3d::UnitX(), 2.0, 100.0), 2.0 / std::cos(a), 1e-12);
  // Beyond t_max, or behind the ray: no hit.
  EXPECT_EQ(intersectPlane(ray, Vector3d::UnitX(), 2.0, 2.0), kNoHit);
  EXPECT_EQ(intersectPlane(ray, Vector3d::UnitX(), -2.0, 100.0), kNoHit);
}

TEST(RayCast, VerticalCylinderFromOutsideAndInside)
{
  // Cylinder r = 0.2 around (3, 0), z in [0, 1.75]; ray along +x at z = 1 from the origin
  // with a lateral offset 0.1: entry at x = 3 - sqrt(0.2^2 - 0.1^2).
  const Ray ray{Vector3d(0.0, 0.1, 1.0), Vector3d::UnitX()};
  Vector3d n;
  const double t =
      intersectCylinder(ray, Vector3d(3.0, 0.0, 0.0), Vector3d::UnitZ(), 0.2, 1.75, 100.0, &n);
  EXPECT_NEAR(t, 3.0 - std::sqrt(0.04 - 0.01), 1e-12);
  EXPECT_NEAR(n.x(), -std::sqrt(0.03) / 0.2, 1e-12);
  EXPECT_NEAR(n.y(), 0.5, 1e-12);
  // Over the top: no hit.
  const Ray high{Vector3d(0.0, 0.0, 1.8), Vector3d::UnitX()};
  EXPECT_EQ(intersectCylinder(high, Vector3d(3.0, 0.0, 0.0), Vector3d::UnitZ(), 0.2, 1.75, 100.0),
            kNoHit);
  // From the axis outwards: exit at the radius.
  const Ray inside{Vector3d(3.0, 0.0, 1.0), Vector3d::UnitY()};
  EXPECT_NEAR(
      intersectCylinder(inside, Vector3d(3.0, 0.0, 0.0), Vector3d::UnitZ(), 0.2, 1.75, 100.0), 0.2,
      1e-12);
  // Down onto the top cap at 45 deg: enters the cap at z = 1.75.
  const Vector3d d45 = Vector3d(1.0, 0.0, -1.0).normalized();
  const Ray onto_cap{Vector3d(3.0 - 0.25, 0.0, 1.75 + 0.25 - 0.1), d45};
  EXPECT_NEAR(
      intersectCylinder(onto_cap, Vector3d(3.0, 0.0, 0.0), Vector3d::UnitZ(), 0.2, 1.75, 100.0, &n),
      (0.25 - 0.1) * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(n.z(), 1.0, 1e-12);
}

TEST(RayCast, AxisAlignedBox)
{
  const Ray ray{Vector3d(0.0, 0.5, 0.5), Vector3d::UnitX()};
  Vector3d n;
  EXPECT_NEAR(intersectAabb(ray, Vector3d(1, 0, 0), Vector3d(2, 1, 1), 10.0, &n), 1.0, 1e-12);
  EXPECT_EQ(n, Vector3d(-1, 0, 0));
  EXPECT_EQ(intersectAabb(ray, Vector3d(1, 2, 0), Vector3d(2, 3, 1), 10.0), kNoHit);
}

TEST(RayCast, HeightMapColumn)
{
  // 1 cm cells over [0, 1]^2; one column of 10 cm at cell (50, 50) = [0.50, 0.51]^2.
  HeightMap map(0.0, 0.0, 1.0, 1.0, 0.01, 22.0);
  ASSERT_TRUE(map.addVolume(0.505, 0.505, 0.1 * 1e-4));
  EXPECT_NEAR(map.heightAt(0.505, 0.505), 0.1, 1e-12);
  // Straight down on its centre from z = 1: t = 0.9, normal up.
  RayHit hit = map.castRay(Ray{Vector3d(0.505, 0.505, 1.0), -Vector3d::UnitZ()}, 10.0);
  EXPECT_NEAR(hit.t, 0.9, 1e-12);
  EXPECT_EQ(hit.normal, Vector3d::UnitZ());
  // Horizontal at z = 0.05 from x = 0.2: hits the west face x = 0.50.
  hit = map.castRay(Ray{Vector3d(0.2, 0.503, 0.05), Vector3d::UnitX()}, 10.0);
  EXPECT_NEAR(hit.t, 0.30, 1e-12);
  EXPECT_EQ(hit.normal, Vector3d(-1, 0, 0));
  // Horizontal above it: nothing.
  hit = map.castRay(Ray{Vector3d(0.2, 0.503, 0.15), Vector3d::UnitX()}, 10.0);
  EXPECT_FALSE(hit.hit());
  // Descending at 45 deg along +x from (0.3, 0.503, 0.3): z = 0.3 - s; at x = 0.50 z = 0.1,
  // exactly the top edge; starting 1 mm higher it lands on the top at z = 0.1 (x = 0.501).
  hit = map.castRay(Ray{Vector3d(0.301, 0.503, 0.3), Vector3d(1, 0, -1).normalized()}, 10.0);
  EXPECT_NEAR(hit.t, 0.2 * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(hit.normal, Vector3d::UnitZ());
  // Same descent in -y direction missing the column (it passes x = 0.3 only): nothing.
  hit = map.castRay(Ray{Vector3d(0.3, 0.9, 0.3), Vector3d(0, -1, -1).normalized()}, 10.0);
  EXPECT_FALSE(hit.hit());
}
