// Powder deposition: the valve's flow laid on the floor's height map (height_map.h), layer
// by layer, and its export as point clouds.
#ifndef CDPR_PRINTER_SIM_DEPOSITION_H
#define CDPR_PRINTER_SIM_DEPOSITION_H

#include "cdpr_printer/sim/height_map.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace sim
{
struct DepositionConfig
{
  double cell_size_m = 0.01;
  /// Map = workspace x-y range widened by this margin on every side.
  double margin_m = 0.5;
  double bulk_density_kg_per_m3 = 1500.0;
  double repose_angle_deg = 22.0;
  /// Flow of the fully open valve (opening 1). The simulator sets it from the plant
  /// (plant.yaml powder.flow_rate) so that the floor receives what leaves the drum.
  double max_flow_kg_per_s = 0.0056;
  /// Cell visits allowed per relax() call in step(); the rest carries over (bounded cost).
  std::size_t relax_budget_per_step = 200000;
  /// Height differences within this of the repose slope are left alone (m).
  double relax_tolerance_m = 1e-7;
};

/// The valve's powder on the floor: flow, height map, layers, point-cloud export.
class Deposition
{
public:
  /// Map over the workspace x-y range plus the margin.
  Deposition(const DepositionConfig& config, const Eigen::Vector2d& workspace_min_xy,
             const Eigen::Vector2d& workspace_max_xy);

  /// Lays the powder of `dt_s` seconds of flow at the valve's x-y (opening clamped to
  /// [0, 1], NaN -> 0) and relaxes within the step budget. `available_kg` caps the mass (the
  /// drum's content). Returns the mass that left the drum (kg); powder falling outside the
  /// map is counted in lostMass().
  double step(double dt_s, const Eigen::Vector3d& valve_tip_world, double opening,
              double available_kg = 1e300);
  /// Relaxes until stable (no budget): for tests and before saving.
  void settle();

  const HeightMap& map() const { return map_; }
  HeightMap& map() { return map_; }
  double totalMass() const { return map_.totalVolume() * config_.bulk_density_kg_per_m3; }
  double lostMass() const { return lost_kg_; }
  double heightAt(double x, double y) const { return map_.heightAt(x, y); }

  /// Starts a new layer: remembers the current heights (allocates: not for the 10 ms loop).
  void beginLayer();
  /// One point (cell centre, z = height) per cell with height > min_height_m.
  /// `layer_only`: only cells that grew by more than min_height_m since beginLayer().
  /// ASCII PCD v0.7 (FIELDS x y z). Returns the number of points, -1 on I/O error.
  long writePcd(const std::string& path, bool layer_only = false, double min_height_m = 1e-4) const;

private:
  DepositionConfig config_;
  HeightMap map_;
  std::vector<double> layer_start_;
  double lost_kg_ = 0.0;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_DEPOSITION_H
