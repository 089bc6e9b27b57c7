#include "cdpr_printer/estimation/wall_localizer.h"

#include "wall_localizer_detail.h"

#include "cdpr_printer/core/angles.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cdpr_printer
{
namespace estimation
{
namespace
{
using detail::format;
using detail::rotate;

int lidarSlot(LidarId id)
{
  return id == LidarId::kSouth ? 1 : 0;
}

}  // namespace

const char* wallName(Wall wall)
{
  switch (wall)
  {
    case Wall::kWest:
      return "WEST";
    case Wall::kEast:
      return "EAST";
    case Wall::kNorth:
      return "NORTH";
  }
  return "unknown";
}

WallLocalizer::WallLocalizer(const core::Geometry& geometry, const LidarModelConfig& lidar,
                             const WallLocalizerConfig& config)
  : geometry_(geometry), lidar_(lidar), config_(config)
{
  const core::WallPlane* planes[3] = {&geometry.walls.west, &geometry.walls.east,
                                      &geometry.walls.north};
  for (int k = 0; k < 3; ++k)
  {
    const Eigen::Vector3d& n = planes[k]->normal;
    const double horizontal = n.head<2>().norm();
    if (!(horizontal > 0.999 * n.norm()))
    {
      throw core::ConfigError(geometry.source, "walls." + planes[k]->name + ".normal",
                              core::formatNumber(n.z()),
                              "the wall localiser needs vertical walls (normal z ~ 0)");
    }
    walls_[k].normal = n.head<2>() / horizontal;
    walls_[k].offset = planes[k]->offset_m / horizontal;
  }
}

bool WallLocalizer::inYawRange(double yaw, const Eigen::Vector2d& range) const
{
  const double y = core::wrapAngle(yaw);
  return y >= range[0] && y <= range[1];
}

double WallLocalizer::referenceTime(const std::vector<ScanInput>& scans,
                                    const LocalizeOptions& options)
{
  double t_ref = options.reference_time_s;
  if (!std::isfinite(t_ref))
  {
    t_ref = -std::numeric_limits<double>::infinity();
    for (const ScanInput& in : scans)
    {
      if (in.scan && in.scan->size() > 0)
      {
        for (int i = 0; i < in.scan->size(); ++i)
        {
          t_ref = std::max(t_ref, in.scan->rayTime(i));
        }
      }
    }
    if (!std::isfinite(t_ref))
    {
      t_ref = 0.0;
    }
  }
  return t_ref;
}

bool WallLocalizer::prepare(const std::vector<ScanInput>& scans, const LocalizeOptions& options,
                            bool lines, ScanStatistics* stats, double* reference_time,
                            std::string* message)
{
  *stats = ScanStatistics();
  prepared_.clear();
  for (auto& l : lines_)
  {
    l.clear();
  }
  std::array<std::vector<LineFit>, 2> raw;
  const double t_ref = referenceTime(scans, options);
  *reference_time = t_ref;
  DrumMotionSample ref_state;
  bool have_motion = options.motion && *options.motion && (*options.motion)(t_ref, &ref_state);
  if (options.motion && *options.motion && !have_motion)
  {
    *message += "drum state unknown at the reference time: scans taken as static; ";
  }
  const Eigen::Vector3d positions[2] = {geometry_.platform.lidar_north.position_m,
                                        geometry_.platform.lidar_south.position_m};
  for (const ScanInput& in : scans)
  {
    if (!in.scan || in.scan->lidar == LidarId::kVertical)
    {
      ++stats->scans_rejected;
      *message += "a scan that is not from a horizontal lidar was ignored; ";
      continue;
    }
    const LaserScan& scan = *in.scan;
    stats->rays += scan.size();
    Eigen::Matrix3d level;
    std::string why;
    if (!levellingRotation(in.gravity_drum, lidar_.max_tilt_deg, &level, &why))
    {
      ++stats->scans_rejected;
      *message += std::string(lidarName(scan.lidar)) + " scan ignored: " + why + "; ";
      continue;
    }
    const int slot = lidarSlot(scan.lidar);
    preprocessHorizontal(scan, positions[slot], level, geometry_.platform, lidar_, &points_,
                         &stats->drops);
    stats->points += static_cast<int>(points_.size());
    for (PlanarPoint& pt : points_)
    {
      Prepared p;
      p.q = pt.q;
      p.db.setZero();
      p.ray = pt.ray;
      p.range = pt.range_m;
      p.z = pt.z_m;
      p.tau = pt.time_s - t_ref;
      DrumMotionSample s;
      if (have_motion && (*options.motion)(pt.time_s, &s))
      {
        const double dyaw = s.yaw_rad - ref_state.yaw_rad;
        p.q = rotate(dyaw, pt.q);
        p.ray = rotate(dyaw, pt.ray);
        p.db = (s.b_world - ref_state.b_world).head<2>();
      }
      else if (have_motion)
      {
        ++stats->rays_not_deskewed;
      }
      prepared_.push_back(p);
      // The lines see the points where they were at the reference time (with the prior yaw
      // for B's displacement; the refinement uses it exactly).
      pt.q = p.q + rotate(-options.prior_yaw_rad, p.db);
      pt.ray = p.ray;
    }
    if (lines)
    {
      scan_lines_.clear();
      const Eigen::Vector2d viewpoint = (level * positions[slot]).head<2>();
      extractLines(points_, scan.angle_increment, scan.size(), viewpoint, scan.lidar, config_,
                   &clusters_, &scan_lines_);
      raw[slot].insert(raw[slot].end(), scan_lines_.begin(), scan_lines_.end());
    }
  }
  if (lines)
  {
    for (int slot = 0; slot < 2; ++slot)
    {
      // Best lines first, so that merging grows from them.
      std::sort(raw[slot].begin(), raw[slot].end(),
                [](const LineFit& a, const LineFit& b) { return a.points > b.points; });
      mergeLines(raw[slot], positions[slot].head<2>(), config_, &lines_[slot]);
      stats->lines += static_cast<int>(lines_[slot].size());
    }
  }
  return !prepared_.empty();
}

bool WallLocalizer::residual(const Eigen::Vector2d& p, double z_world, double gate, Wall* wall,
                             double* r) const
{
  const core::WallWindow& win = geometry_.walls.east_window;
  const double m = config_.window_margin_m;
  double best = std::numeric_limits<double>::infinity();
  double second = best;
  for (int k = 0; k < 3; ++k)
  {
    double s = walls_[k].normal.dot(p) - walls_[k].offset;
    if (k == static_cast<int>(Wall::kEast) && win.depth_m > 0.0)
    {
      const bool y_in = p.y() > win.y_min_m + m && p.y() < win.y_max_m - m;
      const bool y_out = p.y() < win.y_min_m - m || p.y() > win.y_max_m + m;
      const bool z_known = std::isfinite(z_world);
      const bool z_in = z_known && z_world > win.z_min_m + m && z_world < win.z_max_m - m;
      const bool z_out = z_known && (z_world < win.z_min_m - m || z_world > win.z_max_m + m);
      if (!(y_out || z_out))
      {
        if (!(y_in && z_in))
        {
          continue;  // at the window's edge, or height unknown: wall or recess?
        }
        s += win.depth_m;  // the recess is depth_m behind the wall plane
      }
    }
    if (std::abs(s) < std::abs(best))
    {
      second = best;
      best = s;
      *wall = static_cast<Wall>(k);
    }
    else if (std::abs(s) < std::abs(second))
    {
      second = s;
    }
  }
  // Near a corner a point could be on either wall: not used.
  if (!(std::abs(best) <= gate) || std::abs(second) <= gate)
  {
    return false;
  }
  *r = best;
  return true;
}

WallLocalizer::RefineResult WallLocalizer::refine(const PlanarPose& initial,
                                                  double b_height_m) const
{
  // Unknowns: x, y, yaw at the reference time and the yaw rate w over the scans; a point
  // taken tau before is turned by yaw + w tau. |w tau| stays below ~0.02 rad: R(w tau) q is
  // expanded to the second order.
  RefineResult out;
  PlanarPose pose = initial;
  double rate = 0.0;
  const bool estimate_rate = config_.yaw_rate_sigma_rad_s > 0.0;
  const double rate_weight =
      estimate_rate ? 1.0 / (config_.yaw_rate_sigma_rad_s * config_.yaw_rate_sigma_rad_s) : 0.0;
  Eigen::Matrix4d h = Eigen::Matrix4d::Zero();
  double chi2 = 0.0, sum_sq = 0.0;
  for (int iteration = 0; iteration < config_.max_iterations; ++iteration)
  {
    // Wide gates first: the pair's own solution may be a few centimetres off.
    const double gate_scale = iteration == 0 ? 3.0 : (iteration == 1 ? 2.0 : 1.0);
    h.setZero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    chi2 = sum_sq = 0.0;
    out.used = out.north = out.side = 0;
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    const Eigen::Vector2d b(pose.x, pose.y);
    for (const Prepared& pt : prepared_)
    {
      const double e = rate * pt.tau;
      const Eigen::Vector2d jq(-pt.q.y(), pt.q.x());
      const Eigen::Vector2d q = pt.q * (1.0 - 0.5 * e * e) + e * jq;
      const Eigen::Vector2d rq(c * q.x() - s * q.y(), s * q.x() + c * q.y());
      const Eigen::Vector2d p = b + pt.db + rq;
      const double sigma_measured = lidar_.sigma(pt.range);
      const double gate =
          gate_scale * std::max(config_.gate_min_m, config_.gate_sigma * sigma_measured);
      Wall wall;
      double r = 0.0;
      if (!residual(p, b_height_m + pt.z, gate, &wall, &r))
      {
        continue;
      }
      const Eigen::Vector2d& n = walls_[static_cast<int>(wall)].normal;
      const double cos_incidence = n.dot(Eigen::Vector2d(c * pt.ray.x() - s * pt.ray.y(),
                                                         s * pt.ray.x() + c * pt.ray.y()));
      // The noise of the range the wall is at, not of the measured one: weights from the
      // measured range would favour the short draws and pull every wall closer.
      const double expected_range =
          std::abs(cos_incidence) > 0.2 ? pt.range - r / cos_incidence : pt.range;
      const double sigma = lidar_.sigma(expected_range);
      // Range noise seen across the wall, with a floor for grazing rays (beam width).
      const double w = 1.0 / (sigma * sigma * (cos_incidence * cos_incidence + 0.05));
      const double dyaw = n.dot(Eigen::Vector2d(-rq.y(), rq.x()));
      const Eigen::Vector4d j(n.x(), n.y(), dyaw, estimate_rate ? pt.tau * dyaw : 0.0);
      h += w * j * j.transpose();
      g += w * r * j;
      chi2 += w * r * r;
      sum_sq += r * r;
      ++out.used;
      if (wall == Wall::kNorth)
      {
        ++out.north;
      }
      else
      {
        ++out.side;
      }
    }
    if (out.north < config_.min_points_per_direction ||
        out.side < config_.min_points_per_direction)
    {
      out.ok = false;
      out.message = "not observable: " + std::to_string(out.north) + " points on NORTH, " +
                    std::to_string(out.side) + " on WEST/EAST (need " +
                    std::to_string(config_.min_points_per_direction) + " each)";
      return out;
    }
    // The rate's prior (zero beyond what the motion callback told); without it, w is fixed.
    h(3, 3) += estimate_rate ? rate_weight : 1.0;
    g(3) += rate_weight * rate;
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(h);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0))
    {
      out.ok = false;
      out.message = "not observable: singular normal equations";
      return out;
    }
    const Eigen::Vector4d step = -ldlt.solve(g);
    pose.x += step.x();
    pose.y += step.y();
    pose.yaw = core::wrapAngle(pose.yaw + step.z());
    rate += step.w();
    if (iteration >= 2 && step.head<2>().norm() < 1e-6 && std::abs(step.z()) < 1e-7)
    {
      break;
    }
  }
  out.ok = true;
  out.pose = pose;
  out.yaw_rate = rate;
  const double dof = std::max(1, out.used - 4);
  const Eigen::Matrix4d cov = h.inverse() * std::max(1.0, chi2 / dof);
  out.covariance = cov.topLeftCorner<3, 3>();
  out.rms = std::sqrt(sum_sq / std::max(1, out.used));
  return out;
}

Fix WallLocalizer::track(const std::vector<ScanInput>& scans, const PlanarPose& predicted,
                         const LocalizeOptions& options)
{
  Fix fix;
  std::string message;
  LocalizeOptions o = options;
  o.prior_yaw_rad = predicted.yaw;
  if (!prepare(scans, o, false, &fix.stats, &fix.reference_time_s, &message))
  {
    fix.message = message + "no usable points";
    return fix;
  }
  const RefineResult r = refine(predicted, options.b_height_m);
  fix.points_used = r.used;
  fix.points_north = r.north;
  fix.points_side = r.side;
  if (!r.ok)
  {
    fix.message = message + r.message;
    return fix;
  }
  const double jump = std::hypot(r.pose.x - predicted.x, r.pose.y - predicted.y);
  const double yaw_jump = std::abs(core::wrapAngle(r.pose.yaw - predicted.yaw));
  if (jump > config_.max_jump_m || yaw_jump > config_.max_yaw_jump_rad)
  {
    fix.message = message + format("fix refused: %.3f m and %.2f deg from the prediction", jump,
                                   yaw_jump * 180.0 / M_PI);
    fix.pose = r.pose;
    return fix;
  }
  fix.ok = true;
  fix.pose = r.pose;
  fix.covariance = r.covariance;
  fix.rms_m = r.rms;
  fix.yaw_rate = r.yaw_rate;
  fix.message = message + std::to_string(r.used) + " points";
  return fix;
}

int WallLocalizer::choose(const std::vector<Candidate>& candidates, double x, double y,
                          bool has_x, bool has_y, double* distance, std::string* message) const
{
  if (!has_x && !has_y)
  {
    *message = "no measurement: give x, y or both";
    return -1;
  }
  if ((has_x && !std::isfinite(x)) || (has_y && !std::isfinite(y)))
  {
    *message = "the measurement is not a finite number";
    return -1;
  }
  if (candidates.empty())
  {
    *message = "no candidate to confirm yet";
    return -1;
  }
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < candidates.size(); ++k)
  {
    const double dx = has_x ? candidates[k].pose.x - x : 0.0;
    const double dy = has_y ? candidates[k].pose.y - y : 0.0;
    const double d = std::hypot(dx, dy);
    if (d < best_d)
    {
      best_d = d;
      best = static_cast<int>(k);
    }
  }
  *distance = best_d;
  if (best_d > config_.confirm_max_distance_m)
  {
    *message = format("refused: the measurement is %.3f m from the nearest candidate (limit %.3f m)",
                      best_d, config_.confirm_max_distance_m);
    return -1;
  }
  *message = format("candidate %.0f chosen, %.3f m from the measurement", best, best_d);
  return best;
}

}  // namespace estimation
}  // namespace cdpr_printer
