// The referee of the structure model on a powder map whose answer is known: RMS over the
// covered cells the model has, the peak's error, the coverage, a stray return ignored.
#include <gtest/gtest.h>

#include <cmath>

#include "cdpr_printer/closed_loop/structure_score.h"

using namespace cdpr_printer;

namespace
{
/// A straight ridge along x at y = 0: 8 mm on its line, 4 mm on each side, nothing beyond.
sim::HeightMap ridge()
{
  sim::HeightMap map(-0.5, -0.5, 0.5, 0.5, 0.01, 89.0);
  for (int i = 10; i < 90; ++i)
  {
    const double x = -0.5 + 0.01 * i + 0.005;  // the cells' centres
    map.addVolume(x, 0.005, 8e-3 * 1e-4);
    map.addVolume(x, 0.015, 4e-3 * 1e-4);
    map.addVolume(x, -0.005, 4e-3 * 1e-4);
  }
  return map;
}
}  // namespace

TEST(StructureScore, ComparesTheModelWithThePowderOverTheCoveredCells)
{
  const sim::HeightMap map = ridge();
  ASSERT_NEAR(map.maxHeight(), 0.008, 1e-9);
  std::vector<Eigen::Vector3f> model;
  // The first half of the ridge, 2 mm high everywhere, three points a cell; a stray return
  // 0.5 m up in one cell (the median keeps the cell's height); the bare floor beside it.
  for (int i = 10; i < 50; ++i)
  {
    const float x = -0.5f + 0.01f * i + 0.005f;
    for (const auto& [y, h] : {std::pair<float, float>{0.005f, 0.008f}, {0.015f, 0.004f}, {-0.005f, 0.004f}})
    {
      for (int n = 0; n < 3; ++n)
      {
        model.emplace_back(x, y, n == 1 && i == 20 ? 0.5f : h + 0.002f);
      }
    }
    model.emplace_back(x, 0.105f, 0.0f);
  }
  const closed_loop::StructureScore s = closed_loop::scoreStructure(model, map);
  EXPECT_EQ(s.covered_cells, 240);
  EXPECT_EQ(s.seen_cells, 120);
  EXPECT_NEAR(s.coverage, 0.5, 1e-12);
  EXPECT_NEAR(s.rms_m, 0.002, 1e-6);
  EXPECT_NEAR(s.peak_error_m, 0.002, 1e-6);
  // Nothing laid: nothing to measure.
  const sim::HeightMap floor(-0.5, -0.5, 0.5, 0.5, 0.01, 89.0);
  const closed_loop::StructureScore none = closed_loop::scoreStructure(model, floor);
  EXPECT_EQ(none.covered_cells, 0);
  EXPECT_TRUE(std::isnan(none.coverage));
  EXPECT_TRUE(std::isnan(none.rms_m));
  // Laid but never seen: coverage 0, no error to give.
  const closed_loop::StructureScore unseen = closed_loop::scoreStructure({}, map);
  EXPECT_EQ(unseen.coverage, 0.0);
  EXPECT_TRUE(std::isnan(unseen.peak_error_m));
}
