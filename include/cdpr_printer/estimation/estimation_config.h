// Configuration of the lidar estimators (config/estimation.yaml, sections `lidar`,
// `wall_localizer`, `height_estimator`, `structure`), one loader per section, read
// through core::YamlReader: every bad value or unknown key is a core::ConfigError that
// names the file, the key, the value and the reason.
#ifndef CDPR_PRINTER_ESTIMATION_ESTIMATION_CONFIG_H
#define CDPR_PRINTER_ESTIMATION_ESTIMATION_CONFIG_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"

#include <Eigen/Core>

#include <string>

namespace cdpr_printer
{
namespace estimation
{
/// What the estimators assume about the lidars (RPLIDAR A1M8) and the drum they sit on.
struct LidarModelConfig
{
  /// Range noise sigma = hypot(abs, rel * range) (m): weights and gates.
  double range_sigma_abs_m = 0.002;
  double range_sigma_rel = 0.01;
  /// Used when a scan does not say (the command-line tool's scans).
  double range_min_m = 0.15;
  double range_max_m = 12.0;
  /// Returns within this distance of the drum axis (drum frame, above the valve bottom plus
  /// the same margin) are the drum itself and are dropped.
  double drum_exclusion_radius_m = 0.25;
  double drum_exclusion_margin_m = 0.03;
  /// A gravity direction further than this from the drum axis is rejected (IMU fault).
  double max_tilt_deg = 20.0;
  /// false: the scans are taken as level, the IMU's gravity is not used to correct them
  /// (an ablation of the method, never for the machine).
  bool tilt_correction = true;
  /// The IMU is levelled over its first level_at_start_s of samples, the machine at rest
  /// (GravityHistory::levelAtStart); 0: the accelerometer is taken as it reads.
  double level_at_start_s = 2.0;
  /// ... then follows the mean gravity direction over this time (s; 0: levelled once).
  double level_time_constant_s = 600.0;

  double sigma(double range_m) const;
};

struct WallLocalizerConfig
{
  /// G: the drum yaws the NORTH wall may be recognised with (rad), lo < hi.
  Eigen::Vector2d yaw_range_rad = Eigen::Vector2d(-15.0, 15.0) * M_PI / 180.0;
  /// Scans per lidar of one fix (start-up and tracking).
  int scans_per_fix = 3;

  // Clustering.
  /// Successive points farther apart than max_gap + gap_sigma * sigma(range) start a new
  /// cluster; so do more than max_missing_rays rays without a return between them.
  double max_gap_m = 0.12;
  double gap_sigma = 4.0;
  int max_missing_rays = 4;
  /// Alignment of three points p[i - k], p[i], p[i + k], k rays = alignment_angle apart:
  /// p[i] farther from the chord than alignment_sigma noise sigmas is a corner. An angle,
  /// so that the test sees the same corner at any scan density (the deviation at a corner
  /// and the range noise both grow with the range).
  double alignment_angle_rad = 7.0 * M_PI / 180.0;
  double alignment_sigma = 4.0;
  int min_cluster_points = 15;
  double min_cluster_length_m = 0.4;
  /// Robust line fit: points beyond outlier_sigma robust sigmas of the line are refitted out.
  double outlier_sigma = 3.0;
  /// Lines of the same lidar (successive scans) closer than this are one wall.
  double merge_angle_rad = 2.0 * M_PI / 180.0;
  double merge_offset_m = 0.06;

  // Identification.
  /// A D-type line whose yaw differs from the C line's by more than this is another wall.
  double max_yaw_mismatch_rad = 4.0 * M_PI / 180.0;
  /// Lines noisier than this (variance of the point-to-line distances, m^2) are not walls.
  double max_line_variance_m2 = 0.01;
  /// Candidates closer than these are one (the better ranked is kept).
  double duplicate_distance_m = 0.03;
  double duplicate_yaw_rad = 1.0 * M_PI / 180.0;
  int max_candidates = 12;
  /// Candidates with B farther than this outside the workspace are ranked last.
  double workspace_margin_m = 0.3;

  // Refinement (all points against the wall planes).
  double gate_sigma = 4.0;
  double gate_min_m = 0.03;
  /// Points this close to the EAST window's edges (y, or z when B's height is known) are
  /// not used: they could be on the wall or in the recess.
  double window_margin_m = 0.05;
  int max_iterations = 10;
  /// Prior sigma of the yaw rate estimated over the scans (rad/s); 0: not estimated.
  double yaw_rate_sigma_rad_s = 0.5 * M_PI / 180.0;
  /// Points needed on the NORTH wall and on WEST/EAST for (x, y, yaw) to be observable.
  int min_points_per_direction = 30;

  // Tracking and confirmation.
  /// A fix farther than this from the prediction is refused (m, rad).
  double max_jump_m = 0.15;
  double max_yaw_jump_rad = 3.0 * M_PI / 180.0;
  /// The operator's measurement must be within this of a candidate (m).
  double confirm_max_distance_m = 0.10;
  /// Recovery from a wrong prior (a wrong state, a lost track): after this many tracking
  /// failures in a row, the start-up search runs on the latest scans and takes the candidate
  /// nearest to the last fix (moved by the encoders when they are known), within
  /// relocalize_max_distance_m, whose residuals' RMS is at most relocalize_max_rms_m.
  int relocalize_after_failures = 2;
  double relocalize_max_distance_m = 0.5;
  double relocalize_max_rms_m = 0.02;
};

struct HeightEstimatorConfig
{
  /// Floor points: rays within this of the drum axis (rad).
  double cone_half_angle_rad = 20.0 * M_PI / 180.0;
  /// The floor is the lowest level holding at least this fraction of the cone's points
  /// (and at least min_floor_points).
  double floor_support_fraction = 0.15;
  int min_floor_points = 8;
  /// Points from floor_inlier_sigma sigmas below the floor line to floor_upper_sigma above it
  /// are floor (a heap's flank only rises above it).
  double floor_inlier_sigma = 3.0;
  double floor_upper_sigma = 1.5;
  /// World z of the floor (m).
  double floor_z_m = 0.0;
  /// false: the floor's level is the weighted mean of its points (least noise; a tilt error
  /// d moves it by d times their mean distance from B, ~0.3 m). true: a line through them
  /// evaluated under B, which cancels the tilt error but doubles the noise.
  bool extrapolate_under_b = false;
  /// Fictive height: points within this horizontal distance of B's vertical projection...
  double fictive_radius_m = 0.45;
  /// ... higher than the floor by this many sigmas are structure.
  double structure_sigma = 3.0;
  int min_structure_points = 3;
  /// Cone returns on or beside the laid track are left out of the floor while enough others
  /// remain (a ridge as low as the noise still pulls the floor up); false: all are used.
  bool use_known_structure = true;
  /// When fewer than min_cone_floor_points of the cone's returns are off the track, the floor
  /// beside it within this of the axis (rad).
  double wide_cone_half_angle_rad = 50.0 * M_PI / 180.0;
  int min_cone_floor_points = 24;
};

struct StructureConfig
{
  /// A full vertical scan is added every period_s (s).
  double period_s = 2.0;
  double voxel_size_m = 0.01;
  /// Kept: points within the workspace's x-y range widened by xy_margin_m, z in z_range_m.
  double xy_margin_m = 0.3;
  Eigen::Vector2d z_range_m = Eigen::Vector2d(0.005, 1.5);
  /// The laid track's footprint: cells of this side (m); a cell counts a new pass when B comes
  /// back after this long (s); one layer's ridge is this wide on each side (m: the section the
  /// valve lays per metre, flow / speed / bulk density, as a heap at the powder's angle of
  /// repose; 0.0056 kg/s at 3 cm/s, 1500 kg/m^3, 22 deg: 18 mm), k layers sqrt(k) times; plus
  /// a margin (m) for the error of B's x-y and the rays' footprint.
  double track_cell_m = 0.01;
  double track_revisit_time_s = 60.0;
  double ridge_half_width_m = 0.018;
  double track_margin_m = 0.02;
  /// The measured structure's height map (layer_NNN.pcd): cells of this side (m, at most
  /// 0.02), each the mean of its last height_map_returns returns, known from
  /// height_map_min_returns on.
  double height_map_cell_m = 0.02;
  int height_map_returns = 8;
  int height_map_min_returns = 3;
};

/// Loaders of one section each; `root` is the file's top level. A missing section gives the
/// defaults above; a missing key inside a section too; an unknown key is an error.
LidarModelConfig loadLidarModelConfig(const core::YamlReader& root);
WallLocalizerConfig loadWallLocalizerConfig(const core::YamlReader& root);
HeightEstimatorConfig loadHeightEstimatorConfig(const core::YamlReader& root);
StructureConfig loadStructureConfig(const core::YamlReader& root);

/// The lidar sections of one file.
struct LidarEstimationConfig
{
  LidarModelConfig lidar;
  WallLocalizerConfig wall_localizer;
  HeightEstimatorConfig height_estimator;
  StructureConfig structure;
  std::string source;
};
LidarEstimationConfig loadLidarEstimationConfigFile(const std::string& path);
LidarEstimationConfig loadLidarEstimationConfigString(const std::string& yaml_text,
                                                      const std::string& source_name);

/// config/estimation.yaml (the CDPR_PRINTER_CONFIG_DIR environment variable wins).
std::string defaultEstimationConfigPath();

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_ESTIMATION_CONFIG_H
