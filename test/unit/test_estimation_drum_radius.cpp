// Drum radius estimator: r = |dPayout / (2 pi dTheta)| as the least-squares slope over a
// window of fixes, the conditioning threshold, plausibility checks, fix noise, and the
// simulated winch's irregular coiling.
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

TEST(DrumRadius, ExactPayoutsGiveTheRadiusOnceTheFixesSpanEnough)
{
  DrumRadiusConfig c;
  c.initial_radius_m = 0.05;
  c.min_fixes = 2;
  c.max_relative_step = 1.0;
  DrumRadiusEstimator e(c);
  const double r_true = 0.0525;  // 5 % above the initial value
  auto fix = [&](double turns)
  { return e.addFix(same(turns), same(2.0 + 2.0 * M_PI * r_true * turns), kAll); };
  EXPECT_EQ(fix(0.0)[0], RadiusUpdate::kAnchored);
  // 0.2 turn = 6.3 cm of pay-out: below min_payout_change (10 cm), not used yet.
  EXPECT_EQ(fix(0.1)[0], RadiusUpdate::kTooSmall);
  EXPECT_EQ(fix(0.2)[0], RadiusUpdate::kTooSmall);
  EXPECT_EQ(e.radius(0), 0.05);
  EXPECT_EQ(fix(0.4)[0], RadiusUpdate::kUpdated);
  EXPECT_NEAR(e.radius(0), r_true, 1e-12);
  EXPECT_LT(e.sigma(0), 0.05 * 0.05);
  // Winding in (negative turns) measures the same radius.
  for (double t = 0.3; t > -2.0; t -= 0.1)
  {
    fix(t);
  }
  EXPECT_NEAR(e.radius(0), r_true, 1e-12);
  EXPECT_EQ(e.updates(0), 24);
}

TEST(DrumRadius, ImplausibleSlopesAreRejected)
{
  DrumRadiusConfig c;
  c.initial_radius_m = 0.05;
  c.min_fixes = 2;
  DrumRadiusEstimator e(c);
  e.addFix(same(0.0), same(2.0), kAll);
  // Cable paid out while the drum wound in: negative slope.
  EXPECT_EQ(e.addFix(same(0.5), same(2.0 - 0.15), kAll)[0], RadiusUpdate::kRejected);
  EXPECT_EQ(e.radius(0), 0.05);
  // A radius of 30 cm: outside the plausible range.
  DrumRadiusEstimator big(c);
  big.addFix(same(0.0), same(2.0), kAll);
  EXPECT_EQ(big.addFix(same(0.5), same(2.0 + 2.0 * M_PI * 0.3 * 0.5), kAll)[0],
            RadiusUpdate::kRejected);
  EXPECT_EQ(big.radius(0), 0.05);
  EXPECT_EQ(big.rejections(0), 1);
  // No pay-out for a cable: skipped, the others go on.
  std::array<bool, 4> known = kAll;
  known[2] = false;
  DrumRadiusEstimator f(c);
  f.addFix(same(0.0), same(2.0), kAll);
  const auto r = f.addFix(same(0.5), same(2.0 + M_PI * 0.05), known);
  EXPECT_EQ(r[2], RadiusUpdate::kNoPayout);
  EXPECT_EQ(r[1], RadiusUpdate::kUpdated);
  // Non-finite input never reaches the fit.
  core::CableArray bad = same(3.2);
  bad[1] = NAN;
  EXPECT_EQ(f.addFix(same(2.5), bad, kAll)[1], RadiusUpdate::kNoPayout);
  EXPECT_TRUE(std::isfinite(f.radius(1)));
  // Dropped fixes: the next one starts a new window.
  f.dropAnchors();
  EXPECT_EQ(f.addFix(same(3.0), same(4.0), kAll)[0], RadiusUpdate::kAnchored);
}

TEST(DrumRadius, NeedsEnoughFixesAndMovesAtMostOnePercentPerFix)
{
  DrumRadiusConfig c;
  c.initial_radius_m = 0.05;
  DrumRadiusEstimator e(c);
  const double r_true = 0.06;  // 20 % above
  double t = 0.0;
  auto fix = [&]
  {
    const auto r = e.addFix(same(t), same(2.0 + 2.0 * M_PI * r_true * t), kAll);
    t += 0.1;
    return r[0];
  };
  for (int i = 0; i < c.min_fixes - 1; ++i)
  {
    EXPECT_NE(fix(), RadiusUpdate::kUpdated) << i;  // too few fixes for a fit
  }
  for (int i = 0; i < 10; ++i)
  {
    EXPECT_EQ(fix(), RadiusUpdate::kUpdated);
  }
  // The fit says 0.06 at once; the radius moves there by at most 1 % per fix.
  EXPECT_NEAR(e.lastMeasurement(0), r_true, 1e-12);
  EXPECT_NEAR(e.radius(0), 0.05 * std::pow(1.01, 10), 1e-12);
  for (int i = 0; i < 10; ++i)
  {
    fix();
  }
  EXPECT_NEAR(e.radius(0), r_true, 1e-12);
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
  EXPECT_GT(e.updates(0), 150);
  // From 5 % wrong to within 2 % of the local radius everywhere on an irregular coil, with
  // 2 mm on every fix.
  EXPECT_LT(worst_late, 0.02);
}
