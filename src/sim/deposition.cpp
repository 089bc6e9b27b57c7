#include "cdpr_printer/sim/deposition.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace cdpr_printer
{
namespace sim
{
Deposition::Deposition(const DepositionConfig& config, const Eigen::Vector2d& workspace_min_xy,
                       const Eigen::Vector2d& workspace_max_xy)
  : config_(config)
  , map_(workspace_min_xy.x() - config.margin_m, workspace_min_xy.y() - config.margin_m,
         workspace_max_xy.x() + config.margin_m, workspace_max_xy.y() + config.margin_m,
         config.cell_size_m, config.repose_angle_deg, config.relax_tolerance_m)
{
}

double Deposition::step(double dt_s, const Eigen::Vector3d& valve_tip_world, double opening,
                        double available_kg)
{
  if (!std::isfinite(opening) || !(dt_s > 0.0) || !std::isfinite(dt_s))
  {
    opening = 0.0;
  }
  opening = std::clamp(opening, 0.0, 1.0);
  double mass = config_.max_flow_kg_per_s * opening * (dt_s > 0.0 ? dt_s : 0.0);
  mass = std::min(mass, std::max(available_kg, 0.0));
  if (mass > 0.0)
  {
    const double volume = mass / config_.bulk_density_kg_per_m3;
    if (!map_.addVolume(valve_tip_world.x(), valve_tip_world.y(), volume))
    {
      lost_kg_ += mass;
    }
  }
  map_.relax(config_.relax_budget_per_step);
  return mass;
}

void Deposition::settle()
{
  map_.relax(std::numeric_limits<std::size_t>::max());
}

void Deposition::beginLayer()
{
  layer_start_ = map_.heights();
}

long Deposition::writePcd(const std::string& path, bool layer_only, double min_height_m) const
{
  const std::vector<double>& h = map_.heights();
  const bool use_layer = layer_only && layer_start_.size() == h.size();
  auto selected = [&](std::size_t k)
  { return use_layer ? (h[k] - layer_start_[k] > min_height_m) : (h[k] > min_height_m); };
  long count = 0;
  for (std::size_t k = 0; k < h.size(); ++k)
  {
    count += selected(k) ? 1 : 0;
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f)
  {
    return -1;
  }
  std::fprintf(f,
               "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\n"
               "SIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH %ld\nHEIGHT 1\n"
               "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS %ld\nDATA ascii\n",
               count, count);
  for (int j = 0; j < map_.ny(); ++j)
  {
    for (int i = 0; i < map_.nx(); ++i)
    {
      const std::size_t k = static_cast<std::size_t>(j) * map_.nx() + i;
      if (selected(k))
      {
        const Eigen::Vector2d c = map_.cellCentre(i, j);
        std::fprintf(f, "%.4f %.4f %.5f\n", c.x(), c.y(), h[k]);
      }
    }
  }
  const bool ok = std::fclose(f) == 0;
  return ok ? count : -1;
}

}  // namespace sim
}  // namespace cdpr_printer
