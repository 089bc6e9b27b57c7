#include "cdpr_printer/estimation/lines.h"

#include "cdpr_printer/core/plane.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace estimation
{
namespace
{
using core::cross2;

/// Rays without a return between two kept points (negative: the same direction, as the
/// first and last rays of an rplidar revolution are).
int missingRays(int from_index, int to_index, double angle_increment, bool wrap)
{
  if (!wrap)
  {
    return to_index - from_index - 1;
  }
  const double da = std::abs(angle_increment);
  const double gap = (to_index * da + 2.0 * M_PI) - from_index * da;
  return static_cast<int>(std::lround(gap / da)) - 1;
}

bool breakBetween(const PlanarPoint& a, const PlanarPoint& b, int missing,
                  double angle_increment, const WallLocalizerConfig& c)
{
  if (missing > c.max_missing_rays)
  {
    return true;
  }
  const double spacing =
      3.0 * std::max(a.range_m, b.range_m) * std::abs(angle_increment) * (1 + std::max(0, missing));
  const double threshold = c.max_gap_m + c.gap_sigma * std::hypot(a.sigma_m, b.sigma_m) + spacing;
  return (b.q - a.q).squaredNorm() > threshold * threshold;
}
/// Splits the proximity runs of a scan's points at corners into clusters. Indices are in the
/// rotated order: j is the point (start + j) mod n.
class RunSplitter
{
public:
  // The stride of the alignment test is an angle: with a fixed count of points the three
  // points drew closer on denser scans until the noise hid every corner (above ~1750 rays a
  // turn).
  RunSplitter(const std::vector<PlanarPoint>& points, int start, double da,
              const WallLocalizerConfig& config, std::vector<Cluster>* clusters)
    : points_(points)
    , start_(start)
    , n_(static_cast<int>(points.size()))
    , stride_(std::max(1, static_cast<int>(std::lround(config.alignment_angle_rad / da))))
    , config_(config)
    , clusters_(clusters)
  {
  }

  /// The run [b, e] (inclusive), split where the points stop being aligned.
  void splitRun(int b, int e) const
  {
    int seg_begin = b;
    int j = b + stride_;
    while (j <= e - stride_)
    {
      if (deviation(j) <= threshold(j))
      {
        ++j;
        continue;
      }
      // A run of misaligned points: the corner is where the deviation peaks.
      int best = j;
      double best_dev = deviation(j);
      int k = j + 1;
      while (k <= e - stride_ && deviation(k) > threshold(k))
      {
        const double d = deviation(k);
        if (d > best_dev)
        {
          best_dev = d;
          best = k;
        }
        ++k;
      }
      emit(seg_begin, best - 1);
      seg_begin = best + 1;
      j = std::max(k, seg_begin + stride_);
    }
    emit(seg_begin, e);
  }

private:
  const PlanarPoint& at(int j) const { return points_[(start_ + j) % n_]; }

  double deviation(int m) const
  {
    const Eigen::Vector2d chord = at(m + stride_).q - at(m - stride_).q;
    const double len = chord.norm();
    return len > 1e-9 ? std::abs(cross2(chord, at(m).q - at(m - stride_).q)) / len : 0.0;
  }

  double threshold(int m) const
  {
    const double s = at(m).sigma_m;
    const double sa = at(m - stride_).sigma_m, sb = at(m + stride_).sigma_m;
    return config_.alignment_sigma * std::sqrt(s * s + 0.25 * (sa * sa + sb * sb));
  }

  void emit(int b, int e) const  // inclusive
  {
    const int count = e - b + 1;
    if (count < config_.min_cluster_points)
    {
      return;
    }
    const double length = (at(e).q - at(b).q).norm();
    if (length < config_.min_cluster_length_m)
    {
      return;
    }
    clusters_->push_back(Cluster{(start_ + b) % n_, count});
  }

  const std::vector<PlanarPoint>& points_;
  int start_, n_, stride_;
  const WallLocalizerConfig& config_;
  std::vector<Cluster>* clusters_;
};
}  // namespace

Eigen::Matrix2d Moments2::covariance() const
{
  const Eigen::Vector2d m = mean();
  return sum_sq / n - m * m.transpose();
}

LineFit lineFromMoments(const Moments2& m, const Eigen::Vector2d& viewpoint, LidarId lidar)
{
  LineFit line;
  line.lidar = lidar;
  line.moments = m;
  line.points = static_cast<int>(m.n);
  line.centroid = m.mean();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(m.covariance());
  // Eigenvalues ascending: the smallest is the variance across the line.
  line.variance = std::max(0.0, eig.eigenvalues()[0]);
  line.normal = eig.eigenvectors().col(0).normalized();
  if (line.normal.dot(line.centroid - viewpoint) < 0.0)
  {
    line.normal = -line.normal;
  }
  line.direction = Eigen::Vector2d(-line.normal.y(), line.normal.x());
  line.offset = line.normal.dot(line.centroid);
  // Uniformly spread points: extent = sqrt(12 var) along the line.
  line.length = std::sqrt(12.0 * std::max(0.0, eig.eigenvalues()[1]));
  return line;
}

void clusterPoints(const std::vector<PlanarPoint>& points, double angle_increment, int rays,
                   const WallLocalizerConfig& config, std::vector<Cluster>* clusters)
{
  clusters->clear();
  const int n = static_cast<int>(points.size());
  if (n == 0)
  {
    return;
  }
  const double da = std::abs(angle_increment);
  // A full revolution: the last ray is next to the first one.
  const bool full_turn = rays * da >= 2.0 * M_PI - 1.5 * da;
  auto breaks_after = [&](int k)  // between points k and k + 1 (mod n)
  {
    if (k == n - 1)
    {
      if (!full_turn || n == 1)
      {
        return true;
      }
      return breakBetween(points[n - 1], points[0],
                          missingRays(points[n - 1].index, points[0].index, da, true), da,
                          config);
    }
    return breakBetween(points[k], points[k + 1],
                        missingRays(points[k].index, points[k + 1].index, da, false), da,
                        config);
  };
  // Start right after a break, so that no cluster straddles the start of the list: a wall
  // across the seam is one run.
  int start = 0;
  for (int k = n - 1; k >= 0; --k)
  {
    if (breaks_after(k))
    {
      start = (k + 1) % n;
      break;
    }
  }
  // Proximity runs [run_begin, j] in the rotated order; each one split at corners.
  RunSplitter splitter(points, start, da, config, clusters);
  int run_begin = 0;
  for (int j = 0; j < n; ++j)
  {
    const int k = (start + j) % n;
    if (j == n - 1 || breaks_after(k))
    {
      splitter.splitRun(run_begin, j);
      run_begin = j + 1;
    }
  }
}

bool fitCluster(const std::vector<PlanarPoint>& points, const Cluster& cluster,
                const Eigen::Vector2d& viewpoint, LidarId lidar,
                const WallLocalizerConfig& config, LineFit* line)
{
  const int n = static_cast<int>(points.size());
  auto at = [&](int j) -> const PlanarPoint& { return points[(cluster.begin + j) % n]; };
  Moments2 m;
  for (int j = 0; j < cluster.count; ++j)
  {
    m.add(at(j).q);
  }
  if (m.n < 3)
  {
    return false;
  }
  *line = lineFromMoments(m, viewpoint, lidar);
  std::vector<double> abs_residual(cluster.count);
  int rejected = 0;
  for (int iteration = 0; iteration < 3; ++iteration)
  {
    for (int j = 0; j < cluster.count; ++j)
    {
      abs_residual[j] = std::abs(line->normal.dot(at(j).q) - line->offset);
    }
    std::vector<double> sorted = abs_residual;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double robust_sigma = std::max(1e-3, 1.4826 * sorted[sorted.size() / 2]);
    const double threshold = config.outlier_sigma * robust_sigma;
    Moments2 inliers;
    for (int j = 0; j < cluster.count; ++j)
    {
      if (abs_residual[j] <= threshold)
      {
        inliers.add(at(j).q);
      }
    }
    if (inliers.n < std::max(3, config.min_cluster_points / 2))
    {
      return false;
    }
    const bool same = inliers.n == line->moments.n;
    *line = lineFromMoments(inliers, viewpoint, lidar);
    rejected = cluster.count - static_cast<int>(inliers.n);
    if (same && iteration > 0)
    {
      break;
    }
  }
  line->rejected = rejected;
  return true;
}

void extractLines(const std::vector<PlanarPoint>& points, double angle_increment, int rays,
                  const Eigen::Vector2d& viewpoint, LidarId lidar,
                  const WallLocalizerConfig& config, std::vector<Cluster>* clusters_scratch,
                  std::vector<LineFit>* lines)
{
  clusterPoints(points, angle_increment, rays, config, clusters_scratch);
  for (const Cluster& cluster : *clusters_scratch)
  {
    LineFit line;
    if (!fitCluster(points, cluster, viewpoint, lidar, config, &line))
    {
      continue;
    }
    if (line.variance > config.max_line_variance_m2 || line.length < config.min_cluster_length_m)
    {
      continue;
    }
    lines->push_back(line);
  }
}

void mergeLines(const std::vector<LineFit>& lines, const Eigen::Vector2d& viewpoint,
                const WallLocalizerConfig& config, std::vector<LineFit>* merged)
{
  merged->clear();
  for (const LineFit& line : lines)
  {
    bool done = false;
    for (LineFit& m : *merged)
    {
      if (m.lidar != line.lidar)
      {
        continue;
      }
      const double angle = std::acos(std::max(-1.0, std::min(1.0, m.normal.dot(line.normal))));
      const double offset_a = m.normal.dot(m.centroid - viewpoint);
      const double offset_b = line.normal.dot(line.centroid - viewpoint);
      if (angle < config.merge_angle_rad && std::abs(offset_a - offset_b) < config.merge_offset_m)
      {
        Moments2 sum = m.moments;
        sum += line.moments;
        const int scans = m.scans + line.scans;
        const int rejected = m.rejected + line.rejected;
        m = lineFromMoments(sum, viewpoint, line.lidar);
        m.scans = scans;
        m.rejected = rejected;
        done = true;
        break;
      }
    }
    if (!done)
    {
      merged->push_back(line);
    }
  }
}

}  // namespace estimation
}  // namespace cdpr_printer
