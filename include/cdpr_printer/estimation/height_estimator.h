// Height of B and the fictive height of the structure from the vertical lidar.
// The floor: the returns within a cone about the drum axis, levelled with the gravity
// direction, without those on or beside the track the machine has laid (while enough others
// remain, else beside it within a wider cone); the lowest level that holds a good share of them (a heap under part of the cone
// sits above it), then the weighted level of the points in a band about it, narrower above
// than below, without runs of returns standing above it (a heap's flanks), its truncation
// corrected (or, by configuration, a line through them evaluated under B, which cancels a
// small tilt error: the levelled frame turns about B). z of B = floor z - that level. The
// fictive height: how high the structure seen within a radius of B's vertical projection
// stands above the floor line.
#ifndef CDPR_PRINTER_ESTIMATION_HEIGHT_ESTIMATOR_H
#define CDPR_PRINTER_ESTIMATION_HEIGHT_ESTIMATOR_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/scan.h"

#include <Eigen/Core>

#include <functional>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace estimation
{
struct HeightResult
{
  bool ok = false;
  std::string message;
  /// z of B in the world (m) and its variance.
  double z_m = 0.0;
  double variance_m2 = 0.0;
  int cone_points = 0;
  int floor_points = 0;
  /// Cone returns on or beside the laid track, left out of the floor fit; wide_cone: too few
  /// others remained (the cone along the track), the floor was taken beside the track within
  /// the wide cone.
  int excluded_points = 0;
  bool wide_cone = false;
  /// The fit failed for too few returns near the floor level (fewer than min_floor_points).
  bool floor_points_short = false;
  /// Slope of the floor line in the levelled scan plane (dz/dx): a residual tilt.
  double floor_slope = 0.0;
  /// Height above the floor of the structure near B's vertical projection (0: none seen).
  double fictive_height_m = 0.0;
  double fictive_variance_m2 = 0.0;
  int structure_points = 0;
  DropCounts drops;
  /// Mean time of the floor points (the time z refers to); the scan's stamp when not found.
  double time_s = 0.0;
};

/// True when a levelled return hit on or beside what the machine has laid.
using NearKnownStructure = std::function<bool(const SpacePoint&)>;

class HeightEstimator
{
public:
  HeightEstimator(const core::Geometry& geometry, const LidarModelConfig& lidar,
                  const HeightEstimatorConfig& config);

  /// `near_structure` (optional): which returns hit on or beside the laid track. Layer after
  /// layer the drum passes over its own ridge.
  HeightResult estimate(const LaserScan& scan, const Eigen::Vector3d& gravity_drum,
                        const NearKnownStructure& near_structure = NearKnownStructure());

  /// The scan's returns in the levelled frame (origin B, z up); false with the reason when the
  /// scan is not the vertical lidar's or the gravity direction is unusable.
  bool levelledPoints(const LaserScan& scan, const Eigen::Vector3d& gravity_drum,
                      std::vector<SpacePoint>* out, DropCounts* drops, std::string* why) const;

  const HeightEstimatorConfig& config() const { return config_; }

private:
  /// The floor in the cone, or in the wide cone (`wide`).
  HeightResult estimateInCone(const LaserScan& scan, const Eigen::Vector3d& gravity_drum,
                              const NearKnownStructure& near_structure, bool wide);
  /// The floor line z = a + b x (levelled frame) fitted to the cone's returns.
  struct FloorLine
  {
    double a = 0.0, b = 0.0;
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity();
    int used = 0;   // returns on the line
    int timed = 0;  // of which the mean time is taken
    double mean_time_s = 0.0;
  };
  /// The steps of estimateInCone. The cone's returns (cone_, excluded_: on or beside the laid
  /// track); returns how many are excluded.
  int selectCone(const NearKnownStructure& near_structure, double half_angle_rad);
  /// The lowest level with `support` returns within the noise's width (NaN: none), and the
  /// returns' typical sigma.
  double floorLevel(int support, double* sigma_typ);
  /// The weighted line through the floor returns from `level`, refitted with the returns near
  /// it; false when too few remain (out->used says how many).
  bool fitFloor(double level, FloorLine* out);
  /// Sum of (residual / sigma)^2 of the returns within `lo` sigmas below the line a + b x
  /// (pure floor: what measures the noise), and their count.
  double squaredNoiseBelow(double a, double b, double lo, int* count) const;
  /// The structure near B's vertical projection, above the floor line.
  void measureStructure(const FloorLine& floor, double sigma_typ, HeightResult* result);
  /// Flags the cone's returns on a heap's flank (runs standing above the floor line).
  void markFlanks(double a, double b, bool active);

  core::Geometry geometry_;
  LidarModelConfig lidar_;
  HeightEstimatorConfig config_;
  std::vector<SpacePoint> points_;
  std::vector<int> cone_;
  std::vector<char> excluded_;
  std::vector<double> sorted_;
  std::vector<double> normalised_;
  std::vector<char> flank_;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_HEIGHT_ESTIMATOR_H
