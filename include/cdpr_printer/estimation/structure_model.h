// The 3D model of the printed structure: full vertical scans placed in the world with the
// state at each ray's time, cropped to the printing area, accumulated per layer in a PCL
// cloud thinned by a voxel grid, saved as a PCD file at the end of each layer.
#ifndef CDPR_PRINTER_ESTIMATION_STRUCTURE_MODEL_H
#define CDPR_PRINTER_ESTIMATION_STRUCTURE_MODEL_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/scan.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <Eigen/Core>

#include <string>
#include <vector>

namespace cdpr_printer
{
namespace estimation
{
/// World positions of levelled points: p_world = B(t) + Rz(yaw + yaw(t) - yaw(t_ref)) p, with
/// B(t) and yaw(t) from `motion` at each point's time (yaw_rad: the drum's yaw at t_ref).
/// Points whose time the motion does not know are left out; returns how many were placed.
int placeInWorld(const std::vector<SpacePoint>& points, const MotionAtTime& motion, double yaw_rad,
                 double t_ref_s, std::vector<Eigen::Vector3d>* out);

class StructureModel
{
public:
  StructureModel(const core::Geometry& geometry, const StructureConfig& config);

  /// True when a scan stamped t_s is due (one every period_s).
  bool due(double t_s) const;
  /// Adds the points inside the printing area (x-y: workspace + margin, z in z_range) of a scan
  /// taken at t_s; returns how many were kept.
  int addScan(const std::vector<Eigen::Vector3d>& world_points, double t_s);

  /// The current layer's cloud (voxel-filtered).
  const pcl::PointCloud<pcl::PointXYZ>& cloud() const { return *cloud_; }
  int layer() const { return layer_; }
  int scansInLayer() const { return scans_; }

  /// Writes the layer's cloud to `directory`/layer_NNN.pcd (binary) and starts the next
  /// layer. False with the reason when the file cannot be written (the layer is kept).
  bool endLayer(const std::string& directory, std::string* path, std::string* error);

private:
  void filter();

  StructureConfig config_;
  Eigen::Vector2d x_range_, y_range_;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud_;
  double last_scan_s_;
  int layer_ = 1;
  int scans_ = 0;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_STRUCTURE_MODEL_H
