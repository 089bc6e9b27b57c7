#include "cdpr_printer/estimation/structure_height_map.h"

#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cdpr_printer
{
namespace estimation
{
StructureHeightMap::StructureHeightMap(const Eigen::Vector2d& x_range_m, const Eigen::Vector2d& y_range_m,
                                       double cell_m, int returns_kept, int min_returns)
  : x_range_m_(x_range_m)
  , y_range_m_(y_range_m)
  , cell_m_(cell_m)
  , returns_kept_(returns_kept)
  , min_returns_(min_returns)
{
  if (!(cell_m > 0.0) || returns_kept < 1 || min_returns < 1 || min_returns > returns_kept || !(x_range_m[1] > x_range_m[0]) ||
      !(y_range_m[1] > y_range_m[0]))
  {
    throw std::invalid_argument("structure height map: needs a positive cell, at least one "
                                "return per cell and a non-empty area");
  }
  nx_ = static_cast<int>(std::ceil((x_range_m[1] - x_range_m[0]) / cell_m));
  ny_ = static_cast<int>(std::ceil((y_range_m[1] - y_range_m[0]) / cell_m));
  mean_z_m_.assign(static_cast<std::size_t>(nx_) * ny_, 0.0f);
  count_.assign(mean_z_m_.size(), 0);
}

bool StructureHeightMap::cellOf(double x_m, double y_m, int* index) const
{
  if (!(x_m >= x_range_m_[0] && x_m < x_range_m_[1] && y_m >= y_range_m_[0] && y_m < y_range_m_[1]))
  {
    return false;
  }
  const int i = std::min(nx_ - 1, static_cast<int>((x_m - x_range_m_[0]) / cell_m_));
  const int j = std::min(ny_ - 1, static_cast<int>((y_m - y_range_m_[0]) / cell_m_));
  *index = j * nx_ + i;
  return true;
}

void StructureHeightMap::add(const Eigen::Vector3d& p)
{
  int k = 0;
  if (!std::isfinite(p.z()) || !cellOf(p.x(), p.y(), &k))
  {
    return;
  }
  if (count_[k] + 1 == min_returns_)
  {
    ++seen_;
  }
  // A capped running mean: the first returns_kept returns weigh equally, later ones replace
  // the older ones gradually, so that the cell follows the structure as it grows.
  count_[k] = static_cast<std::uint16_t>(std::min<int>(count_[k] + 1, returns_kept_));
  mean_z_m_[k] += (static_cast<float>(p.z()) - mean_z_m_[k]) / static_cast<float>(count_[k]);
}

bool StructureHeightMap::heightAt(double x_m, double y_m, double* z_m) const
{
  int k = 0;
  if (!cellOf(x_m, y_m, &k) || count_[k] < min_returns_)
  {
    return false;
  }
  *z_m = std::max(0.0f, mean_z_m_[k]);
  return true;
}

std::vector<Eigen::Vector3f> StructureHeightMap::points() const
{
  std::vector<Eigen::Vector3f> out;
  out.reserve(static_cast<std::size_t>(seen_));
  for (int j = 0; j < ny_; ++j)
  {
    for (int i = 0; i < nx_; ++i)
    {
      const std::size_t k = static_cast<std::size_t>(j) * nx_ + i;
      if (count_[k] >= min_returns_)
      {
        out.emplace_back(static_cast<float>(x_range_m_[0] + (i + 0.5) * cell_m_),
                         static_cast<float>(y_range_m_[0] + (j + 0.5) * cell_m_),
                         std::max(0.0f, mean_z_m_[k]));
      }
    }
  }
  return out;
}

bool writePcd(const std::string& path, const std::vector<Eigen::Vector3f>& points, std::string* error)
{
  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.reserve(points.size());
  for (const Eigen::Vector3f& p : points)
  {
    cloud.push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  }
  cloud.width = static_cast<std::uint32_t>(cloud.size());
  cloud.height = 1;
  try
  {
    // PCL refuses to write an empty binary cloud: an empty file in ASCII still says the layer
    // ended.
    const int status = cloud.empty() ? pcl::io::savePCDFileASCII(path, cloud)
                                     : pcl::io::savePCDFileBinary(path, cloud);
    if (status != 0)
    {
      *error = "cannot write " + path;
      return false;
    }
  }
  catch (const std::exception& e)
  {
    *error = "cannot write " + path + ": " + e.what();
    return false;
  }
  return true;
}

}  // namespace estimation
}  // namespace cdpr_printer
