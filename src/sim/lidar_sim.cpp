#include "cdpr_printer/sim/lidar_sim.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cdpr_printer
{
namespace sim
{
namespace
{
constexpr float kInf = std::numeric_limits<float>::infinity();
}

LidarSim::LidarSim(const LidarConfig& config, std::uint64_t seed) : config_(config), rng_(seed)
{
  if (config.points_per_revolution < 3 || !(config.rate_hz > 0.0) || !(config.range_min_m >= 0.0) ||
      !(config.range_max_m > config.range_min_m))
  {
    throw std::invalid_argument("LidarSim " + config.name + ": invalid points, rate or ranges");
  }
  config_.lidar_to_drum.normalize();
  n_ = config.points_per_revolution;
  // rplidar_ros: angle_min = -pi, angle_max = +pi, increment over N - 1 intervals.
  angle_min_ = -M_PI;
  angle_increment_ = 2.0 * M_PI / (n_ - 1);
  period_s_ = 1.0 / config.rate_hz;
  sample_dt_s_ = period_s_ / (n_ - 1);
  dir_drum_.resize(n_);
  mask_range_.assign(n_, kNoHit);
  for (int i = 0; i < n_; ++i)
  {
    dir_drum_[i] = config_.lidar_to_drum * directionLidar(i);
    const Ray ray{config_.position_drum, dir_drum_[i]};
    for (const DrumMaskCylinder& m : config_.masks)
    {
      const double t = intersectCylinder(ray, m.base_drum, m.axis_drum.normalized(), m.radius_m,
                                         m.length_m, kNoHit);
      mask_range_[i] = std::min(mask_range_[i], t);
    }
  }
  initScan(&building_);
  initScan(&done_);
  reset(0.0);
}

Eigen::Vector3d LidarSim::directionLidar(int index) const
{
  const double a = angleOf(index);
  return Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
}

void LidarSim::initScan(LaserScanData* scan) const
{
  scan->angle_min = static_cast<float>(angle_min_);
  scan->angle_max = static_cast<float>(angle_min_ + (n_ - 1) * angle_increment_);
  scan->angle_increment = static_cast<float>(angle_increment_);
  scan->time_increment = static_cast<float>(sample_dt_s_);
  scan->scan_time = static_cast<float>(period_s_);
  scan->range_min = static_cast<float>(config_.range_min_m);
  scan->range_max = static_cast<float>(config_.range_max_m);
  scan->reverse_time_order = config_.clockwise;
  scan->ranges.assign(n_, kInf);
  scan->intensities.assign(n_, 0.0f);
  scan->time_offset_s.assign(n_, 0.0f);
}

void LidarSim::reset(double t0_s)
{
  grid_t0_s_ = t0_s + config_.phase_s;
  revolution_ = 0;
  next_order_ = 0;
  have_prev_ = false;
}

float LidarSim::measure(int index, const DrumPose& pose, const Room& room, bool noisy,
                        float* intensity)
{
  if (intensity)
  {
    *intensity = 0.0f;
  }
  if (blackout_)
  {
    return kInf;
  }
  const Ray ray{pose.toWorld(config_.position_drum), pose.drum_to_world * dir_drum_[index]};
  const RayHit hit = room.castRay(ray, config_.range_max_m);
  double range = hit.t;
  double cos_incidence = hit.hit() ? std::abs(hit.normal.dot(ray.direction)) : 1.0;
  if (mask_range_[index] < range)
  {
    range = mask_range_[index];
    cos_incidence = 1.0;
  }
  if (!(range >= config_.range_min_m && range <= config_.range_max_m))
  {
    return kInf;  // rplidar reports 0 (no return) which the driver turns into +inf
  }
  if (noisy)
  {
    const double incidence_deg = std::acos(std::min(1.0, cos_incidence)) * 180.0 / M_PI;
    double p_drop = config_.dropout_probability;
    if (incidence_deg > config_.grazing_angle_deg && config_.grazing_angle_deg < 90.0)
    {
      p_drop = std::max(
          p_drop, (incidence_deg - config_.grazing_angle_deg) / (90.0 - config_.grazing_angle_deg));
    }
    // Both draws always happen, so the random stream does not depend on the outcome.
    const double u = rng_.uniform();
    const double g = rng_.gaussian();
    if (u < p_drop)
    {
      return kInf;
    }
    const double sigma = std::hypot(config_.range_sigma_abs_m, config_.range_sigma_rel * range);
    range += sigma * g;
    if (config_.range_quantum_m > 0.0)
    {
      range = std::round(range / config_.range_quantum_m) * config_.range_quantum_m;
    }
    if (!(range >= config_.range_min_m && range <= config_.range_max_m))
    {
      return kInf;
    }
  }
  if (intensity)
  {
    // rplidar_ros publishes quality >> 2; the A1 reports 47 for a good return.
    *intensity = static_cast<float>(static_cast<int>(47.0 * cos_incidence + 0.5) >> 2);
  }
  return static_cast<float>(range);
}

void LidarSim::castOrder(int order, const DrumPose& pose, const Room& room, LaserScanData* scan)
{
  const int i = indexOfOrder(order);
  float intensity = 0.0f;
  scan->ranges[i] = measure(i, pose, room, true, &intensity);
  scan->intensities[i] = intensity;
  scan->time_offset_s[i] = static_cast<float>(order * sample_dt_s_);
}

bool LidarSim::advance(double t_s, const DrumPose& pose, const Room& room)
{
  if (!std::isfinite(t_s))
  {
    return false;
  }
  if (!have_prev_)
  {
    // Start with the first revolution that begins at or after now: every scan is complete.
    const double k = std::ceil((t_s - grid_t0_s_) / period_s_ - 1e-9);
    revolution_ = k > 0.0 ? static_cast<std::uint64_t>(k) : 0;
    next_order_ = 0;
    have_prev_ = true;
    prev_t_s_ = t_s;
    prev_pose_ = pose;
  }
  bool completed = false;
  const double span = t_s - prev_t_s_;
  while (true)
  {
    const double rev_start = grid_t0_s_ + static_cast<double>(revolution_) * period_s_;
    const double ts = rev_start + next_order_ * sample_dt_s_;
    if (ts > t_s + 1e-12)
    {
      break;
    }
    if (t_s - ts > 2.0 * period_s_)
    {
      // Called after a long gap: skip to the revolution containing now.
      revolution_ = static_cast<std::uint64_t>(std::floor((t_s - grid_t0_s_) / period_s_)) + 1;
      next_order_ = 0;
      continue;
    }
    const double s = span > 0.0 ? (ts - prev_t_s_) / span : 1.0;
    castOrder(next_order_, interpolatePose(prev_pose_, pose, s), room, &building_);
    if (++next_order_ == n_)
    {
      building_.stamp_s = rev_start;
      building_.sequence = scans_done_;
      std::swap(building_, done_);
      ++scans_done_;
      ++revolution_;
      next_order_ = 0;
      completed = true;
    }
  }
  prev_t_s_ = t_s;
  prev_pose_ = pose;
  return completed;
}

void LidarSim::generateScan(double t_start_s, const std::function<DrumPose(double)>& pose_at,
                            const Room& room, LaserScanData* out)
{
  if (static_cast<int>(out->ranges.size()) != n_)
  {
    initScan(out);
  }
  for (int order = 0; order < n_; ++order)
  {
    castOrder(order, pose_at(t_start_s + order * sample_dt_s_), room, out);
  }
  out->stamp_s = t_start_s;
}

}  // namespace sim
}  // namespace cdpr_printer
