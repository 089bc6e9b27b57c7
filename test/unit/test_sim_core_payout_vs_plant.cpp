// The core's pay-out (unstrained cable from the winch to B: what the encoders measure, through
// the drum radius) against the plant's own pay-out, from its independent chain model, for the
// same free spans over random poses, loads and slackness. The only modelling difference is
// known: the core neglects the stretch of the cable on the pulley wheel (r (pi - alpha) T / EA,
// < 0.1 mm); everything else must agree to the plant's discretisation.
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/core/kinematics.h"
#include "cdpr_printer/sim/equilibrium.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

namespace cdpr_printer
{
namespace
{
sim::ChainConfig plantChain()
{
  sim::ChainConfig c = test::shippedPlantConfig().chain;
  c.segments = 64;
  return c;
}
}  // namespace

TEST(CorePayoutVsPlant, AgreesOverRandomPoses)
{
  const core::Geometry& geometry = test::referenceGeometry();
  const core::KinematicsModel m = core::KinematicsModel::fromGeometry(geometry);
  sim::EquilibriumSolver plant(geometry, plantChain());
  sim::EquilibriumSolver plant_from_payouts(geometry, plantChain());
  std::mt19937 rng(20240611);
  std::uniform_real_distribution<double> ux(m.workspace_min_m.x() + 0.05,
                                            m.workspace_max_m.x() - 0.05);
  std::uniform_real_distribution<double> uy(m.workspace_min_m.y() + 0.05,
                                            m.workspace_max_m.y() - 0.05);
  std::uniform_real_distribution<double> uz(m.workspace_min_m.z() + 0.05,
                                            m.workspace_max_m.z() - 0.05);
  std::uniform_real_distribution<double> umass(10.0, 60.0);
  std::uniform_real_distribution<double> uslack(0.0, 0.3);
  double max_difference = 0.0, max_after_wrap = 0.0, max_wrap_stretch = 0.0;
  int poses = 0;
  while (poses < 60)
  {
    const Eigen::Vector3d b(ux(rng), uy(rng), uz(rng));
    const double mass = umass(rng);
    const double slack = uslack(rng);
    const core::IkResult ik = core::solveIk(m, b, mass);
    ASSERT_TRUE(ik.ok()) << b.transpose() << ": " << ik.message;
    const core::TripletIkSolution& s = ik.solutions[std::uniform_int_distribution<int>(
        0, ik.count - 1)(rng)];
    core::CableArray l0{};
    int f = 0 + 1 + 2 + 3;
    for (int k = 0; k < 3; ++k)
    {
      l0[s.taut[k]] = s.cables[k].l0_m;
      f -= s.taut[k];
    }
    l0[f] = core::idealPulleyCable(core::cablePlane(m.axis_points[f], b), m.pulley_radius_m)
                .length_m +
            slack;

    // The controller's chain: FK of the free spans, then each cable's pay-out.
    const core::FkResult fk = core::solveFkFromPose(m, l0, mass, b);
    ASSERT_TRUE(fk.ok()) << b.transpose() << ": " << fk.message;
    plant.resetWarmStart();
    const sim::EquilibriumResult eq = plant.solveFreeSpans(l0, mass, b);
    ASSERT_TRUE(eq.ok()) << b.transpose() << ": " << eq.message;
    sim::CableArray plant_payouts{};
    for (int i = 0; i < core::kNumCables; ++i)
    {
      const core::CableState c =
          core::cableStateFromForces(m, i, fk.state.fx_n[i], fk.state.fz_n[i], l0[i]);
      const double plant_payout = plant.cable(i).payout_m;
      plant_payouts[i] = plant_payout;
      const double wrap_stretch = core::pulleyWrapLength(c.alpha_rad, m.pulley_radius_m) *
                                  c.tension_u_n / m.cable.axial_stiffness_n;
      const double difference = c.payout_m - plant_payout;
      // The chain's exit angle carries its discretisation (~1e-5 rad on a sagging slack
      // cable): the wraps differ by r times the angle difference.
      const double wrap_angle_difference =
          m.pulley_radius_m * (plant.cable(i).exit_angle_rad - c.alpha_rad);
      max_difference = std::max(max_difference, std::abs(difference));
      max_after_wrap =
          std::max(max_after_wrap, std::abs(difference - wrap_stretch - wrap_angle_difference));
      max_wrap_stretch = std::max(max_wrap_stretch, wrap_stretch);
      // The core counts the wrap unstretched: its pay-out is longer by the wrap's stretch.
      EXPECT_NEAR(difference, wrap_stretch + wrap_angle_difference, 1e-7)
          << "cable " << i << " at " << b.transpose() << ", mass " << mass << ", slack " << slack;
      EXPECT_LT(std::abs(wrap_angle_difference), 2e-6) << "cable " << i;
      EXPECT_LT(std::abs(difference), 1e-4) << "cable " << i << " at " << b.transpose();
      // Same exit angle on the wheel (it sets the wrap).
      EXPECT_NEAR(c.alpha_rad, plant.cable(i).exit_angle_rad, 1e-4) << "cable " << i;
    }
    // And back: the plant, given these pay-outs, finds the same free spans and pose.
    plant_from_payouts.resetWarmStart();
    const sim::EquilibriumResult back = plant_from_payouts.solvePayouts(plant_payouts, mass, b);
    ASSERT_TRUE(back.ok()) << back.message;
    EXPECT_LT((back.pose - fk.state.b_m).norm(), 1e-6);
    for (int i = 0; i < core::kNumCables; ++i)
    {
      EXPECT_NEAR(plant_from_payouts.cable(i).free_length_m, l0[i], 1e-6) << "cable " << i;
    }
    ++poses;
  }
  std::printf(
      "pay-out core - plant: max %.3g m; minus the wrap stretch (max %.3g m) and the chain's "
      "wrap angle: max %.3g m\n",
      max_difference, max_wrap_stretch, max_after_wrap);
}

}  // namespace cdpr_printer
