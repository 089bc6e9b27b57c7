#include "cdpr_printer/closed_loop/structure_score.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace cdpr_printer
{
namespace closed_loop
{
StructureScore scoreStructure(const std::vector<Eigen::Vector3f>& points, const sim::HeightMap& powder,
                              double min_powder_m)
{
  // The model's height per powder cell: the median of its points there (robust to a stray
  // return, e.g. off a cable).
  std::vector<std::pair<std::size_t, float>> in_cell;
  in_cell.reserve(points.size());
  for (const Eigen::Vector3f& p : points)
  {
    int i = 0, j = 0;
    if (std::isfinite(p.z()) && powder.cellOf(p.x(), p.y(), &i, &j))
    {
      in_cell.emplace_back(static_cast<std::size_t>(j) * powder.nx() + i, p.z());
    }
  }
  std::sort(in_cell.begin(), in_cell.end());
  std::vector<float> model(static_cast<std::size_t>(powder.nx()) * powder.ny(),
                           std::numeric_limits<float>::quiet_NaN());
  for (std::size_t a = 0; a < in_cell.size();)
  {
    std::size_t b = a;
    while (b < in_cell.size() && in_cell[b].first == in_cell[a].first)
    {
      ++b;
    }
    const std::size_t n = b - a;
    const float mid = in_cell[a + n / 2].second;
    model[in_cell[a].first] = n % 2 == 1 ? mid : 0.5f * (mid + in_cell[a + n / 2 - 1].second);
    a = b;
  }
  StructureScore score;
  double sum_sq = 0.0, model_peak = -1e300, powder_peak = -1e300;
  const std::vector<double>& h = powder.heights();
  for (std::size_t k = 0; k < h.size(); ++k)
  {
    if (!(h[k] > min_powder_m))
    {
      continue;
    }
    ++score.covered_cells;
    powder_peak = std::max(powder_peak, h[k]);
    if (std::isfinite(model[k]))
    {
      ++score.seen_cells;
      const double e = model[k] - h[k];
      sum_sq += e * e;
      model_peak = std::max(model_peak, static_cast<double>(model[k]));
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

}  // namespace closed_loop
}  // namespace cdpr_printer
