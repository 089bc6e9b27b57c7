#include "cdpr_printer/closed_loop/structure_score.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace closed_loop
{
StructureScore scoreStructure(const estimation::StructureHeightMap& model, const sim::HeightMap& powder,
                              double min_powder_m)
{
  StructureScore score;
  double sum_sq = 0.0, model_peak = -1e300, powder_peak = -1e300;
  for (int j = 0; j < powder.ny(); ++j)
  {
    for (int i = 0; i < powder.nx(); ++i)
    {
      const double h = powder.cellHeight(i, j);
      if (!(h > min_powder_m))
      {
        continue;
      }
      ++score.covered_cells;
      powder_peak = std::max(powder_peak, h);
      const Eigen::Vector2d c = powder.cellCentre(i, j);
      double z = 0.0;
      if (model.heightAt(c.x(), c.y(), &z))
      {
        ++score.seen_cells;
        sum_sq += (z - h) * (z - h);
        model_peak = std::max(model_peak, z);
      }
    }
  }
  if (score.covered_cells > 0)
  {
    score.coverage = static_cast<double>(score.seen_cells) / score.covered_cells;
  }
  if (score.seen_cells > 0)
  {
    score.rms_m = std::sqrt(sum_sq / score.seen_cells);
    score.peak_error_m = model_peak - powder_peak;
  }
  return score;
}

std::vector<Eigen::Vector3f> powderPoints(const sim::HeightMap& powder, double min_powder_m)
{
  std::vector<Eigen::Vector3f> out;
  for (int j = 0; j < powder.ny(); ++j)
  {
    for (int i = 0; i < powder.nx(); ++i)
    {
      const double h = powder.cellHeight(i, j);
      if (h > min_powder_m)
      {
        const Eigen::Vector2d c = powder.cellCentre(i, j);
        out.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(h));
      }
    }
  }
  return out;
}

}  // namespace closed_loop
}  // namespace cdpr_printer
