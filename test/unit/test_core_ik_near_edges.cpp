// IK of the robot where B crosses a diagonal of the axes' rectangle (the printing path does,
// many times per layer): a triplet with B on its edge degenerates (its third cable carries
// nothing and hangs in an ever longer loop), but the other triplets still hold B and must be
// given. Before, B within ~0.05 mm of the diagonal made the whole IK fail.
#include "cdpr_printer/core/ik.h"

#include <gtest/gtest.h>

#include "test_support.h"

namespace cdpr_printer
{
namespace core
{
TEST(IkNearTripletEdges, CrossingADiagonalAlwaysGivesTheClearTriplet)
{
  const KinematicsModel m = KinematicsModel::fromGeometry(test::referenceGeometry());
  const Eigen::Vector3d a0 = m.axis_points[0], a2 = m.axis_points[2];
  const double x = 0.3;
  // The diagonal from axis 0 to axis 2 at this x.
  const double y_diagonal = a0.y() + (x - a0.x()) * (a2.y() - a0.y()) / (a2.x() - a0.x());
  const Triplet clear{{1, 2, 3}};
  ASSERT_TRUE(tripletHorizontallyFeasible(m, Eigen::Vector3d(x, y_diagonal, 1.1), clear, 0.1));
  int points = 0;
  for (double dy = -1e-3; dy <= 1e-3; dy += 1e-5)
  {
    const Eigen::Vector3d b(x, y_diagonal + dy, 1.1);
    const IkResult ik = solveIk(m, b, 35.0);
    ASSERT_TRUE(ik.ok()) << "dy = " << dy << ": " << ik.message;
    bool has_clear = false;
    for (int s = 0; s < ik.count; ++s)
    {
      has_clear = has_clear || ik.solutions[s].taut == clear;
      for (const CableState& c : ik.solutions[s].cables)
      {
        EXPECT_GT(c.fx_n, 0.0) << "dy = " << dy;
        EXPECT_GT(c.l0_m, 0.0) << "dy = " << dy;
      }
    }
    EXPECT_TRUE(has_clear) << "dy = " << dy;
    ++points;
  }
  EXPECT_GE(points, 200);
}

}  // namespace core
}  // namespace cdpr_printer
