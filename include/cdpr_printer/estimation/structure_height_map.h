// The measured structure as a height map: square cells over the printing area, each holding
// the mean world z of the vertical lidar's returns in it, over its most recent returns (the
// powder only grows, so old returns are forgotten as new ones come). This is what the
// per-layer PCD file `layer_NNN.pcd` carries and what the structure score compares with the
// powder.
#ifndef CDPR_PRINTER_ESTIMATION_STRUCTURE_HEIGHT_MAP_H
#define CDPR_PRINTER_ESTIMATION_STRUCTURE_HEIGHT_MAP_H

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace estimation
{
class StructureHeightMap
{
public:
  /// Cells of cell_m over [x_range] x [y_range] (m); a cell's height is the running mean of
  /// its last `returns_kept` returns (a window that slides as a capped running mean), known
  /// once it has `min_returns` (a single return carries the range noise, ~1 cm).
  StructureHeightMap(const Eigen::Vector2d& x_range_m, const Eigen::Vector2d& y_range_m,
                     double cell_m, int returns_kept, int min_returns = 1);

  /// One return at world (x, y, z); ignored outside the area or when not finite.
  void add(const Eigen::Vector3d& p_world);

  /// The cell's height (m, world z; the floor's cells near 0): false when never seen.
  bool heightAt(double x_m, double y_m, double* z_m) const;
  int cellsSeen() const { return seen_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double cellSize() const { return cell_m_; }

  /// One point per seen cell: its centre and its height, 0 where the floor is seen (a
  /// height below zero is the floor's noise).
  std::vector<Eigen::Vector3f> points() const;

private:
  bool cellOf(double x_m, double y_m, int* index) const;

  Eigen::Vector2d x_range_m_, y_range_m_;
  double cell_m_;
  int returns_kept_;
  int min_returns_;
  int nx_ = 0, ny_ = 0;
  int seen_ = 0;
  std::vector<float> mean_z_m_;
  std::vector<std::uint16_t> count_;
};

/// Writes points as a PCD v0.7 file (fields x y z, float, binary). False with the reason when
/// the file cannot be written.
bool writePcd(const std::string& path, const std::vector<Eigen::Vector3f>& points, std::string* error);

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_STRUCTURE_HEIGHT_MAP_H
