// The 10 ms chain's kinematics allocate nothing: IK of all triplets, warm-started certified
// FK and the inverse Jacobian run with the global allocator counted, while B moves along a
// path (new lengths every cycle) and the slack cable changes.
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/core/kinematics.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <vector>

#include "allocation_counter.h"
#include "test_support.h"

using cdpr_printer::test::g_allocations;
using cdpr_printer::test::g_counting;

namespace cdpr_printer
{
namespace core
{
namespace
{
/// L0 for B on the path: the IK's first triplet, the fourth cable `slack_m` longer than its
/// ideal length. Which cable is slack follows the IK: it changes where B crosses a diagonal
/// of the axes' rectangle.
bool lengthsOnPath(const KinematicsModel& model, const Eigen::Vector3d& b, double mass,
                   double slack_m, CableArray* l0, int* slack_cable)
{
  const IkResult ik = solveIk(model, b, mass);
  if (!ik.ok())
  {
    return false;
  }
  const TripletIkSolution& sol = ik.solutions[0];
  int slack = 0 + 1 + 2 + 3;
  for (int k = 0; k < 3; ++k)
  {
    (*l0)[sol.taut[k]] = sol.cables[k].l0_m;
    slack -= sol.taut[k];
  }
  (*l0)[slack] =
      idealPulleyCable(cablePlane(model.axis_points[slack], b), model.pulley_radius_m).length_m +
      slack_m;
  *slack_cable = slack;
  return true;
}

TEST(NoAllocation, IkFkAndJacobianOfThe10msChainWhileBMoves)
{
  const KinematicsModel model = KinematicsModel::fromGeometry(test::referenceGeometry());
  const double mass = 35.0;
  // 4 s at 3 cm/s along y, across the diagonal from axis 0 to axis 2 (y = -0.194 at x = 0.3):
  // the slack cable hands over on the way, and its slack varies between 1 and 5 cm.
  const Eigen::Vector3d start(0.3, -0.25, 1.1);
  const Eigen::Vector3d velocity(0.0, 0.03, 0.002);
  const double dt = 0.01;
  const int cycles = 400;
  auto slack_at = [](double t) { return 0.03 + 0.02 * std::sin(2.0 * M_PI * 0.7 * t); };

  CableArray l0{};
  int slack_cable = -1;
  ASSERT_TRUE(lengthsOnPath(model, start, mass, slack_at(0.0), &l0, &slack_cable));
  FkResult fk = solveFkFromPose(model, l0, mass, start + Eigen::Vector3d(0.01, -0.01, 0.01));
  ASSERT_TRUE(fk.ok()) << fk.message;
  const Eigen::Vector3d b_first = fk.state.b_m;
  const int first_slack = fk.slack_cable;

  int failures = 0, slack_changes = 0, ik_failures = 0, fallbacks = 0;
  double max_error_m = 0.0, min_l0_change_m = 1e9;
  g_allocations = 0;
  g_counting = true;
  for (int cycle = 1; cycle <= cycles; ++cycle)
  {
    const double t = cycle * dt;
    const Eigen::Vector3d bk = start + t * velocity;
    const CableArray l0_before = l0;
    int slack_k = -1;
    if (!lengthsOnPath(model, bk, mass, slack_at(t), &l0, &slack_k))
    {
      g_counting = false;
      ADD_FAILURE() << "IK at " << bk.transpose() << ": " << solveIk(model, bk, mass).message;
      g_counting = true;
      ++ik_failures;
      continue;
    }
    double change = 0.0;
    for (int i = 0; i < kNumCables; ++i)
    {
      change = std::max(change, std::abs(l0[i] - l0_before[i]));
    }
    min_l0_change_m = std::min(min_l0_change_m, change);
    const FkResult fk_k = solveFk(model, l0, mass, fk.state);
    const Eigen::Matrix<double, kNumCables, 3> jinv = inverseJacobian(model, fk_k.state);
    (void)jinv;
    if (!fk_k.ok())
    {
      ++failures;
      continue;
    }
    fallbacks += fk_k.method == FkMethod::kNewton ? 0 : 1;
    slack_changes += fk_k.slack_cable != fk.slack_cable ? 1 : 0;
    // The slack cable pulls B by millimetres at most.
    max_error_m = std::max(max_error_m, (fk_k.state.b_m - bk).norm());
    fk = fk_k;
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_EQ(ik_failures, 0);
  EXPECT_EQ(failures, 0);
  // The path did what it is for: B travelled 12 cm, every cycle changed the lengths (the
  // warm start never re-solved the same L0), and the slack cable changed.
  EXPECT_GT((fk.state.b_m - b_first).norm(), 0.11);
  EXPECT_GT(min_l0_change_m, 1e-5);
  EXPECT_GE(slack_changes, 1);
  EXPECT_NE(fk.slack_cable, first_slack);
  EXPECT_LT(max_error_m, 5e-3);
  std::printf("%d cycles, %d slack changes, %d non-plain-Newton solves, max |B - B_path| %.2g m\n",
              cycles, slack_changes, fallbacks, max_error_m);

  // The counter itself works: a vector allocates.
  g_counting = true;
  std::vector<double>* probe = new std::vector<double>(16, 1.0);
  g_counting = false;
  EXPECT_GE(g_allocations.load(), 2);
  delete probe;
}
}  // namespace
}  // namespace core
}  // namespace cdpr_printer
