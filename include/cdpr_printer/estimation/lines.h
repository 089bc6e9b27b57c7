// Segmentation of a planar scan into straight clusters and their line fits.
// Clusters: proximity of successive points (gaps scaled by the range noise, missing rays)
// and alignment of three points a fixed angle apart, wide enough to see through the noise
// at any scan density; a cluster across the scan's +-pi seam is one cluster. Lines: total least squares,
// refitted without the points beyond a few robust sigmas (a person in front of a wall),
// with the variance of the point-to-line distances as their quality.
#ifndef CDPR_PRINTER_ESTIMATION_LINES_H
#define CDPR_PRINTER_ESTIMATION_LINES_H

#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/scan.h"

#include <Eigen/Core>

#include <vector>

namespace cdpr_printer
{
namespace estimation
{
/// Sums of a 2D point set: enough for the total least squares line of the set and of unions.
struct Moments2
{
  double n = 0.0;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  Eigen::Matrix2d sum_sq = Eigen::Matrix2d::Zero();

  void add(const Eigen::Vector2d& p)
  {
    n += 1.0;
    sum += p;
    sum_sq += p * p.transpose();
  }
  Moments2& operator+=(const Moments2& o)
  {
    n += o.n;
    sum += o.sum;
    sum_sq += o.sum_sq;
    return *this;
  }
  Eigen::Vector2d mean() const { return sum / n; }
  /// Covariance (divided by n).
  Eigen::Matrix2d covariance() const;
};

/// A line n.q = offset (n unit) with its points' statistics.
struct LineFit
{
  LidarId lidar = LidarId::kNorth;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Eigen::Vector2d direction = Eigen::Vector2d::UnitX();
  /// Unit normal pointing from the lidar towards the line.
  Eigen::Vector2d normal = Eigen::Vector2d::UnitY();
  double offset = 0.0;
  /// Variance of the point-to-line distances (m^2).
  double variance = 0.0;
  /// Extent of the points along the line (m).
  double length = 0.0;
  int points = 0;
  /// How many of the cluster's points the robust refit left out.
  int rejected = 0;
  Moments2 moments;
  /// Scans merged into this line.
  int scans = 1;
};

/// Total least squares line of a moment set; the normal oriented away from `viewpoint`.
LineFit lineFromMoments(const Moments2& m, const Eigen::Vector2d& viewpoint, LidarId lidar);

/// A run of points (indices into the point list, begin..end inclusive, wrapping past the end
/// of the list when the cluster straddles the seam).
struct Cluster
{
  int begin = 0;
  int count = 0;
};

/// Splits the points (in scan index order) into straight clusters. `angle_increment` and
/// `rays` tell which points are neighbours across the seam (a full revolution wraps).
void clusterPoints(const std::vector<PlanarPoint>& points, double angle_increment, int rays,
                   const WallLocalizerConfig& config, std::vector<Cluster>* clusters);

/// Robust TLS fit of one cluster; false when too few points remain.
bool fitCluster(const std::vector<PlanarPoint>& points, const Cluster& cluster,
                const Eigen::Vector2d& viewpoint, LidarId lidar,
                const WallLocalizerConfig& config, LineFit* line);

/// Lines of one scan: clusters long enough, fitted, not too noisy.
void extractLines(const std::vector<PlanarPoint>& points, double angle_increment, int rays,
                  const Eigen::Vector2d& viewpoint, LidarId lidar,
                  const WallLocalizerConfig& config, std::vector<Cluster>* clusters_scratch,
                  std::vector<LineFit>* lines);

/// Merges into `merged` lines of the same lidar that are the same wall (angle and offset
/// within the merge thresholds), as successive scans of a slowly moving drum see it.
void mergeLines(const std::vector<LineFit>& lines, const Eigen::Vector2d& viewpoint,
                const WallLocalizerConfig& config, std::vector<LineFit>* merged);

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_LINES_H
