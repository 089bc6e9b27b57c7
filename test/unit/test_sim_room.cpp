// The room as the lidars see it: wall planes of the reference geometry, the EAST window
// recess, the floor, the open south side, people and the light barrier.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/deposition.h"
#include "cdpr_printer/sim/room.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>

using namespace cdpr_printer;
using namespace cdpr_printer::sim;
using Eigen::Vector3d;

namespace
{
}  // namespace

TEST(Room, NorthWallRangeAtAnAngle)
{
  const Room room(test::referenceGeometry(), test::emptyRoom(), 1);
  // NORTH: 0.0025 x - y = -3.15 (file values). From (x0, y0) at azimuth th from +x:
  // t = (3.15 + 0.0025 x0 - y0) / (sin th - 0.0025 cos th).
  const double x0 = 0.3, y0 = 0.62;
  for (double th_deg : {90.0, 70.0, 110.0})
  {
    const double th = th_deg * M_PI / 180.0;
    const RayHit hit =
        room.castRay(Ray{Vector3d(x0, y0, 1.0), Vector3d(std::cos(th), std::sin(th), 0.0)}, 12.0);
    EXPECT_EQ(hit.surface, Surface::kWallNorth) << th_deg;
    EXPECT_NEAR(hit.t, (3.15 + 0.0025 * x0 - y0) / (std::sin(th) - 0.0025 * std::cos(th)), 1e-9);
  }
}

TEST(Room, EastWindowRecessAndJamb)
{
  const Room room(test::referenceGeometry(), test::emptyRoom(), 1);
  // EAST: -x + 0.002 y = -2.62; the recess back is 5 cm (along the unit normal) behind.
  const double norm = std::sqrt(1.0 + 0.002 * 0.002);
  RayHit hit = room.castRay(Ray{Vector3d(0.0, 0.2, 1.5), Vector3d::UnitX()}, 12.0);
  EXPECT_EQ(hit.surface, Surface::kWindowRecess);
  EXPECT_NEAR(hit.t, 2.62 + 0.002 * 0.2 + 0.05 * norm, 1e-9);
  // Below the window (z = 1.0): the wall itself.
  hit = room.castRay(Ray{Vector3d(0.0, 0.2, 1.0), Vector3d::UnitX()}, 12.0);
  EXPECT_EQ(hit.surface, Surface::kWallEast);
  EXPECT_NEAR(hit.t, 2.62 + 0.002 * 0.2, 1e-9);
  // Aiming at y = 0.895 on the wall plane from y0 = 0.4 (slope 0.19): the ray enters the
  // opening, gains 0.0094 in y over the 5 cm depth and meets the north jamb y = 0.90 before
  // the back: t = (0.90 - y0) / sin(a).
  const double y0 = 0.40;
  const double a = std::atan2(0.895 - y0, 2.62 + 0.002 * 0.895);
  hit = room.castRay(Ray{Vector3d(0.0, y0, 1.5), Vector3d(std::cos(a), std::sin(a), 0.0)}, 12.0);
  EXPECT_EQ(hit.surface, Surface::kWindowRecess);
  EXPECT_NEAR(hit.t, (0.90 - y0) / std::sin(a), 1e-9);
  EXPECT_NEAR(hit.normal.y(), -1.0, 1e-12);
}

TEST(Room, FloorCeilingOpenSouthAndHeap)
{
  core::Geometry g = test::referenceGeometry();
  Room room(g, test::emptyRoom(), 1);
  const Vector3d o(0.0, 0.0, 1.0);
  RayHit hit = room.castRay(Ray{o, Vector3d(1, 0, -1).normalized()}, 12.0);
  EXPECT_EQ(hit.surface, Surface::kFloor);
  EXPECT_NEAR(hit.t, std::sqrt(2.0), 1e-12);
  hit = room.castRay(Ray{o, Vector3d::UnitZ()}, 12.0);
  EXPECT_EQ(hit.surface, Surface::kCeiling);
  EXPECT_NEAR(hit.t, 3.6, 1e-12);
  // South: walls end at y = -7, nothing within 12 m.
  hit = room.castRay(Ray{o, -Vector3d::UnitY()}, 12.0);
  EXPECT_FALSE(hit.hit());
  // A heap under B: 20 cm column straight below.
  HeightMap map(-1.0, -1.0, 1.0, 1.0, 0.01, 22.0);
  map.addVolume(0.005, 0.005, 0.2 * 1e-4);
  room.attachHeightMap(&map);
  hit = room.castRay(Ray{Vector3d(0.005, 0.005, 1.0), -Vector3d::UnitZ()}, 12.0);
  EXPECT_EQ(hit.surface, Surface::kHeap);
  EXPECT_NEAR(hit.t, 0.8, 1e-12);
}

TEST(Room, IntruderSeenAndTriggersTheBarrier)
{
  RoomConfig c = test::emptyRoom();
  c.intrusions.push_back(Intrusion{10.0, 4.0, 0.0, 0.8});
  Room room(test::referenceGeometry(), c, 7);
  // Path: y from -2.9 (zone edge) to barrier + depth = -1.5 and back over 4 s. The cylinder
  // (r 0.2) cuts the barrier plane y = -2.3 while its centre is within [-2.5, -2.1]:
  // s = (y + 2.9) / 1.4 in [0.2857, 0.5714], i.e. t - 10 in [0.571, 1.143] and [2.857, 3.429].
  room.step(0.0);
  EXPECT_FALSE(room.lightBarrierInterrupted());
  room.step(10.3);
  EXPECT_FALSE(room.lightBarrierInterrupted());
  room.step(10.8);
  EXPECT_TRUE(room.lightBarrierInterrupted());
  room.step(12.0);  // deepest point y = -1.5
  EXPECT_FALSE(room.lightBarrierInterrupted());
  const RayHit hit = room.castRay(Ray{Vector3d(0.0, 0.0, 1.0), -Vector3d::UnitY()}, 12.0);
  EXPECT_EQ(hit.surface, Surface::kPerson);
  EXPECT_NEAR(hit.t, 1.5 - 0.2, 1e-9);
  room.step(13.0);
  EXPECT_TRUE(room.lightBarrierInterrupted());
  room.step(14.5);
  EXPECT_FALSE(room.lightBarrierInterrupted());
  EXPECT_EQ(room.lightBarrierInterruptions(), 2u);
  // Requested at run time.
  room.requestIntrusion(Intrusion{15.0, 2.0, -1.0, 0.5});
  room.step(15.5);
  EXPECT_TRUE(room.lightBarrierInterrupted());
  EXPECT_EQ(room.lightBarrierInterruptions(), 3u);
}

TEST(Room, VisitorsStayInThePublicZoneDeterministically)
{
  RoomConfig c;
  c.people_count = 6;
  Room a(test::referenceGeometry(), c, 3), b(test::referenceGeometry(), c, 3),
      other(test::referenceGeometry(), c, 4);
  bool differs = false;
  for (int k = 0; k <= 60000; ++k)  // 10 min at 100 Hz
  {
    const double t = k * 0.01;
    a.step(t);
    b.step(t);
    other.step(t);
    ASSERT_FALSE(a.lightBarrierInterrupted()) << t;
    for (std::size_t p = 0; p < a.people().size(); ++p)
    {
      const Eigen::Vector2d& q = a.people()[p].position;
      ASSERT_EQ(q, b.people()[p].position);
      ASSERT_GE(q.x(), c.public_x_m[0] - 1e-12);
      ASSERT_LE(q.x(), c.public_x_m[1] + 1e-12);
      ASSERT_GE(q.y(), c.public_y_m[0] - 1e-12);
      ASSERT_LE(q.y(), c.public_y_m[1] + 1e-12);
      differs = differs || q != other.people()[p].position;
    }
  }
  EXPECT_TRUE(differs);
}
