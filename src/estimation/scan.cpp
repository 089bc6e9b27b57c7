#include "cdpr_printer/estimation/scan.h"

#include <cmath>
#include <cstdio>

namespace cdpr_printer
{
namespace estimation
{
const char* lidarName(LidarId id)
{
  switch (id)
  {
    case LidarId::kNorth:
      return "north";
    case LidarId::kSouth:
      return "south";
    case LidarId::kVertical:
      return "vertical";
  }
  return "unknown";
}

bool parseLidarName(const std::string& name, LidarId* id)
{
  for (LidarId candidate : {LidarId::kNorth, LidarId::kSouth, LidarId::kVertical})
  {
    if (name == lidarName(candidate))
    {
      *id = candidate;
      return true;
    }
  }
  return false;
}

LaserScan scanFromDriver(LidarId lidar, double stamp_s, float angle_min, float angle_increment,
                         float time_increment, float scan_time, float range_min, float range_max,
                         const std::vector<float>& ranges, bool clockwise)
{
  LaserScan s;
  s.lidar = lidar;
  s.stamp_s = stamp_s;
  s.angle_min = angle_min;
  s.angle_increment = angle_increment;
  s.range_min = range_min;
  s.range_max = range_max > 0.0f ? static_cast<double>(range_max)
                                 : std::numeric_limits<double>::infinity();
  s.ranges = ranges;
  double dt = time_increment;
  if (!(dt > 0.0) && scan_time > 0.0f && ranges.size() > 1)
  {
    dt = scan_time / static_cast<double>(ranges.size() - 1);
  }
  if (std::isfinite(dt) && dt > 0.0)
  {
    setRayTimes(dt, clockwise, &s);
  }
  return s;
}

bool gravityFromSpecificForce(const Eigen::Vector3d& specific_force, Eigen::Vector3d* gravity)
{
  if (!specific_force.allFinite() || !(specific_force.norm() > 1e-6))
  {
    return false;
  }
  *gravity = -specific_force.normalized();
  return true;
}

void setRayTimes(double time_increment_s, bool clockwise, LaserScan* scan)
{
  const int n = scan->size();
  scan->time_offset_s.resize(n);
  for (int i = 0; i < n; ++i)
  {
    const int order = clockwise ? n - 1 - i : i;
    scan->time_offset_s[i] = static_cast<float>(order * time_increment_s);
  }
}

DropCounts& DropCounts::operator+=(const DropCounts& o)
{
  no_return += o.no_return;
  below_min += o.below_min;
  above_max += o.above_max;
  on_drum += o.on_drum;
  return *this;
}

bool levellingRotation(const Eigen::Vector3d& gravity_drum, double max_tilt_deg,
                       Eigen::Matrix3d* drum_to_level, std::string* why)
{
  const double norm = gravity_drum.norm();
  if (!gravity_drum.allFinite() || !(norm > 1e-9))
  {
    if (why)
    {
      *why = "gravity direction is not a finite non-zero vector";
    }
    return false;
  }
  const Eigen::Vector3d up = -gravity_drum / norm;
  const double tilt_deg = std::acos(std::max(-1.0, std::min(1.0, up.z()))) * 180.0 / M_PI;
  if (tilt_deg > max_tilt_deg)
  {
    if (why)
    {
      char text[128];
      std::snprintf(text, sizeof(text),
                    "gravity direction is %.1f deg from the drum axis (limit %.1f deg)", tilt_deg,
                    max_tilt_deg);
      *why = text;
    }
    return false;
  }
  // Rows: the levelled axes in drum coordinates. x: the drum's x axis projected on the
  // horizontal plane, which is what defines the yaw.
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - up.x() * up;
  x.normalize();
  const Eigen::Vector3d y = up.cross(x);
  drum_to_level->row(0) = x.transpose();
  drum_to_level->row(1) = y.transpose();
  drum_to_level->row(2) = up.transpose();
  return true;
}

Eigen::Vector3d rayDirectionDrum(const LaserScan& scan, int i)
{
  const double a = scan.angle(i);
  if (scan.lidar == LidarId::kVertical)
  {
    return Eigen::Vector3d(std::cos(a), 0.0, std::sin(a));
  }
  return Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
}

bool usableRange(const LaserScan& scan, int i, const LidarModelConfig& model, double* range,
                 DropCounts* drops)
{
  const double r = scan.ranges[i];
  if (!std::isfinite(r) || r == 0.0)
  {
    ++drops->no_return;
    return false;
  }
  const double lo = std::max(scan.range_min, model.range_min_m);
  const double hi = std::min(scan.range_max, model.range_max_m);
  if (r < lo)
  {
    ++drops->below_min;
    return false;
  }
  if (r > hi)
  {
    ++drops->above_max;
    return false;
  }
  *range = r;
  return true;
}

bool onDrum(const Eigen::Vector3d& p_drum, const core::PlatformConfig& platform,
            const LidarModelConfig& model)
{
  const double radius = model.drum_exclusion_radius_m;
  return p_drum.head<2>().squaredNorm() < radius * radius &&
         p_drum.z() < model.drum_exclusion_margin_m &&
         p_drum.z() > -platform.valve_below_b_m - model.drum_exclusion_margin_m;
}

namespace
{
/// Calls visit(i, range, ray direction, point) in the drum frame for every usable return that
/// is not on the drum itself; counts the others in `drops`.
template <class Visit>
void forEachReturn(const LaserScan& scan, const Eigen::Vector3d& lidar_position_drum,
                   const core::PlatformConfig& platform, const LidarModelConfig& model,
                   DropCounts* drops, Visit visit)
{
  for (int i = 0; i < scan.size(); ++i)
  {
    double r = 0.0;
    if (!usableRange(scan, i, model, &r, drops))
    {
      continue;
    }
    const Eigen::Vector3d u = rayDirectionDrum(scan, i);
    const Eigen::Vector3d p_drum = lidar_position_drum + r * u;
    if (onDrum(p_drum, platform, model))
    {
      ++drops->on_drum;
      continue;
    }
    visit(i, r, u, p_drum);
  }
}
}  // namespace

void preprocessHorizontal(const LaserScan& scan, const Eigen::Vector3d& lidar_position_drum,
                          const Eigen::Matrix3d& drum_to_level,
                          const core::PlatformConfig& platform, const LidarModelConfig& model,
                          std::vector<PlanarPoint>* out, DropCounts* drops)
{
  out->clear();
  forEachReturn(scan, lidar_position_drum, platform, model, drops,
                [&](int i, double r, const Eigen::Vector3d& u, const Eigen::Vector3d& p_drum)
                {
                  PlanarPoint pt;
                  const Eigen::Vector3d p_level = drum_to_level * p_drum;
                  pt.q = p_level.head<2>();
                  pt.z_m = p_level.z();
                  const Eigen::Vector2d ray = (drum_to_level * u).head<2>();
                  const double ray_norm = ray.norm();
                  pt.ray = ray_norm > 1e-9 ? Eigen::Vector2d(ray / ray_norm) : Eigen::Vector2d(1.0, 0.0);
                  pt.range_m = r;
                  pt.sigma_m = model.sigma(r);
                  pt.time_s = scan.rayTime(i);
                  pt.index = i;
                  out->push_back(pt);
                });
}

void preprocessVertical(const LaserScan& scan, const Eigen::Vector3d& lidar_position_drum,
                        const Eigen::Matrix3d& drum_to_level, const core::PlatformConfig& platform,
                        const LidarModelConfig& model, std::vector<SpacePoint>* out,
                        DropCounts* drops)
{
  out->clear();
  forEachReturn(scan, lidar_position_drum, platform, model, drops,
                [&](int i, double r, const Eigen::Vector3d& u, const Eigen::Vector3d& p_drum)
                {
                  SpacePoint pt;
                  pt.p = drum_to_level * p_drum;
                  pt.off_axis_rad = std::acos(std::max(-1.0, std::min(1.0, -u.z())));
                  pt.range_m = r;
                  pt.sigma_m = model.sigma(r);
                  pt.time_s = scan.rayTime(i);
                  pt.index = i;
                  out->push_back(pt);
                });
}

}  // namespace estimation
}  // namespace cdpr_printer
