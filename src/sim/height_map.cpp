#include "cdpr_printer/sim/height_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cdpr_printer
{
namespace sim
{
HeightMap::HeightMap(double x_min, double y_min, double x_max, double y_max, double cell_size_m,
                     double repose_angle_deg, double relax_tolerance_m)
  : x0_(x_min), y0_(y_min), cell_(cell_size_m), tolerance_(relax_tolerance_m)
{
  if (!(cell_size_m > 0.0) || !(x_max > x_min) || !(y_max > y_min) ||
      !(repose_angle_deg > 0.0 && repose_angle_deg < 90.0) || !(relax_tolerance_m >= 0.0))
  {
    throw std::invalid_argument("HeightMap: invalid extent, cell size, angle or tolerance");
  }
  nx_ = static_cast<int>(std::ceil((x_max - x_min) / cell_size_m - 1e-9));
  ny_ = static_cast<int>(std::ceil((y_max - y_min) / cell_size_m - 1e-9));
  const double cells = static_cast<double>(nx_) * ny_;
  if (cells > 4.0e8)
  {
    throw std::invalid_argument("HeightMap: too many cells");
  }
  tan_repose_ = std::tan(repose_angle_deg * M_PI / 180.0);
  h_.assign(static_cast<std::size_t>(nx_) * ny_, 0.0);
  queue_.assign(h_.size(), 0);
  queued_.assign(h_.size(), 0);
}

bool HeightMap::cellOf(double x, double y, int* i, int* j) const
{
  if (!std::isfinite(x) || !std::isfinite(y))
  {
    return false;
  }
  const double fx = (x - x0_) / cell_;
  const double fy = (y - y0_) / cell_;
  if (fx < 0.0 || fy < 0.0 || fx >= nx_ || fy >= ny_)
  {
    return false;
  }
  *i = static_cast<int>(fx);
  *j = static_cast<int>(fy);
  return true;
}

Eigen::Vector2d HeightMap::cellCentre(int i, int j) const
{
  return Eigen::Vector2d(x0_ + (i + 0.5) * cell_, y0_ + (j + 0.5) * cell_);
}

double HeightMap::heightAt(double x, double y) const
{
  int i, j;
  return cellOf(x, y, &i, &j) ? h_[index(i, j)] : 0.0;
}

void HeightMap::push(std::size_t k)
{
  if (queued_[k])
  {
    return;
  }
  queue_[(queue_head_ + queue_count_) % queue_.size()] = static_cast<std::uint32_t>(k);
  ++queue_count_;
  queued_[k] = 1;
}

bool HeightMap::addVolume(double x, double y, double volume_m3)
{
  int i, j;
  if (!(volume_m3 >= 0.0) || !std::isfinite(volume_m3) || !cellOf(x, y, &i, &j))
  {
    return false;
  }
  const std::size_t k = index(i, j);
  h_[k] += volume_m3 / (cell_ * cell_);
  deposited_m3_ += volume_m3;
  max_h_ = std::max(max_h_, h_[k]);
  push(k);
  return true;
}

std::size_t HeightMap::relax(std::size_t max_visits)
{
  static const int kDi[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static const int kDj[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  const double thr_axis = tan_repose_ * cell_;
  const double thr_diag = tan_repose_ * cell_ * std::sqrt(2.0);
  std::size_t visits = 0;
  while (queue_count_ > 0 && visits < max_visits)
  {
    const std::size_t k = queue_[queue_head_];
    queue_head_ = (queue_head_ + 1) % queue_.size();
    --queue_count_;
    queued_[k] = 0;
    ++visits;
    const int i = static_cast<int>(k % nx_);
    const int j = static_cast<int>(k / nx_);
    bool changed = false;
    for (int n = 0; n < 8; ++n)
    {
      const int ni = i + kDi[n];
      const int nj = j + kDj[n];
      if (ni < 0 || nj < 0 || ni >= nx_ || nj >= ny_)
      {
        continue;  // the map's edge is a wall: powder stays on the map
      }
      const std::size_t kn = index(ni, nj);
      const double thr = n < 4 ? thr_axis : thr_diag;
      const double diff = h_[k] - h_[kn];
      // Moving half the excess leaves the pair exactly at the repose slope; the same amount
      // is subtracted and added, so volume is conserved to rounding.
      if (diff > thr + tolerance_)
      {
        const double m = 0.5 * (diff - thr);
        h_[k] -= m;
        h_[kn] += m;
      }
      else if (-diff > thr + tolerance_)
      {
        const double m = 0.5 * (-diff - thr);
        h_[kn] -= m;
        h_[k] += m;
      }
      else
      {
        continue;
      }
      push(kn);
      changed = true;
    }
    if (changed)
    {
      push(k);
    }
  }
  return visits;
}

double HeightMap::totalVolume() const
{
  double sum = 0.0, comp = 0.0;
  for (double h : h_)
  {
    const double y = h - comp;
    const double t = sum + y;
    comp = (t - sum) - y;
    sum = t;
  }
  return sum * cell_ * cell_;
}

double HeightMap::maxSlope() const
{
  double worst = 0.0;
  const double diag = cell_ * std::sqrt(2.0);
  for (int j = 0; j < ny_; ++j)
  {
    for (int i = 0; i < nx_; ++i)
    {
      const double h = h_[index(i, j)];
      if (i + 1 < nx_)
      {
        worst = std::max(worst, std::abs(h - h_[index(i + 1, j)]) / cell_);
      }
      if (j + 1 < ny_)
      {
        worst = std::max(worst, std::abs(h - h_[index(i, j + 1)]) / cell_);
        if (i + 1 < nx_)
        {
          worst = std::max(worst, std::abs(h - h_[index(i + 1, j + 1)]) / diag);
        }
        if (i > 0)
        {
          worst = std::max(worst, std::abs(h - h_[index(i - 1, j + 1)]) / diag);
        }
      }
    }
  }
  return worst;
}

RayHit HeightMap::castRay(const Ray& ray, double t_max) const
{
  double t_lo = 0.0, t_hi = t_max;
  if (!(max_h_ > 0.0) || !clipRay(ray, t_max, &t_lo, &t_hi))
  {
    return RayHit();
  }
  return marchCells(ray, t_lo, t_hi);
}

bool HeightMap::clipRay(const Ray& ray, double t_max, double* t_lo_out, double* t_hi_out) const
{
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.direction;
  double t_lo = 0.0, t_hi = t_max;
  // Only the part of the ray between the floor and the highest column can hit.
  if (std::abs(d.z()) < 1e-15)
  {
    if (o.z() > max_h_ || o.z() < 0.0)
    {
      return false;
    }
  }
  else
  {
    const double t_top = (max_h_ - o.z()) / d.z();
    const double t_floor = -o.z() / d.z();
    t_lo = std::max(t_lo, std::min(t_top, t_floor));
    t_hi = std::min(t_hi, std::max(t_top, t_floor));
  }
  const double lo[2] = {x0_, y0_};
  const double hi[2] = {xMax(), yMax()};
  for (int k = 0; k < 2; ++k)
  {
    if (std::abs(d[k]) < 1e-15)
    {
      if (o[k] < lo[k] || o[k] > hi[k])
      {
        return false;
      }
      continue;
    }
    double ta = (lo[k] - o[k]) / d[k];
    double tb = (hi[k] - o[k]) / d[k];
    if (ta > tb)
    {
      std::swap(ta, tb);
    }
    t_lo = std::max(t_lo, ta);
    t_hi = std::min(t_hi, tb);
  }
  *t_lo_out = t_lo;
  *t_hi_out = t_hi;
  return t_lo < t_hi;
}

RayHit HeightMap::marchCells(const Ray& ray, double t_lo, double t_hi) const
{
  RayHit result;
  const Eigen::Vector3d& o = ray.origin;
  const Eigen::Vector3d& d = ray.direction;
  // Amanatides-Woo traversal of the cells crossed between t_lo and t_hi.
  const Eigen::Vector3d p = ray.at(t_lo);
  int i = std::clamp(static_cast<int>(std::floor((p.x() - x0_) / cell_)), 0, nx_ - 1);
  int j = std::clamp(static_cast<int>(std::floor((p.y() - y0_) / cell_)), 0, ny_ - 1);
  const int step_i = d.x() > 0.0 ? 1 : -1;
  const int step_j = d.y() > 0.0 ? 1 : -1;
  const double inf = std::numeric_limits<double>::infinity();
  double t_next_i = inf, t_next_j = inf, dt_i = inf, dt_j = inf;
  if (std::abs(d.x()) >= 1e-15)
  {
    t_next_i = (x0_ + (i + (step_i > 0 ? 1 : 0)) * cell_ - o.x()) / d.x();
    dt_i = cell_ / std::abs(d.x());
  }
  if (std::abs(d.y()) >= 1e-15)
  {
    t_next_j = (y0_ + (j + (step_j > 0 ? 1 : 0)) * cell_ - o.y()) / d.y();
    dt_j = cell_ / std::abs(d.y());
  }
  double t_enter = t_lo;
  int entered_via = -1;  // -1: first cell, 0: through an x face, 1: through a y face
  while (true)
  {
    const double t_exit = std::min(std::min(t_next_i, t_next_j), t_hi);
    const double h = h_[index(i, j)];
    if (h > 0.0)
    {
      const double z_in = o.z() + t_enter * d.z();
      const double z_out = o.z() + t_exit * d.z();
      if (z_in <= h)
      {
        result.t = std::max(t_enter, kRayEpsilon);
        result.surface = Surface::kHeap;
        if (entered_via == 0)
        {
          result.normal = Eigen::Vector3d(-step_i, 0.0, 0.0);
        }
        else if (entered_via == 1)
        {
          result.normal = Eigen::Vector3d(0.0, -step_j, 0.0);
        }
        else
        {
          result.normal = Eigen::Vector3d::UnitZ();
        }
        return result;
      }
      if (z_out <= h)
      {
        result.t = (h - o.z()) / d.z();
        result.surface = Surface::kHeap;
        result.normal = Eigen::Vector3d::UnitZ();
        return result;
      }
    }
    if (t_exit >= t_hi)
    {
      break;
    }
    if (t_next_i < t_next_j)
    {
      i += step_i;
      t_enter = t_next_i;
      t_next_i += dt_i;
      entered_via = 0;
    }
    else
    {
      j += step_j;
      t_enter = t_next_j;
      t_next_j += dt_j;
      entered_via = 1;
    }
    if (i < 0 || j < 0 || i >= nx_ || j >= ny_)
    {
      break;
    }
  }
  return result;
}

}  // namespace sim
}  // namespace cdpr_printer
