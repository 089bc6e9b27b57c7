// Localisation of B in x, y and of the drum's yaw from the two horizontal lidars and the
// measured wall planes, independently of the cable lengths.
//
// Identification (start-up): every NORTH-lidar line that a yaw inside the range G makes
// parallel to the NORTH wall gives a C-type constraint a x + y + c = 0; every line of either
// lidar that the same yaw (within a tolerance) makes parallel to WEST or EAST gives a D-type
// constraint x + v y + w = 0; each (C, D) pair is solved for (x, y, yaw) and then refined
// with every point of every scan against the wall planes (gated, the EAST window's recess
// modelled or left out), which gives the covariance. Candidates are ranked by the variances
// of their two lines; implausible ones (B outside the workspace, refinement failed) last.
// Tracking: the same refinement from a predicted pose. Every point is moved back to one
// reference time with the drum motion known between fixes (the encoder-driven state); the
// refinement also estimates the drum's yaw rate over the scans (the drum turns slowly while
// they are taken), with a prior that keeps it small when the scans span little time.
#ifndef CDPR_PRINTER_ESTIMATION_WALL_LOCALIZER_H
#define CDPR_PRINTER_ESTIMATION_WALL_LOCALIZER_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/lines.h"
#include "cdpr_printer/estimation/scan.h"

#include <Eigen/Core>

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace estimation
{
enum class Wall : int
{
  kWest = 0,
  kEast = 1,
  kNorth = 2,
};
/// "WEST", "EAST", "NORTH".
const char* wallName(Wall wall);

/// B's horizontal position (world, m) and the drum's yaw (rad).
struct PlanarPose
{
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
};

/// One scan with the gravity direction in the drum frame during it.
struct ScanInput
{
  const LaserScan* scan = nullptr;
  Eigen::Vector3d gravity_drum = Eigen::Vector3d(0.0, 0.0, -1.0);
};

struct LocalizeOptions
{
  /// G; NaN: the configured range.
  Eigen::Vector2d yaw_range_rad =
      Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
  /// The time the answer refers to; NaN: the latest ray of the scans.
  double reference_time_s = std::numeric_limits<double>::quiet_NaN();
  /// Optional (null: the drum is taken as static during the scans).
  const MotionAtTime* motion = nullptr;
  /// z of B when known: tells which points hit the EAST window's recess; NaN: points in front
  /// of the window are not used.
  double b_height_m = std::numeric_limits<double>::quiet_NaN();
  /// Yaw used to move points back in time before the lines are fitted.
  double prior_yaw_rad = 0.0;
};

/// One wall constraint n . (x, y) = rhs (world), from one line.
struct WallConstraint
{
  Wall wall = Wall::kNorth;
  LidarId lidar = LidarId::kNorth;
  Eigen::Vector2d normal = Eigen::Vector2d::UnitY();
  double rhs = 0.0;
  /// Yaw that makes the line parallel to the wall (rad).
  double yaw = 0.0;
  /// Variance of the line's point-to-line distances (m^2), its points and scans.
  double variance = 0.0;
  int points = 0;
  /// The paper's form: C-type a x + y + c = 0 (coefficients[0] = a, [1] = c), D-type
  /// x + v y + w = 0 ([0] = v, [1] = w).
  Eigen::Vector2d coefficients = Eigen::Vector2d::Zero();
};

struct Candidate
{
  PlanarPose pose;
  /// Of (x, y, yaw) (m^2, m rad, rad^2).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  WallConstraint c;
  WallConstraint d;
  /// Refined with the points (false: the pair's own solution, not observable).
  bool refined = false;
  /// B within the workspace (plus the margin) and refined.
  bool plausible = false;
  int points_used = 0;
  /// RMS of the refinement's residuals (m).
  double rms_m = 0.0;
  /// Yaw rate over the scans beyond what the motion callback told (rad/s).
  double yaw_rate = 0.0;
};

/// What the scans held.
struct ScanStatistics
{
  DropCounts drops;
  int rays = 0;
  int points = 0;
  int lines = 0;
  /// Scans refused (bad gravity vector, not a horizontal lidar, ...) and rays whose time the
  /// motion callback did not know.
  int scans_rejected = 0;
  int rays_not_deskewed = 0;
};

struct LocalizeResult
{
  bool ok = false;
  std::string message;
  std::vector<Candidate> candidates;  // best first
  double reference_time_s = 0.0;
  ScanStatistics stats;
};

struct Fix
{
  bool ok = false;
  std::string message;
  PlanarPose pose;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  double reference_time_s = 0.0;
  int points_used = 0;
  int points_north = 0;
  int points_side = 0;
  double rms_m = 0.0;
  /// Yaw rate over the scans beyond what the motion callback told (rad/s).
  double yaw_rate = 0.0;
  ScanStatistics stats;
};

class WallLocalizer
{
public:
  /// Throws core::ConfigError when a wall is not vertical.
  WallLocalizer(const core::Geometry& geometry, const LidarModelConfig& lidar,
                const WallLocalizerConfig& config);

  /// Ranked candidates from scans of the NORTH and SOUTH lidars (other scans are counted as
  /// rejected).
  LocalizeResult localize(const std::vector<ScanInput>& scans, const LocalizeOptions& options);

  /// Refinement from a predicted pose at the reference time (tracking).
  Fix track(const std::vector<ScanInput>& scans, const PlanarPose& predicted,
            const LocalizeOptions& options);

  /// The candidate nearest to an operator's measurement of x and/or y; -1 with the reason when
  /// none is within confirm_max_distance_m (or nothing was measured).
  int choose(const std::vector<Candidate>& candidates, double x, double y, bool has_x, bool has_y,
             double* distance, std::string* message) const;

  const WallLocalizerConfig& config() const { return config_; }
  /// World wall line n . p = offset (horizontal unit normal into the room).
  struct WallLine
  {
    Eigen::Vector2d normal;
    double offset;
  };

private:
  struct Prepared
  {
    Eigen::Vector2d q;   // levelled, turned to the reference time's yaw, relative to B(t)
    Eigen::Vector2d db;  // B(t) - B(t_ref), world
    Eigen::Vector2d ray;
    double range;
    double z;    // height relative to B
    double tau;  // t - t_ref (s)
  };
  struct RefineResult
  {
    bool ok = false;
    std::string message;
    PlanarPose pose;
    double yaw_rate = 0.0;
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
    int used = 0, north = 0, side = 0;
    double rms = 0.0;
  };

  /// A pair of lines' pose before refinement, and its score (lower: better lines).
  struct RawCandidate
  {
    Candidate candidate;
    double score;
  };

  /// The reference time of a set of scans: the options' one, else the latest ray's (0: none).
  static double referenceTime(const std::vector<ScanInput>& scans, const LocalizeOptions& options);
  bool prepare(const std::vector<ScanInput>& scans, const LocalizeOptions& options, bool lines,
               ScanStatistics* stats, double* reference_time, std::string* message);
  /// The global search's steps: a pose from each (NORTH, WEST/EAST) pair of lines whose yaws
  /// agree and fall in `range`, best first; then each refined, implausible ones last, the
  /// duplicates merged, at most max_candidates.
  std::vector<RawCandidate> pairCandidates(const Eigen::Vector2d& range) const;
  std::vector<Candidate> refineCandidates(const std::vector<RawCandidate>& raw,
                                          const LocalizeOptions& options) const;
  RefineResult refine(const PlanarPose& initial, double b_height_m) const;
  /// Residual of a world point against the wall it is nearest to; false when no wall, or
  /// two walls (a corner), within the gate, or the point is at the EAST window's edge.
  bool residual(const Eigen::Vector2d& p, double z_world, double gate, Wall* wall,
                double* r) const;
  bool inYawRange(double yaw, const Eigen::Vector2d& range) const;

  core::Geometry geometry_;
  LidarModelConfig lidar_;
  WallLocalizerConfig config_;
  std::array<WallLine, 3> walls_;
  // Scratch kept between calls (no reallocation once grown).
  std::vector<PlanarPoint> points_;
  std::vector<Prepared> prepared_;
  std::vector<Cluster> clusters_;
  std::vector<LineFit> scan_lines_;
  std::array<std::vector<LineFit>, 2> lines_;  // per horizontal lidar, merged
  std::vector<LineFit> merged_;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_WALL_LOCALIZER_H
