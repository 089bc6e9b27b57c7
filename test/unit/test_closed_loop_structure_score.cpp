// The referee of the structure model on a powder map whose answer is known: RMS over the
// covered cells the model has, the peak's error, the coverage, a stray return ignored.
#include <gtest/gtest.h>

#include <algorithm>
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
  // The model in 2 cm cells: the first half of the ridge measured 2 mm high (returns on the
  // ridge's line and its sides fall in the same 2 cm cells), the bare floor beside it.
  estimation::StructureHeightMap model(Eigen::Vector2d(-0.5, 0.5), Eigen::Vector2d(-0.5, 0.5), 0.02, 8);
  for (int i = 10; i < 50; ++i)
  {
    const double x = -0.5 + 0.01 * i + 0.005;
    model.add(Eigen::Vector3d(x, 0.005, 0.010));   // cell y in [0, 0.02): the 8 and 4 mm rows
    model.add(Eigen::Vector3d(x, -0.005, 0.006));  // cell y in [-0.02, 0): the 4 mm row
    model.add(Eigen::Vector3d(x, 0.105, 0.0));
  }
  const closed_loop::StructureScore s = closed_loop::scoreStructure(model, map);
  EXPECT_EQ(s.covered_cells, 240);
  EXPECT_EQ(s.seen_cells, 120);
  EXPECT_NEAR(s.coverage, 0.5, 1e-12);
  // Seen: the 8 mm row at 10 mm (+2), the 4 mm row above it at 10 mm (+6), the 4 mm row
  // below at 6 mm (+2).
  EXPECT_NEAR(s.rms_m, std::sqrt((4.0 + 36.0 + 4.0) / 3.0) * 1e-3, 1e-6);
  EXPECT_NEAR(s.peak_error_m, 0.002, 1e-6);
  // Nothing laid: nothing to measure.
  const sim::HeightMap floor(-0.5, -0.5, 0.5, 0.5, 0.01, 89.0);
  const closed_loop::StructureScore none = closed_loop::scoreStructure(model, floor);
  EXPECT_EQ(none.covered_cells, 0);
  EXPECT_TRUE(std::isnan(none.coverage));
  EXPECT_TRUE(std::isnan(none.rms_m));
  // Laid but never seen: coverage 0, no error to give.
  const estimation::StructureHeightMap empty(Eigen::Vector2d(-0.5, 0.5), Eigen::Vector2d(-0.5, 0.5), 0.02, 8);
  const closed_loop::StructureScore unseen = closed_loop::scoreStructure(empty, map);
  EXPECT_EQ(unseen.coverage, 0.0);
  EXPECT_TRUE(std::isnan(unseen.peak_error_m));
}

TEST(StructureScore, ThePowderPointsAreTheCoveredCellsCentresAndTops)
{
  const std::vector<Eigen::Vector3f> points = closed_loop::powderPoints(ridge());
  ASSERT_EQ(points.size(), 240u);
  float top = 0.0f;
  for (const Eigen::Vector3f& p : points)
  {
    EXPECT_GT(p.z(), 0.001f);
    top = std::max(top, p.z());
  }
  EXPECT_NEAR(top, 0.008f, 1e-6);
  EXPECT_NEAR(points.front().x(), -0.395f, 1e-6);
}
