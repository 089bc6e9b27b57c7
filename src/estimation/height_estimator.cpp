#include "cdpr_printer/estimation/height_estimator.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
namespace
{
// Below this extent along the scan plane the floor's slope is not measurable: level fit.
constexpr double kMinSpanForSlope_m = 0.15;
}  // namespace

HeightEstimator::HeightEstimator(const core::Geometry& geometry, const LidarModelConfig& lidar,
                                 const HeightEstimatorConfig& config)
  : geometry_(geometry), lidar_(lidar), config_(config)
{
}

bool HeightEstimator::levelledPoints(const LaserScan& scan, const Eigen::Vector3d& gravity_drum,
                                     std::vector<SpacePoint>* out, DropCounts* drops,
                                     std::string* why) const
{
  out->clear();
  if (scan.lidar != LidarId::kVertical)
  {
    *why = std::string("a ") + lidarName(scan.lidar) + " scan is not the vertical lidar's";
    return false;
  }
  Eigen::Matrix3d level;
  if (!levellingRotation(gravity_drum, lidar_.max_tilt_deg, &level, why))
  {
    return false;
  }
  preprocessVertical(scan, geometry_.platform.lidar_vertical.position_m, level, geometry_.platform,
                     lidar_, out, drops);
  return true;
}

void HeightEstimator::markFlanks(double a, double b, bool active)
{
  // A heap's flank: successive returns that stand, on average, clearly above the floor line
  // (the mean of kFlankWindow normalised residuals has a sigma of 1 / sqrt(kFlankWindow)).
  constexpr int kFlankWindow = 5;
  constexpr double kFlankMean = 1.0;
  const int n = static_cast<int>(cone_.size());
  flank_.assign(n, 0);
  if (!active)
  {
    return;
  }
  normalised_.resize(n);
  for (int m = 0; m < n; ++m)
  {
    const SpacePoint& pt = points_[cone_[m]];
    const double sz = pt.sigma_m * std::cos(pt.off_axis_rad);
    normalised_[m] = (pt.p.z() - (a + b * pt.p.x())) / sz;
  }
  for (int m = 0; m < n; ++m)
  {
    const int first = std::max(0, std::min(m - kFlankWindow / 2, n - kFlankWindow));
    const int last = std::min(n, first + kFlankWindow);
    double sum = 0.0;
    for (int j = first; j < last; ++j)
    {
      sum += normalised_[j];
    }
    flank_[m] = (last - first == kFlankWindow && sum / kFlankWindow > kFlankMean) ? 1 : 0;
  }
}

HeightResult HeightEstimator::estimate(const LaserScan& scan, const Eigen::Vector3d& gravity_drum,
                                       const NearKnownStructure& near_structure)
{
  HeightResult result = estimateInCone(scan, gravity_drum, near_structure, false);
  // Too few floor returns near the floor level in the cone (a heap over much of it): the
  // floor within the wide cone, whose returns have about the same vertical noise.
  if (!result.ok && !result.wide_cone && result.floor_points_short)
  {
    const HeightResult wide = estimateInCone(scan, gravity_drum, near_structure, true);
    if (wide.ok)
    {
      return wide;
    }
  }
  return result;
}

HeightResult HeightEstimator::estimateInCone(const LaserScan& scan,
                                             const Eigen::Vector3d& gravity_drum,
                                             const NearKnownStructure& near_structure, bool wide)
{
  HeightResult result;
  result.time_s = scan.stamp_s;
  std::string why;
  if (!levelledPoints(scan, gravity_drum, &points_, &result.drops, &why))
  {
    result.message = why;
    return result;
  }
  // Returns on or beside the laid track are left out: a ridge as low as the noise still pulls
  // the floor up. When the cone lies along or across the track few remain (a fix on a dozen
  // returns has twice the noise), and the floor is looked for beside the track out to a wider
  // cone, whose returns have about the same vertical noise (the range's, times cos).
  int near_track = selectCone(near_structure, wide ? config_.wide_cone_half_angle_rad : config_.cone_half_angle_rad);
  result.wide_cone = wide;
  result.cone_points = static_cast<int>(cone_.size());
  const int support =
      std::max(config_.min_floor_points,
               static_cast<int>(std::ceil(config_.floor_support_fraction * cone_.size())));
  if (static_cast<int>(cone_.size()) < support)
  {
    result.message = "floor not found: " + std::to_string(cone_.size()) +
                     " returns within the cone (need " + std::to_string(support) + ")";
    return result;
  }
  if (!wide && static_cast<int>(cone_.size()) - near_track <
                   std::max(support, config_.min_cone_floor_points))
  {
    result.wide_cone = true;
    near_track = selectCone(near_structure, config_.wide_cone_half_angle_rad);
    if (static_cast<int>(cone_.size()) - near_track < support)
    {
      result.message = "floor hidden by the laid track: " +
                       std::to_string(static_cast<int>(cone_.size()) - near_track) +
                       " returns beside it within " +
                       std::to_string(static_cast<int>(
                           std::lround(config_.wide_cone_half_angle_rad * 180.0 / M_PI))) +
                       " deg of the axis (need " + std::to_string(support) + ")";
      return result;
    }
  }
  result.excluded_points = near_track;
  double sigma_typ = 0.0;
  const double level = floorLevel(support, &sigma_typ);
  if (!std::isfinite(level))
  {
    result.message = "floor not found: no level holds " + std::to_string(support) + " returns";
    return result;
  }
  FloorLine floor;
  if (!fitFloor(level, &floor))
  {
    result.floor_points_short = true;
    result.message = "floor not found: " + std::to_string(floor.used) + " returns near the floor level";
    return result;
  }
  const double a = floor.a, b = floor.b;
  const int used = floor.used;
  const Eigen::Matrix2d& cov = floor.covariance;
  result.time_s = floor.timed > 0 ? floor.mean_time_s : scan.stamp_s;
  result.floor_points = used;
  result.floor_slope = b;
  // Under B (x = 0 of the levelled frame) the floor is at z = a below B.
  result.z_m = config_.floor_z_m - a;
  result.variance_m2 = cov(0, 0);
  result.ok = true;
  measureStructure(floor, sigma_typ, &result);
  result.message = std::to_string(used) + " floor points of " + std::to_string(cone_.size()) +
                   " in the cone (" + std::to_string(result.excluded_points) +
                   " beside the laid track left out" +
                   (result.wide_cone ? ", the cone along it: the wide cone's" : "") + "), " +
                   std::to_string(result.structure_points) +
                   " structure points";
  return result;
}

double HeightEstimator::squaredNoiseBelow(double a, double b, double lo, int* count) const
{
  double below_sq = 0.0;
  int below = 0;
  for (std::size_t m = 0; m < cone_.size(); ++m)
  {
    const SpacePoint& pt = points_[cone_[m]];
    const double sz = pt.sigma_m * std::cos(pt.off_axis_rad);
    const double r = pt.p.z() - (a + b * pt.p.x());
    if (!excluded_[m] && r < 0.0 && r >= -lo * sz)
    {
      below_sq += (r / sz) * (r / sz);
      ++below;
    }
  }
  *count = below;
  return below_sq;
}

int HeightEstimator::selectCone(const NearKnownStructure& near_structure, double half_angle_rad)
{
  cone_.clear();
  excluded_.clear();
  int near_track = 0;
  for (int k = 0; k < static_cast<int>(points_.size()); ++k)
  {
    if (points_[k].off_axis_rad <= half_angle_rad)
    {
      const bool near = near_structure && near_structure(points_[k]);
      cone_.push_back(k);
      excluded_.push_back(near ? 1 : 0);
      near_track += near ? 1 : 0;
    }
  }
  return near_track;
}

double HeightEstimator::floorLevel(int support, double* sigma_typ_out)
{
  // The lowest level with enough support: slide a window of the noise's width up the
  // sorted heights.
  sorted_.clear();
  double sigma_sum = 0.0;
  for (std::size_t m = 0; m < cone_.size(); ++m)
  {
    if (excluded_[m])
    {
      continue;
    }
    sorted_.push_back(points_[cone_[m]].p.z());
    sigma_sum += points_[cone_[m]].sigma_m;
  }
  std::sort(sorted_.begin(), sorted_.end());
  const double sigma_typ = sigma_sum / std::max<std::size_t>(1, sorted_.size());
  *sigma_typ_out = sigma_typ;
  const double width = 2.0 * config_.floor_inlier_sigma * sigma_typ;
  double level = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0, j = 0; i < sorted_.size(); ++i)
  {
    j = std::max(j, i);
    while (j + 1 < sorted_.size() && sorted_[j + 1] <= sorted_[i] + width)
    {
      ++j;
    }
    if (static_cast<int>(j - i + 1) >= support)
    {
      level = sorted_[(i + j) / 2];
      break;
    }
  }
  return level;
}

bool HeightEstimator::fitFloor(double level, FloorLine* out)
{
  // Weighted line z = a + b x through the floor points, refitted with the points near it.
  // The band is narrower above the line than below: what lies above may be a heap's flank.
  // The mean of the noise kept in [-lo, hi] sigmas is c sigma, removed from every point;
  // sigma is the model's times kappa, measured from the points below the line (pure floor).
  const double lo = config_.floor_inlier_sigma, hi = config_.floor_upper_sigma;
  auto pdf = [](double u) { return std::exp(-0.5 * u * u) / std::sqrt(2.0 * M_PI); };
  auto cdf = [](double u) { return 0.5 * std::erfc(-u / std::sqrt(2.0)); };
  const double c = (pdf(-lo) - pdf(hi)) / (cdf(hi) - cdf(-lo));
  // E[u^2 | -lo < u < 0] of a standard normal.
  const double lower_second_moment = (0.5 - cdf(-lo) - lo * pdf(lo)) / (0.5 - cdf(-lo));
  auto inlier = [lo, hi](double r, double sz) { return r >= -lo * sz && r <= hi * sz; };
  double kappa = 1.0;
  double a = level, b = 0.0;
  Eigen::Matrix2d h = Eigen::Matrix2d::Identity();
  double chi2 = 0.0;
  int used = 0;
  for (int iteration = 0; iteration < 5; ++iteration)
  {
    h.setZero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    double x_min = std::numeric_limits<double>::infinity(), x_max = -x_min;
    used = 0;
    int below = 0;
    const double below_sq = squaredNoiseBelow(a, b, lo, &below);
    if (iteration > 0 && below >= 3)
    {
      kappa = std::min(3.0, std::sqrt(below_sq / below / lower_second_moment));
    }
    markFlanks(a, b, iteration > 0);
    for (std::size_t m = 0; m < cone_.size(); ++m)
    {
      const SpacePoint& pt = points_[cone_[m]];
      // Vertical component of the range noise.
      const double sz = pt.sigma_m * std::cos(pt.off_axis_rad);
      const double r = pt.p.z() - (a + b * pt.p.x());
      if (excluded_[m] || !inlier(r, sz) || flank_[m])
      {
        continue;
      }
      const double w = 1.0 / (sz * sz);
      const Eigen::Vector2d j(1.0, pt.p.x());
      h += w * j * j.transpose();
      g += w * (pt.p.z() - c * kappa * sz) * j;
      x_min = std::min(x_min, pt.p.x());
      x_max = std::max(x_max, pt.p.x());
      ++used;
    }
    if (used < config_.min_floor_points)
    {
      out->used = used;
      return false;
    }
    const double a_old = a, b_old = b;
    if (config_.extrapolate_under_b && x_max - x_min >= kMinSpanForSlope_m)
    {
      const Eigen::Vector2d ab = h.ldlt().solve(g);
      a = ab[0];
      b = ab[1];
    }
    else
    {
      a = g[0] / h(0, 0);
      b = 0.0;
      h(0, 1) = h(1, 0) = 0.0;
      h(1, 1) = 1.0;
    }
    if (std::abs(a - a_old) < 1e-6 && std::abs(b - b_old) < 1e-6)
    {
      break;
    }
  }
  chi2 = 0.0;
  double time_sum = 0.0;
  int timed = 0;
  for (std::size_t m = 0; m < cone_.size(); ++m)
  {
    const SpacePoint& pt = points_[cone_[m]];
    const double sz = pt.sigma_m * std::cos(pt.off_axis_rad);
    const double r = pt.p.z() - (a + b * pt.p.x());
    if (!excluded_[m] && inlier(r, sz) && !flank_[m])
    {
      chi2 += (r - c * kappa * sz) * (r - c * kappa * sz) / (sz * sz);
      time_sum += pt.time_s;
      ++timed;
    }
  }
  out->a = a;
  out->b = b;
  out->used = used;
  out->timed = timed;
  out->mean_time_s = timed > 0 ? time_sum / timed : 0.0;
  out->covariance = h.inverse() * std::max(1.0, chi2 / std::max(1, used - 2));
  return true;
}

void HeightEstimator::measureStructure(const FloorLine& floor, double sigma_typ,
                                       HeightResult* result)
{
  const double a = floor.a, b = floor.b;
  const Eigen::Matrix2d& cov = floor.covariance;
  // Structure near B's vertical projection.
  sorted_.clear();
  for (const SpacePoint& pt : points_)
  {
    // Above the valve's bottom it is not structure under the drum (ceiling, walls).
    if (pt.p.head<2>().norm() > config_.fictive_radius_m ||
        pt.p.z() > -geometry_.platform.valve_below_b_m)
    {
      continue;
    }
    const double height = pt.p.z() - (a + b * pt.p.x());
    const double sz = std::max(lidar_.range_sigma_abs_m, pt.sigma_m * std::abs(std::cos(pt.off_axis_rad)));
    if (height > config_.structure_sigma * sz)
    {
      sorted_.push_back(height);
    }
  }
  result->structure_points = static_cast<int>(sorted_.size());
  if (result->structure_points >= config_.min_structure_points)
  {
    // The top of what is seen: the median of its highest quarter (at least 3 points).
    std::sort(sorted_.begin(), sorted_.end());
    const std::size_t top = std::max<std::size_t>(3, sorted_.size() / 4);
    const std::size_t first = sorted_.size() - std::min(top, sorted_.size());
    result->fictive_height_m = sorted_[first + (sorted_.size() - first) / 2];
    result->fictive_variance_m2 = sigma_typ * sigma_typ / (sorted_.size() - first) + cov(0, 0);
  }
  else
  {
    result->fictive_height_m = 0.0;
    result->fictive_variance_m2 = cov(0, 0);
  }
}

}  // namespace estimation
}  // namespace cdpr_printer
