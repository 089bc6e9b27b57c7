// Drum radius estimator: r = |dPayout / (2 pi dTheta)| between fixes, the conditioning
// threshold, plausibility checks, the filter against fix noise, and the simulated winch's
// irregular coiling.
#include "cdpr_printer/estimation/drum_radius_estimator.h"
#include "cdpr_printer/sim/winch_drum.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <random>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;

namespace
{
const std::array<bool, 4> kAll{true, true, true, true};

core::CableArray same(double v)
{
  return core::CableArray{v, v, v, v};
}
}  // namespace

TEST(DrumRadius, ExactPayoutsGiveTheRadiusAndSmallTurnsAreIgnored)
{
  DrumRadiusConfig c;
  c.initial_radius_m = 0.05;
  DrumRadiusEstimator e(c);
  const double r_true = 0.0525;  // 5 % above the initial value
  auto fix = [&](double turns)
  { return e.addFix(same(turns), same(2.0 + 2.0 * M_PI * r_true * turns), kAll); };
  EXPECT_EQ(fix(0.0)[0], RadiusUpdate::kAnchored);
  // 0.1 turn = 3.3 cm of pay-out: below min_payout_change (8 cm), not used yet.
  EXPECT_EQ(fix(0.1)[0], RadiusUpdate::kTooSmall);
  EXPECT_EQ(e.radius(0), 0.05);
  EXPECT_EQ(fix(0.4)[0], RadiusUpdate::kUpdated);
  EXPECT_NEAR(e.lastMeasurement(0), r_true, 1e-12);
  for (double t = 0.8; t < 8.0; t += 0.4)
  {
    fix(t);
  }
  EXPECT_NEAR(e.radius(0), r_true, 2e-4);
  EXPECT_LT(e.sigma(0), 0.05 * 0.05);
  // Winding in (negative turns) measures the same radius.
  for (double t = 7.6; t > 0.0; t -= 0.4)
  {
    fix(t);
  }
  EXPECT_NEAR(e.radius(0), r_true, 2e-4);
}

TEST(DrumRadius, ImplausibleMeasurementsAreRejected)
{
  DrumRadiusConfig c;
  c.initial_radius_m = 0.05;
  DrumRadiusEstimator e(c);
  e.addFix(same(0.0), same(2.0), kAll);
  // Cable paid out while the drum wound in: wrong sign.
  EXPECT_EQ(e.addFix(same(0.5), same(2.0 - 0.15), kAll)[0], RadiusUpdate::kRejected);
  // A radius of 20 cm: outside the plausible range.
  EXPECT_EQ(e.addFix(same(1.0), same(1.85 + 2.0 * M_PI * 0.2 * 0.5), kAll)[0],
            RadiusUpdate::kRejected);
  EXPECT_EQ(e.radius(0), 0.05);
  EXPECT_EQ(e.rejections(0), 2);
  // No pay-out for a cable: its chain of fixes restarts.
  std::array<bool, 4> known = kAll;
  known[2] = false;
  EXPECT_EQ(e.addFix(same(1.5), same(3.0), known)[2], RadiusUpdate::kNoPayout);
  EXPECT_EQ(e.addFix(same(2.0), same(3.1), kAll)[2], RadiusUpdate::kAnchored);
  // Non-finite input never reaches the filter.
  core::CableArray bad = same(3.2);
  bad[1] = NAN;
  EXPECT_EQ(e.addFix(same(2.5), bad, kAll)[1], RadiusUpdate::kNoPayout);
  EXPECT_TRUE(std::isfinite(e.radius(1)));
}

TEST(DrumRadius, FiltersFixNoiseOnTheSimulatedIrregularDrum)
{
  const core::Geometry& g = test::referenceGeometry();
  const sim::PlantConfig plant = test::shippedPlantConfig();
  sim::WinchDrum drum(g.winch, g.cable.diameter_m, plant.coiling, 11);
  ASSERT_TRUE(drum.setReference(0.0, 7.0));
  DrumRadiusConfig c;
  c.initial_radius_m = 1.05 * drum.effectiveRadius(0.0);  // 5 % wrong
  DrumRadiusEstimator e(c);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.002);  // the lidar's 2 mm on the pay-out
  const double reduction = g.winch.reduction;
  double worst_late = 0.0;
  // The winch goes back and forth over +-0.4 m of pay-out, a fix every second (3 cm/s).
  for (int k = 0; k <= 400; ++k)
  {
    const double payout_true = 7.0 + 0.4 * std::sin(2.0 * M_PI * k / 80.0);
    const double motor = drum.motorAngleForPayout(payout_true);
    const double turns = motor * reduction / (2.0 * M_PI);
    core::CableArray p = same(payout_true + noise(rng));
    e.addFix(same(turns), p, kAll);
    if (k > 200)
    {
      // The estimate is a mean over the last pair of fixes; the drum's true radius changes
      // along the pay-out (layers): compare with the local mean over +-5 cm.
      const double m1 = drum.motorAngleForPayout(payout_true - 0.05);
      const double m2 = drum.motorAngleForPayout(payout_true + 0.05);
      const double local = 0.1 / (std::abs(m2 - m1) * reduction);
      worst_late = std::max(worst_late, std::abs(e.radius(0) - local) / local);
    }
  }
  EXPECT_GT(e.updates(0), 50);
  // From 5 % wrong to within 3 % of the local radius everywhere on an irregular coil.
  EXPECT_LT(worst_late, 0.03);
}
