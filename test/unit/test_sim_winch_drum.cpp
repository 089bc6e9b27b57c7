// Winch drum with irregular coiling: hand-computed regular coiling, monotonic and invertible
// pay-out, and a radius that varies by several percent over the workspace's pay-out range.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/plant_config.h"
#include "cdpr_printer/sim/winch_drum.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

using cdpr_printer::sim::CoilingConfig;
using cdpr_printer::sim::WinchDrum;

namespace
{
const cdpr_printer::core::Geometry& geometry()
{
  static const cdpr_printer::core::Geometry g =
      cdpr_printer::core::loadGeometryFile(std::string(CDPR_REFERENCE_DIR) + "/geometry.yaml");
  return g;
}

CoilingConfig shippedCoiling()
{
  return cdpr_printer::sim::loadPlantConfigFile(std::string(CDPR_CONFIG_DIR) + "/sim/plant.yaml",
                                                geometry())
      .coiling;
}
}  // namespace

// No randomness, full layers, no bulge, pitch = one diameter: layer k has 20 turns (60 mm / 3 mm)
// at radius 30 + 1.5 + 3k mm. One full first layer holds 20 * 2 pi * 31.5 mm = 3.958 m.
TEST(SimWinchDrum, RegularCoilingMatchesHandComputation)
{
  CoilingConfig c;
  c.cable_length_m = 20.0;
  c.layer_fill = 1.0;
  c.layer_turns_spread = 0.0;
  c.layer_pitch_factor = 1.0;
  c.layer_pitch_spread = 0.0;
  c.layer_bulge_max = 0.0;
  c.climb_turns = 1.0;
  WinchDrum drum(geometry().winch, 0.003, c, 7);
  EXPECT_NEAR(drum.radiusAtWoundAngle(2.0 * M_PI * 5.0), 0.0315, 1e-12);
  EXPECT_NEAR(drum.radiusAtWoundAngle(2.0 * M_PI * 25.0), 0.0345, 1e-12);
  // 19 flat turns, then one turn climbing linearly from 31.5 to 34.5 mm (mean 33 mm).
  const double first_layer = 2.0 * M_PI * (19.0 * 0.0315 + 0.033);
  EXPECT_NEAR(drum.coiledLength(2.0 * M_PI * 20.0), first_layer, 1e-12);
  // Inverse of the coiled length.
  EXPECT_NEAR(drum.woundAngleForCoiledLength(first_layer), 2.0 * M_PI * 20.0, 1e-9);
}

// Pay-out strictly increasing with the motor angle, inverse exact, radius = d payout/d angle.
TEST(SimWinchDrum, PayoutIsMonotonicAndInvertible)
{
  WinchDrum drum(geometry().winch, geometry().cable.diameter_m, shippedCoiling(), 11);
  ASSERT_TRUE(drum.setReference(0.0, 5.0));
  EXPECT_NEAR(drum.payout(0.0), 5.0, 1e-12);
  const double red = geometry().winch.reduction;
  // Motor angle range for pay-outs 2..12 m, sampled every ~0.2 drum turn.
  const double m_lo = drum.motorAngleForPayout(2.0);
  const double m_hi = drum.motorAngleForPayout(12.0);
  ASSERT_LT(m_lo, m_hi);
  double previous = -1.0;
  const int n = 4000;
  for (int k = 0; k <= n; ++k)
  {
    const double m = m_lo + (m_hi - m_lo) * k / n;
    const double p = drum.payout(m);
    EXPECT_GT(p, previous);
    previous = p;
    EXPECT_NEAR(drum.motorAngleForPayout(p), m, 1e-9 * (1.0 + std::abs(m)));
    // Central difference of the pay-out against the reported radius (radius piecewise
    // linear in angle: the difference is exact away from knots to ~1e-7 relative).
    const double dm = 1e-3;
    const double rate = (drum.payout(m + dm) - drum.payout(m - dm)) / (2.0 * dm * red);
    EXPECT_NEAR(rate, drum.effectiveRadius(m), 2e-4 * drum.effectiveRadius(m));
  }
  EXPECT_NEAR(drum.payout(m_hi), 12.0, 1e-9);
}

// Over the workspace the pay-outs span about 7..11 m (vertical run 3.8 m + wrap + free spans
// of 3.4..7.3 m in the reference FK vectors). A constant radius is wrong by several percent
// there, for every seed.
TEST(SimWinchDrum, IrregularRadiusVariesSeveralPercentOverWorkspace)
{
  for (std::uint64_t seed : {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u, 10u})
  {
    WinchDrum drum(geometry().winch, geometry().cable.diameter_m, shippedCoiling(), seed);
    ASSERT_TRUE(drum.setReference(0.0, 9.0));
    const double m_lo = drum.motorAngleForPayout(7.0);
    const double m_hi = drum.motorAngleForPayout(11.0);
    double r_min = 1e9, r_max = 0.0;
    for (int k = 0; k <= 1000; ++k)
    {
      const double r = drum.effectiveRadius(m_lo + (m_hi - m_lo) * k / 1000.0);
      r_min = std::min(r_min, r);
      r_max = std::max(r_max, r);
    }
    // Best constant radius over that range: the mean one. Relative error of the worst point.
    const double mean = 4.0 / ((m_hi - m_lo) * geometry().winch.reduction);
    const double worst = std::max(r_max / mean - 1.0, 1.0 - r_min / mean);
    EXPECT_GT(worst, 0.02) << "seed " << seed;
    EXPECT_GT((r_max - r_min) / mean, 0.03) << "seed " << seed;
    // ... but physically bounded: 4 m is a few layers (~2.6 mm each on ~50 mm).
    EXPECT_LT((r_max - r_min) / mean, 0.25) << "seed " << seed;
    // Radius within the drum: core + half a diameter .. core + many layers.
    EXPECT_GT(r_min, geometry().winch.drum_core_radius_m);
  }
  // Different seeds give different coils.
  WinchDrum a(geometry().winch, 0.003, shippedCoiling(), 1);
  WinchDrum b(geometry().winch, 0.003, shippedCoiling(), 2);
  EXPECT_NE(a.coiledLength(500.0), b.coiledLength(500.0));
}

TEST(SimWinchDrum, ClampsBeyondTheDrumEnds)
{
  WinchDrum drum(geometry().winch, 0.003, shippedCoiling(), 3);
  ASSERT_TRUE(drum.setReference(0.0, 5.0));
  EXPECT_FALSE(drum.setReference(0.0, -1.0));
  EXPECT_FALSE(drum.setReference(0.0, std::nan("")));
  EXPECT_FALSE(drum.setReference(0.0, 1e6));
  bool clamped = false;
  // Unwinding the whole cable and more: clamped at the cable length.
  const double far = drum.motorAngleForPayout(drum.cableLength()) + 1000.0;
  EXPECT_NEAR(drum.payout(far, &clamped), drum.cableLength(), 1e-12);
  EXPECT_TRUE(clamped);
  drum.payout(0.0, &clamped);
  EXPECT_FALSE(clamped);
}
