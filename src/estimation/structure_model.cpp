#include "cdpr_printer/estimation/structure_model.h"

#include <pcl/filters/voxel_grid.h>

#include <algorithm>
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
    out->push_back(worldPoint(pt, s, ref, yaw_rad));
  }
  return static_cast<int>(out->size());
}

Eigen::Vector3d worldPoint(const SpacePoint& pt, const DrumMotionSample& at_point,
                           const DrumMotionSample& ref, double yaw_rad)
{
  const double yaw = yaw_rad + at_point.yaw_rad - ref.yaw_rad;
  const double c = std::cos(yaw), sn = std::sin(yaw);
  return Eigen::Vector3d(at_point.b_world.x() + c * pt.p.x() - sn * pt.p.y(),
                         at_point.b_world.y() + sn * pt.p.x() + c * pt.p.y(),
                         at_point.b_world.z() + pt.p.z());
}

namespace
{
// The printing area: the workspace's x-y range widened by the margin.
Eigen::Vector2d areaX(const core::Geometry& geometry, const StructureConfig& config)
{
  const core::WorkspaceConfig& ws = geometry.workspace;
  return Eigen::Vector2d(ws.min_m.x() - config.xy_margin_m, ws.max_m.x() + config.xy_margin_m);
}

Eigen::Vector2d areaY(const core::Geometry& geometry, const StructureConfig& config)
{
  const core::WorkspaceConfig& ws = geometry.workspace;
  return Eigen::Vector2d(ws.min_m.y() - config.xy_margin_m, ws.max_m.y() + config.xy_margin_m);
}
}  // namespace

StructureModel::StructureModel(const core::Geometry& geometry, const StructureConfig& config)
  : config_(config)
  , cloud_(new pcl::PointCloud<pcl::PointXYZ>)
  , height_map_(areaX(geometry, config), areaY(geometry, config), config.height_map_cell_m,
                config.height_map_returns, config.height_map_min_returns)
  , last_scan_s_(-std::numeric_limits<double>::infinity())
{
  x_range_ = areaX(geometry, config);
  y_range_ = areaY(geometry, config);
  cells_x_ = static_cast<int>(std::ceil((x_range_[1] - x_range_[0]) / config.track_cell_m));
  cells_y_ = static_cast<int>(std::ceil((y_range_[1] - y_range_[0]) / config.track_cell_m));
  passes_.assign(static_cast<std::size_t>(cells_x_) * cells_y_, 0);
  last_pass_s_.assign(passes_.size(), -std::numeric_limits<double>::infinity());
}

int StructureModel::cellOf(double x_m, double y_m) const
{
  if (!(x_m >= x_range_[0] && x_m <= x_range_[1] && y_m >= y_range_[0] && y_m <= y_range_[1]))
  {
    return -1;
  }
  const int ix = std::min(cells_x_ - 1, static_cast<int>((x_m - x_range_[0]) / config_.track_cell_m));
  const int iy = std::min(cells_y_ - 1, static_cast<int>((y_m - y_range_[0]) / config_.track_cell_m));
  return iy * cells_x_ + ix;
}

void StructureModel::addDrumPosition(double t_s, double x_m, double y_m)
{
  const int cell = cellOf(x_m, y_m);
  if (cell < 0 || !std::isfinite(t_s))
  {
    return;
  }
  if (t_s - last_pass_s_[cell] > config_.track_revisit_time_s &&
      passes_[cell] < std::numeric_limits<std::uint16_t>::max())
  {
    ++passes_[cell];
    max_passes_ = std::max(max_passes_, static_cast<int>(passes_[cell]));
  }
  last_pass_s_[cell] = t_s;
}

bool StructureModel::nearLaidTrack(double x_m, double y_m) const
{
  const int cell = cellOf(x_m, y_m);
  if (cell < 0 || max_passes_ == 0)
  {
    return false;
  }
  const double cell_m = config_.track_cell_m;
  auto reach = [this](int passes) {
    return config_.ridge_half_width_m * std::sqrt(static_cast<double>(passes)) +
           config_.track_margin_m;
  };
  const int radius = static_cast<int>(std::ceil(reach(max_passes_) / cell_m));
  const int ix = cell % cells_x_, iy = cell / cells_x_;
  for (int y = std::max(0, iy - radius); y <= std::min(cells_y_ - 1, iy + radius); ++y)
  {
    for (int x = std::max(0, ix - radius); x <= std::min(cells_x_ - 1, ix + radius); ++x)
    {
      const int passes = passes_[y * cells_x_ + x];
      if (passes > 0 && std::hypot(x - ix, y - iy) * cell_m <= reach(passes))
      {
        return true;
      }
    }
  }
  return false;
}

bool StructureModel::due(double t_s) const
{
  // A small tolerance: scans come once per revolution, not exactly period_s apart.
  return t_s - last_scan_s_ >= config_.period_s - 0.05;
}

int StructureModel::addScan(const std::vector<Eigen::Vector3d>& world_points, double t_s, bool to_cloud)
{
  int kept = 0;
  for (const Eigen::Vector3d& p : world_points)
  {
    if (p.allFinite() && p.x() >= x_range_[0] && p.x() <= x_range_[1] && p.y() >= y_range_[0] &&
        p.y() <= y_range_[1] && p.z() >= config_.z_range_m[0] && p.z() <= config_.z_range_m[1])
    {
      height_map_.add(p);
      if (to_cloud)
      {
        cloud_->push_back(pcl::PointXYZ(static_cast<float>(p.x()), static_cast<float>(p.y()),
                                        static_cast<float>(p.z())));
      }
      ++kept;
    }
  }
  if (to_cloud)
  {
    last_scan_s_ = t_s;
    ++scans_;
    // One scan every few seconds: filtering the whole layer each time keeps cloud() thinned.
    filter();
  }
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
  const std::string dir = directory.empty() ? std::string(".") : directory;
  char name[64];
  std::snprintf(name, sizeof(name), "/layer_%03d.pcd", layer_);
  *path = dir + name;
  if (!writePcd(*path, height_map_.points(), error))
  {
    return false;
  }
  std::snprintf(name, sizeof(name), "/scans_%03d.pcd", layer_);
  std::vector<Eigen::Vector3f> scans;
  scans.reserve(cloud_->size());
  for (const pcl::PointXYZ& p : *cloud_)
  {
    scans.emplace_back(p.x, p.y, p.z);
  }
  if (!writePcd(dir + name, scans, error))
  {
    return false;
  }
  nextLayer();
  return true;
}

void StructureModel::nextLayer()
{
  cloud_.reset(new pcl::PointCloud<pcl::PointXYZ>);
  scans_ = 0;
  ++layer_;
}

}  // namespace estimation
}  // namespace cdpr_printer
