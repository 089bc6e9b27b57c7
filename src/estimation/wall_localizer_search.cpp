// The wall localiser's global search: candidate poses from pairs of lines (one on NORTH, one on
// WEST or EAST), each refined against every point, the duplicates merged.
#include "cdpr_printer/estimation/wall_localizer.h"

#include "wall_localizer_detail.h"

#include "cdpr_printer/core/angles.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace estimation
{
using detail::format;
using detail::rotate;

LocalizeResult WallLocalizer::localize(const std::vector<ScanInput>& scans,
                                       const LocalizeOptions& options)
{
  LocalizeResult result;
  std::string message;
  if (!prepare(scans, options, true, &result.stats, &result.reference_time_s, &message))
  {
    result.message = message + "no usable points";
    return result;
  }
  const Eigen::Vector2d range =
      options.yaw_range_rad.allFinite() ? options.yaw_range_rad : config_.yaw_range_rad;
  const std::vector<Candidate> refined = refineCandidates(pairCandidates(range), options);
  result.candidates = refined;
  result.ok = !refined.empty();
  if (!result.ok)
  {
    message += std::to_string(result.stats.lines) + " lines, no (NORTH, WEST/EAST) pair with a yaw in [" +
               format("%.1f, %.1f] deg", range[0] * 180.0 / M_PI, range[1] * 180.0 / M_PI);
  }
  else
  {
    message += std::to_string(refined.size()) + " candidate(s) from " +
               std::to_string(result.stats.lines) + " lines";
  }
  result.message = message;
  return result;
}

std::vector<WallLocalizer::RawCandidate> WallLocalizer::pairCandidates(const Eigen::Vector2d& range) const
{
  auto yaw_for = [this](const LineFit& line, Wall wall)
  {
    // The line's normal points from the lidar to the wall, the wall's into the room.
    const Eigen::Vector2d& n = walls_[static_cast<int>(wall)].normal;
    return core::wrapAngle(std::atan2(-n.y(), -n.x()) - std::atan2(line.normal.y(), line.normal.x()));
  };
  auto weight = [](const LineFit& line)
  {
    // Inverse variance of the line's direction.
    return line.points * line.length * line.length / std::max(line.variance, 1e-8);
  };
  auto constraint = [this](const LineFit& line, Wall wall, double yaw)
  {
    WallConstraint k;
    k.wall = wall;
    k.lidar = line.lidar;
    const WallLine& w = walls_[static_cast<int>(wall)];
    k.normal = w.normal;
    // n . (B + R(yaw) centroid) = offset.
    k.rhs = w.offset - w.normal.dot(rotate(yaw, line.centroid));
    k.variance = line.variance;
    k.points = line.points;
    if (wall == Wall::kNorth)
    {
      k.coefficients = Eigen::Vector2d(w.normal.x() / w.normal.y(), -k.rhs / w.normal.y());
    }
    else
    {
      k.coefficients = Eigen::Vector2d(w.normal.y() / w.normal.x(), -k.rhs / w.normal.x());
    }
    return k;
  };

  std::vector<RawCandidate> raw;
  const std::vector<LineFit>& north_lines = lines_[0];
  for (const LineFit& lc : north_lines)
  {
    if (lc.lidar != LidarId::kNorth)
    {
      continue;
    }
    const double yaw_c = yaw_for(lc, Wall::kNorth);
    if (!inYawRange(yaw_c, range))
    {
      continue;
    }
    for (int slot = 0; slot < 2; ++slot)
    {
      for (const LineFit& ld : lines_[slot])
      {
        if (&ld == &lc)
        {
          continue;
        }
        for (Wall wall : {Wall::kWest, Wall::kEast})
        {
          const double yaw_d = yaw_for(ld, wall);
          const double mismatch = core::wrapAngle(yaw_d - yaw_c);
          if (std::abs(mismatch) > config_.max_yaw_mismatch_rad)
          {
            continue;
          }
          const double wc = weight(lc), wd = weight(ld);
          const double yaw = core::wrapAngle(yaw_c + wd / (wc + wd) * mismatch);
          RawCandidate rc;
          rc.candidate.c = constraint(lc, Wall::kNorth, yaw);
          rc.candidate.d = constraint(ld, wall, yaw);
          rc.candidate.c.yaw = yaw_c;
          rc.candidate.d.yaw = yaw_d;
          Eigen::Matrix2d a;
          a.row(0) = rc.candidate.c.normal.transpose();
          a.row(1) = rc.candidate.d.normal.transpose();
          if (std::abs(a.determinant()) < 0.5)
          {
            continue;
          }
          const Eigen::Vector2d xy =
              a.inverse() * Eigen::Vector2d(rc.candidate.c.rhs, rc.candidate.d.rhs);
          rc.candidate.pose = PlanarPose{xy.x(), xy.y(), yaw};
          rc.score = lc.variance + ld.variance;
          raw.push_back(rc);
        }
      }
    }
  }
  std::stable_sort(raw.begin(), raw.end(),
                   [](const RawCandidate& a, const RawCandidate& b) { return a.score < b.score; });
  return raw;
}

std::vector<Candidate> WallLocalizer::refineCandidates(const std::vector<RawCandidate>& raw,
                                                       const LocalizeOptions& options) const
{
  auto same_pose = [](const PlanarPose& a, const PlanarPose& b, double dist, double yaw)
  { return std::hypot(a.x - b.x, a.y - b.y) < dist && std::abs(core::wrapAngle(a.yaw - b.yaw)) < yaw; };

  std::vector<Candidate> refined;
  std::vector<PlanarPose> tried;
  const core::WorkspaceConfig& ws = geometry_.workspace;
  for (const RawCandidate& rc : raw)
  {
    // Pairs that start at the same place refine to the same pose: refine the best only.
    bool seen = false;
    for (const PlanarPose& t : tried)
    {
      seen = seen || same_pose(t, rc.candidate.pose, 0.10, 2.0 * M_PI / 180.0);
    }
    if (seen)
    {
      continue;
    }
    tried.push_back(rc.candidate.pose);
    Candidate c = rc.candidate;
    const RefineResult r = refine(c.pose, options.b_height_m);
    if (r.ok)
    {
      c.pose = r.pose;
      c.covariance = r.covariance;
      c.refined = true;
      c.points_used = r.used;
      c.rms_m = r.rms;
      c.yaw_rate = r.yaw_rate;
    }
    const double margin = config_.workspace_margin_m;
    c.plausible = c.refined && c.pose.x >= ws.min_m.x() - margin &&
                  c.pose.x <= ws.max_m.x() + margin && c.pose.y >= ws.min_m.y() - margin &&
                  c.pose.y <= ws.max_m.y() + margin;
    bool duplicate = false;
    for (const Candidate& other : refined)
    {
      duplicate = duplicate || same_pose(other.pose, c.pose, config_.duplicate_distance_m,
                                         config_.duplicate_yaw_rad);
    }
    if (!duplicate)
    {
      refined.push_back(c);
    }
    if (static_cast<int>(tried.size()) >= 4 * config_.max_candidates)
    {
      break;
    }
  }
  std::stable_sort(refined.begin(), refined.end(),
                   [](const Candidate& a, const Candidate& b)
                   {
                     if (a.plausible != b.plausible)
                     {
                       return a.plausible;
                     }
                     return a.c.variance + a.d.variance < b.c.variance + b.d.variance;
                   });
  if (static_cast<int>(refined.size()) > config_.max_candidates)
  {
    refined.resize(config_.max_candidates);
  }
  return refined;
}

}  // namespace estimation
}  // namespace cdpr_printer
