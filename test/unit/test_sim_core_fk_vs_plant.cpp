// The controller's forward kinematics (core: Irvine catenaries, certified Newton) against the
// plant's independent chain equilibrium (sim: tension-only chains, energy minimised by NLopt)
// for the same four free spans, over the workspace: from all four cables taut (the fourth 1 or
// 2 mm shorter than its ideal tangent length, statically indeterminate) to a fourth cable
// 30 cm slack.
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/sim/equilibrium.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cdpr_printer
{
namespace
{
using core::CableArray;
using core::FkResult;
using core::IkResult;
using core::KinematicsModel;
using core::Triplet;

int missingCable(const Triplet& t)
{
  int m = 0;
  while (m == t[0] || m == t[1] || m == t[2])
  {
    ++m;
  }
  return m;
}

/// L0 of the first IK triplet at b; the fourth cable gets its ideal (straight, tangent to the
/// wheel) length plus `slack`: from taut (slack 0: it takes a share of the load) to slack.
bool lengthsFor(const KinematicsModel& m, const Eigen::Vector3d& b, double mass, double slack,
                CableArray* l0, Triplet* taut)
{
  const IkResult ik = core::solveIk(m, b, mass);
  if (!ik.ok())
  {
    return false;
  }
  const core::TripletIkSolution& s = ik.solutions[0];
  *taut = s.taut;
  for (int k = 0; k < 3; ++k)
  {
    (*l0)[s.taut[k]] = s.cables[k].l0_m;
  }
  const int f = missingCable(s.taut);
  (*l0)[f] = core::idealPulleyCable(core::cablePlane(m.axis_points[f], b), m.pulley_radius_m)
                 .length_m +
             slack;
  return true;
}

// 64 segments: the chain's discretisation moves B by ~1e-8 m (second order; ~1e-7 m at 20),
// and the plant stops at 1e-7 m on U and 1e-6 N on B (~1e-8 m at ~1e5 N/m stiffness).
constexpr int kPlantSegments = 64;

sim::ChainConfig plantChain()
{
  sim::ChainConfig c = test::shippedPlantConfig().chain;
  c.segments = kPlantSegments;
  return c;
}
}  // namespace

TEST(CoreFkVsPlant, RoundTripsOverTheWorkspaceFromTautToSlack)
{
  const KinematicsModel m = KinematicsModel::fromGeometry(test::referenceGeometry());
  sim::EquilibriumSolver plant(test::referenceGeometry(), plantChain());
  const double mass = 35.0;
  int cases = 0;
  int four_taut = 0;
  double max_pose_error = 0.0;
  for (double x = -1.79; x <= 1.8; x += 0.895)
  {
    for (double y = -1.79; y <= 2.2; y += 0.995)
    {
      for (double z = 0.61; z <= 1.8; z += 0.59)
      {
        for (double slack : {-0.002, -0.001, 0.0, 0.02, 0.1, 0.3})
        {
          const Eigen::Vector3d b(x, y, z);
          CableArray l0;
          Triplet taut;
          ASSERT_TRUE(lengthsFor(m, b, mass, slack, &l0, &taut)) << b.transpose();
          // Guess 3 cm off in every axis (5.2 cm away).
          const Eigen::Vector3d guess = b + Eigen::Vector3d(0.03, -0.03, 0.03);
          const FkResult fk = core::solveFkFromPose(m, l0, mass, guess);
          ASSERT_TRUE(fk.ok()) << b.transpose() << " slack " << slack << ": " << fk.message;
          EXPECT_TRUE(fk.certificate.certified);

          plant.resetWarmStart();
          const sim::EquilibriumResult eq = plant.solveFreeSpans(l0, mass, guess);
          ASSERT_TRUE(eq.ok()) << b.transpose() << " slack " << slack << ": " << eq.message;
          const double error = (fk.state.b_m - eq.pose).norm();
          max_pose_error = std::max(max_pose_error, error);
          EXPECT_LT(error, 1e-6) << b.transpose() << " slack " << slack;
          // The certified box holds the plant's B up to the plant's own discretisation.
          EXPECT_LE((fk.state.b_m - eq.pose).lpNorm<Eigen::Infinity>(),
                    fk.certificate.radius_m + 1e-6);

          // Same forces on B, cable by cable: taut cables to 0.1 % (the chain's sag
          // discretisation), a slack cable's few newtons to 0.05 N.
          for (int i = 0; i < core::kNumCables; ++i)
          {
            const Eigen::Vector2d f_plant = plant.cable(i).force_plane;
            const double t = std::hypot(fk.state.fx_n[i], fk.state.fz_n[i]);
            EXPECT_NEAR(fk.state.fx_n[i], f_plant.x(), 1e-3 * t + 0.05)
                << i << " " << b.transpose();
            EXPECT_NEAR(fk.state.fz_n[i], f_plant.y(), 1e-3 * t + 0.05)
                << i << " " << b.transpose();
          }
          // The least loaded cable is the same in both models when it is really slack.
          if (slack >= 0.02)
          {
            EXPECT_EQ(fk.slack_cable, missingCable(taut)) << b.transpose() << " slack " << slack;
            EXPECT_TRUE(plant.cable(fk.slack_cable).slack) << b.transpose() << " slack " << slack;
          }
          else if (slack < 0.0)
          {
            // Shorter than its straight length, the fourth cable takes a real share of the
            // load: four taut cables, statically indeterminate (elasticity decides), or, near
            // a diagonal, another cable lets go instead.
            int taut_in_plant = 0;
            for (int i = 0; i < core::kNumCables; ++i)
            {
              taut_in_plant += plant.cable(i).slack ? 0 : 1;
            }
            four_taut += taut_in_plant == 4 ? 1 : 0;
          }
          ++cases;
        }
      }
    }
  }
  // Of the 150 shortened cases, ~100 have four taut cables in the plant.
  EXPECT_GE(four_taut, 75);
  std::printf("max |B_fk - B_plant| = %.3g m over %d cases; %d of the 150 with the "
              "fourth cable 1-2 mm short have four taut cables\n",
              max_pose_error, cases, four_taut);
}

}  // namespace cdpr_printer
