// The 10 ms chain's kinematics allocate nothing: IK of all triplets, warm-started certified
// FK and the inverse Jacobian run with the global allocator counted.
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/core/kinematics.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "test_support.h"

namespace
{
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

void* operator new(std::size_t size)
{
  if (g_counting)
  {
    ++g_allocations;
  }
  if (void* p = std::malloc(size == 0 ? 1 : size))
  {
    return p;
  }
  throw std::bad_alloc();
}

void operator delete(void* p) noexcept
{
  std::free(p);
}

void operator delete(void* p, std::size_t) noexcept
{
  std::free(p);
}

namespace cdpr_printer
{
namespace core
{
namespace
{
TEST(NoAllocation, IkFkAndJacobianOfThe10msChain)
{
  const KinematicsModel model = KinematicsModel::fromGeometry(test::referenceGeometry());
  const double mass = 35.0;
  const Eigen::Vector3d b(0.4, 0.6, 1.1);
  const IkResult ik = solveIk(model, b, mass);
  ASSERT_TRUE(ik.ok()) << ik.message;
  CableArray l0{};
  const TripletIkSolution& sol = ik.solutions[0];
  int slack = 0 + 1 + 2 + 3;
  for (int k = 0; k < 3; ++k)
  {
    l0[sol.taut[k]] = sol.cables[k].l0_m;
    slack -= sol.taut[k];
  }
  l0[slack] = (b - model.axis_points[slack]).norm() + 0.05;
  FkResult fk = solveFkFromPose(model, l0, mass, b + Eigen::Vector3d(0.01, -0.01, 0.01));
  ASSERT_TRUE(fk.ok()) << fk.message;

  g_allocations = 0;
  g_counting = true;
  // Ten cycles of the chain: B moves 0.3 mm per cycle.
  for (int cycle = 0; cycle < 10; ++cycle)
  {
    const Eigen::Vector3d bk = b + cycle * Eigen::Vector3d(0.0003, 0.0, 0.0);
    const IkResult ik_k = solveIk(model, bk, mass);
    const FkResult fk_k = solveFk(model, l0, mass, fk.state);
    const Eigen::Matrix<double, kNumCables, 3> jinv = inverseJacobian(model, fk_k.state);
    fk = fk_k;
    (void)ik_k;
    (void)jinv;
  }
  g_counting = false;
  EXPECT_TRUE(fk.ok()) << fk.message;
  EXPECT_EQ(g_allocations.load(), 0);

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
