#include "cdpr_printer/estimation/structure_model.h"

#include <pcl/filters/voxel_grid.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstdio>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
int placeInWorld(const std::vector<SpacePoint>& points, const MotionAtTime& motion, double yaw_rad,
                 double t_ref_s, std::vector<Eigen::Vector3d>* out)
{
  out->clear();
  DrumMotionSample ref;
  if (!motion || !motion(t_ref_s, &ref))
  {
    return 0;
  }
  for (const SpacePoint& pt : points)
  {
    DrumMotionSample s;
    if (!motion(pt.time_s, &s))
    {
      continue;
    }
    const double yaw = yaw_rad + s.yaw_rad - ref.yaw_rad;
    const double c = std::cos(yaw), sn = std::sin(yaw);
    out->emplace_back(s.b_world.x() + c * pt.p.x() - sn * pt.p.y(),
                      s.b_world.y() + sn * pt.p.x() + c * pt.p.y(), s.b_world.z() + pt.p.z());
  }
  return static_cast<int>(out->size());
}

StructureModel::StructureModel(const core::Geometry& geometry, const StructureConfig& config)
  : config_(config)
  , cloud_(new pcl::PointCloud<pcl::PointXYZ>)
  , last_scan_s_(-std::numeric_limits<double>::infinity())
{
  const core::WorkspaceConfig& ws = geometry.workspace;
  x_range_ = Eigen::Vector2d(ws.min_m.x() - config.xy_margin_m, ws.max_m.x() + config.xy_margin_m);
  y_range_ = Eigen::Vector2d(ws.min_m.y() - config.xy_margin_m, ws.max_m.y() + config.xy_margin_m);
}

bool StructureModel::due(double t_s) const
{
  // A small tolerance: scans come once per revolution, not exactly period_s apart.
  return t_s - last_scan_s_ >= config_.period_s - 0.05;
}

int StructureModel::addScan(const std::vector<Eigen::Vector3d>& world_points, double t_s)
{
  last_scan_s_ = t_s;
  int kept = 0;
  for (const Eigen::Vector3d& p : world_points)
  {
    if (p.allFinite() && p.x() >= x_range_[0] && p.x() <= x_range_[1] && p.y() >= y_range_[0] &&
        p.y() <= y_range_[1] && p.z() >= config_.z_range_m[0] && p.z() <= config_.z_range_m[1])
    {
      cloud_->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                      static_cast<float>(p.z())));
      ++kept;
    }
  }
  ++scans_;
  // One scan every few seconds: filtering the whole layer each time keeps cloud() thinned.
  filter();
  return kept;
}

void StructureModel::filter()
{
  if (cloud_->empty())
  {
    return;
  }
  pcl::VoxelGrid<pcl::PointXYZ> grid;
  grid.setInputCloud(cloud_);
  const float leaf = static_cast<float>(config_.voxel_size_m);
  grid.setLeafSize(leaf, leaf, leaf);
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  grid.filter(*out);
  cloud_ = out;
}

bool StructureModel::endLayer(const std::string& directory, std::string* path, std::string* error)
{
  filter();
  char name[64];
  std::snprintf(name, sizeof(name), "layer_%03d.pcd", layer_);
  *path = (directory.empty() ? std::string(".") : directory) + "/" + name;
  try
  {
    int status = 0;
    if (cloud_->empty())
    {
      // PCL refuses to write an empty binary cloud; an empty layer file still says the layer
      // ended.
      pcl::PointCloud<pcl::PointXYZ> empty;
      empty.width = 0;
      empty.height = 1;
      status = pcl::io::savePCDFileASCII(*path, empty);
    }
    else
    {
      status = pcl::io::savePCDFileBinary(*path, *cloud_);
    }
    if (status != 0)
    {
      *error = "cannot write " + *path;
      return false;
    }
  }
  catch (const std::exception& e)
  {
    *error = "cannot write " + *path + ": " + e.what();
    return false;
  }
  cloud_.reset(new pcl::PointCloud<pcl::PointXYZ>);
  scans_ = 0;
  ++layer_;
  return true;
}

}  // namespace estimation
}  // namespace cdpr_printer
