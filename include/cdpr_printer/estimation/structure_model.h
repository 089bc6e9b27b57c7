// The 3D model of the printed structure: full vertical scans placed in the world with the
// state at each ray's time, cropped to the printing area, accumulated per layer in a PCL
// cloud thinned by a voxel grid, saved as a PCD file at the end of each layer; and the
// footprint of what was laid, from where B's vertical projection has been: the valve lays a
// ridge under it, layer after layer on the same curve.
#ifndef CDPR_PRINTER_ESTIMATION_STRUCTURE_MODEL_H
#define CDPR_PRINTER_ESTIMATION_STRUCTURE_MODEL_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/scan.h"
#include "cdpr_printer/estimation/structure_height_map.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace estimation
{
/// World positions of levelled points: p_world = B(t) + Rz(yaw + yaw(t) - yaw(t_ref)) p, with
/// B(t) and yaw(t) from `motion` at each point's time (yaw_rad: the drum's yaw at t_ref).
/// Points whose time the motion does not know are left out; returns how many were placed.
/// One levelled point in the world: B and the yaw change since `ref` at the point's time.
Eigen::Vector3d worldPoint(const SpacePoint& pt, const DrumMotionSample& at_point,
                           const DrumMotionSample& ref, double yaw_rad);

int placeInWorld(const std::vector<SpacePoint>& points, const MotionAtTime& motion, double yaw_rad,
                 double t_ref_s, std::vector<Eigen::Vector3d>* out);

class StructureModel
{
public:
  StructureModel(const core::Geometry& geometry, const StructureConfig& config);

  /// True when a scan stamped t_s is due (one every period_s).
  bool due(double t_s) const;
  /// Adds the points inside the printing area (x-y: workspace + margin, z in z_range) of a scan
  /// taken at t_s to the height map, and to this layer's cloud when to_cloud (a scan every
  /// period_s: see due()); returns how many were inside.
  int addScan(const std::vector<Eigen::Vector3d>& world_points, double t_s, bool to_cloud = true);

  /// B's vertical projection at t_s (a valid state): the valve lays powder there. A cell counts
  /// one more pass when B comes back to it after track_revisit_time.
  void addDrumPosition(double t_s, double x_m, double y_m);
  /// True when (x, y) lies on or beside the laid ridge: within ridge_half_width * sqrt(passes)
  /// + track_margin of a cell B passed over (a ridge of k layers has k times the section).
  bool nearLaidTrack(double x_m, double y_m) const;
  int maxPasses() const { return max_passes_; }

  /// The current layer's cloud (voxel-filtered).
  const pcl::PointCloud<pcl::PointXYZ>& cloud() const { return *cloud_; }
  int layer() const { return layer_; }
  int scansInLayer() const { return scans_; }

  /// The structure measured so far, all layers (every kept point of every scan added).
  const StructureHeightMap& heightMap() const { return height_map_; }

  /// Writes the structure's height map to `directory`/layer_NNN.pcd and this layer's cloud of
  /// scans to `directory`/scans_NNN.pcd (binary PCD), and starts the next layer. False with
  /// the reason when a file cannot be written (the layer is kept).
  bool endLayer(const std::string& directory, std::string* path, std::string* error);
  /// Starts the next layer without writing the current one (the footprint stays).
  void nextLayer();

private:
  void filter();
  /// Index of the footprint cell holding (x, y), -1 outside the area.
  int cellOf(double x_m, double y_m) const;

  StructureConfig config_;
  Eigen::Vector2d x_range_, y_range_;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud_;
  StructureHeightMap height_map_;
  double last_scan_s_;
  int layer_ = 1;
  int scans_ = 0;
  int cells_x_ = 0, cells_y_ = 0;
  std::vector<std::uint16_t> passes_;
  std::vector<double> last_pass_s_;
  int max_passes_ = 0;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_STRUCTURE_MODEL_H
