// The printed structure as a height map of the floor: square cells, flat-topped columns of
// powder, relaxation of the heap to its angle of repose (conserving volume), and the ray cast
// of the simulated lidars against it.
#ifndef CDPR_PRINTER_SIM_HEIGHT_MAP_H
#define CDPR_PRINTER_SIM_HEIGHT_MAP_H

#include "cdpr_printer/sim/ray_cast.h"

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace cdpr_printer
{
namespace sim
{
/// Height map on [x_min, x_max] x [y_min, y_max]; heights >= 0 above the floor z = 0.
/// Cells are flat-topped columns (for the ray cast). Allocates only at construction.
class HeightMap
{
public:
  HeightMap(double x_min, double y_min, double x_max, double y_max, double cell_size_m,
            double repose_angle_deg, double relax_tolerance_m = 1e-7);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double xMax() const { return x0_ + nx_ * cell_; }
  double yMax() const { return y0_ + ny_ * cell_; }

  /// Cell of a point; false outside the map.
  bool cellOf(double x, double y, int* i, int* j) const;
  double cellHeight(int i, int j) const { return h_[index(i, j)]; }
  Eigen::Vector2d cellCentre(int i, int j) const;
  /// Height of the column containing (x, y); 0 outside the map.
  double heightAt(double x, double y) const;
  /// Upper bound of all heights (never decreases; relaxation cannot raise the maximum).
  double maxHeight() const { return max_h_; }

  /// Adds a volume to the column containing (x, y). False (nothing added) outside the map
  /// or for a non-finite / negative volume.
  bool addVolume(double x, double y, double volume_m3);
  /// Moves powder from cells steeper than the repose slope (8 neighbours, slope measured
  /// over the centre distance) to their lower neighbours, until stable or `max_visits`
  /// cells were processed. Returns the visits done. The work list persists between calls.
  std::size_t relax(std::size_t max_visits);
  bool relaxed() const { return queue_count_ == 0; }

  /// Sum of column volumes (compensated sum).
  double totalVolume() const;
  /// Volume accepted by addVolume since construction.
  double depositedVolume() const { return deposited_m3_; }
  /// Largest slope |dh| / distance over all neighbour pairs (for tests and diagnostics).
  double maxSlope() const;

  /// First hit of the ray on a column with height > 0 (the floor itself is not part of the
  /// map). Marches only the cells where the ray is below maxHeight().
  RayHit castRay(const Ray& ray, double t_max) const;

  const std::vector<double>& heights() const { return h_; }

private:
  std::size_t index(int i, int j) const { return static_cast<std::size_t>(j) * nx_ + i; }
  void push(std::size_t k);
  // castRay's steps: the part [t_lo, t_hi] of the ray inside the map's box below maxHeight()
  // (false: none), then the cells it crosses there, in order, up to the first hit.
  bool clipRay(const Ray& ray, double t_max, double* t_lo, double* t_hi) const;
  RayHit marchCells(const Ray& ray, double t_lo, double t_hi) const;

  double x0_, y0_, cell_;
  int nx_, ny_;
  double tan_repose_;
  double tolerance_;
  std::vector<double> h_;
  double max_h_ = 0.0;
  double deposited_m3_ = 0.0;
  // Work list of cells to check: ring buffer of capacity nx*ny with membership flags.
  std::vector<std::uint32_t> queue_;
  std::vector<std::uint8_t> queued_;
  std::size_t queue_head_ = 0, queue_count_ = 0;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_HEIGHT_MAP_H
