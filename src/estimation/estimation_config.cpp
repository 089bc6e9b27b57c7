#include "cdpr_printer/estimation/estimation_config.h"

#include <cmath>
#include <initializer_list>

namespace cdpr_printer
{
namespace estimation
{
using core::YamlReader;

namespace
{
constexpr double kDeg = M_PI / 180.0;

double positiveOr(const YamlReader& r, const std::string& key, double default_value)
{
  if (!r.has(key))
  {
    return default_value;
  }
  const double v = r.number(key);
  if (!(v > 0.0))
  {
    r.fail(key, "must be > 0");
  }
  return v;
}

double nonNegativeOr(const YamlReader& r, const std::string& key, double default_value)
{
  if (!r.has(key))
  {
    return default_value;
  }
  const double v = r.number(key);
  if (!(v >= 0.0))
  {
    r.fail(key, "must be >= 0");
  }
  return v;
}

double degreesOr(const YamlReader& r, const std::string& key, double lo_deg, double hi_deg,
                 double default_rad)
{
  return r.has(key) ? r.inRange(key, lo_deg, hi_deg) * kDeg : default_rad;
}

bool section(const YamlReader& root, const std::string& name, YamlReader* out)
{
  if (!root.has(name))
  {
    return false;
  }
  *out = root.child(name);
  if (!out->node().IsMap())
  {
    root.fail(name, "must be a map");
  }
  return true;
}
}  // namespace

double LidarModelConfig::sigma(double range_m) const
{
  return std::hypot(range_sigma_abs_m, range_sigma_rel * range_m);
}

LidarModelConfig loadLidarModelConfig(const YamlReader& root)
{
  LidarModelConfig c;
  YamlReader r = root;
  if (!section(root, "lidar", &r))
  {
    return c;
  }
  c.range_sigma_abs_m = positiveOr(r, "range_sigma_abs", c.range_sigma_abs_m);
  c.range_sigma_rel = nonNegativeOr(r, "range_sigma_rel", c.range_sigma_rel);
  if (c.range_sigma_rel > 0.2)
  {
    r.fail("range_sigma_rel", "must be <= 0.2 (a fraction of the range)");
  }
  if (r.has("range"))
  {
    const Eigen::Vector2d range = r.interval("range");
    if (!(range[0] >= 0.0))
    {
      r.fail("range", "the minimum range must be >= 0");
    }
    c.range_min_m = range[0];
    c.range_max_m = range[1];
  }
  c.drum_exclusion_radius_m = nonNegativeOr(r, "drum_exclusion_radius", c.drum_exclusion_radius_m);
  c.drum_exclusion_margin_m = nonNegativeOr(r, "drum_exclusion_margin", c.drum_exclusion_margin_m);
  c.max_tilt_deg = r.has("max_tilt_deg") ? r.inRange("max_tilt_deg", 0.1, 60.0) : c.max_tilt_deg;
  c.tilt_correction = r.boolean("tilt_correction", c.tilt_correction);
  c.level_at_start_s = r.inRange("level_at_start", 0.0, 600.0, c.level_at_start_s);
  c.level_time_constant_s =
      r.inRange("level_time_constant", 0.0, 86400.0, c.level_time_constant_s);
  r.rejectUnknownKeys();
  return c;
}

WallLocalizerConfig loadWallLocalizerConfig(const YamlReader& root)
{
  WallLocalizerConfig c;
  YamlReader r = root;
  if (!section(root, "wall_localizer", &r))
  {
    return c;
  }
  if (r.has("yaw_range_deg"))
  {
    const Eigen::Vector2d g = r.interval("yaw_range_deg");
    if (g[0] < -180.0 || g[1] > 180.0)
    {
      r.fail("yaw_range_deg", "must lie within [-180, 180] degrees");
    }
    c.yaw_range_rad = g * kDeg;
  }
  c.scans_per_fix = static_cast<int>(r.integer("scans_per_fix", 1, 10, c.scans_per_fix));
  c.max_gap_m = positiveOr(r, "max_gap", c.max_gap_m);
  c.gap_sigma = nonNegativeOr(r, "gap_sigma", c.gap_sigma);
  c.max_missing_rays = static_cast<int>(r.integer("max_missing_rays", 0, 100, c.max_missing_rays));
  if (r.has("alignment_stride"))
  {
    r.fail("alignment_stride", "replaced by alignment_angle_deg, the same test at any scan "
                               "density (14 rays of 0.5 deg: 7 deg)");
  }
  c.alignment_angle_rad = degreesOr(r, "alignment_angle_deg", 0.1, 45.0, c.alignment_angle_rad);
  c.alignment_sigma = positiveOr(r, "alignment_sigma", c.alignment_sigma);
  c.min_cluster_points =
      static_cast<int>(r.integer("min_cluster_points", 3, 100000, c.min_cluster_points));
  c.min_cluster_length_m = nonNegativeOr(r, "min_cluster_length", c.min_cluster_length_m);
  c.outlier_sigma = r.inRange("outlier_sigma", 1.0, 100.0, c.outlier_sigma);
  c.merge_angle_rad = degreesOr(r, "merge_angle_deg", 0.0, 45.0, c.merge_angle_rad);
  c.merge_offset_m = nonNegativeOr(r, "merge_offset", c.merge_offset_m);
  c.max_yaw_mismatch_rad = degreesOr(r, "max_yaw_mismatch_deg", 0.0, 90.0, c.max_yaw_mismatch_rad);
  c.max_line_variance_m2 = positiveOr(r, "max_line_variance", c.max_line_variance_m2);
  c.duplicate_distance_m = nonNegativeOr(r, "duplicate_distance", c.duplicate_distance_m);
  c.duplicate_yaw_rad = degreesOr(r, "duplicate_yaw_deg", 0.0, 90.0, c.duplicate_yaw_rad);
  c.max_candidates = static_cast<int>(r.integer("max_candidates", 1, 1000, c.max_candidates));
  c.workspace_margin_m = nonNegativeOr(r, "workspace_margin", c.workspace_margin_m);
  c.gate_sigma = r.inRange("gate_sigma", 1.0, 100.0, c.gate_sigma);
  c.gate_min_m = positiveOr(r, "gate_min", c.gate_min_m);
  c.window_margin_m = nonNegativeOr(r, "window_margin", c.window_margin_m);
  c.max_iterations = static_cast<int>(r.integer("max_iterations", 1, 100, c.max_iterations));
  c.yaw_rate_sigma_rad_s = degreesOr(r, "yaw_rate_sigma_deg_s", 0.0, 90.0, c.yaw_rate_sigma_rad_s);
  c.min_points_per_direction = static_cast<int>(
      r.integer("min_points_per_direction", 3, 100000, c.min_points_per_direction));
  c.max_jump_m = positiveOr(r, "max_jump", c.max_jump_m);
  c.max_yaw_jump_rad = degreesOr(r, "max_yaw_jump_deg", 0.01, 180.0, c.max_yaw_jump_rad);
  c.confirm_max_distance_m = positiveOr(r, "confirm_max_distance", c.confirm_max_distance_m);
  c.relocalize_after_failures =
      static_cast<int>(r.integer("relocalize_after_failures", 1, 1000, c.relocalize_after_failures));
  c.relocalize_max_distance_m = positiveOr(r, "relocalize_max_distance", c.relocalize_max_distance_m);
  c.relocalize_max_rms_m = positiveOr(r, "relocalize_max_rms", c.relocalize_max_rms_m);
  r.rejectUnknownKeys();
  return c;
}

HeightEstimatorConfig loadHeightEstimatorConfig(const YamlReader& root)
{
  HeightEstimatorConfig c;
  YamlReader r = root;
  if (!section(root, "height_estimator", &r))
  {
    return c;
  }
  c.cone_half_angle_rad = degreesOr(r, "cone_half_angle_deg", 1.0, 80.0, c.cone_half_angle_rad);
  c.floor_support_fraction =
      r.inRange("floor_support_fraction", 0.01, 1.0, c.floor_support_fraction);
  c.min_floor_points = static_cast<int>(r.integer("min_floor_points", 2, 10000, c.min_floor_points));
  c.floor_inlier_sigma = r.inRange("floor_inlier_sigma", 1.0, 20.0, c.floor_inlier_sigma);
  c.floor_upper_sigma = r.inRange("floor_upper_sigma", 0.5, 20.0, c.floor_upper_sigma);
  c.floor_z_m = r.inRange("floor_z", -10.0, 10.0, c.floor_z_m);
  c.extrapolate_under_b = r.boolean("extrapolate_under_b", c.extrapolate_under_b);
  c.fictive_radius_m = positiveOr(r, "fictive_radius", c.fictive_radius_m);
  c.structure_sigma = r.inRange("structure_sigma", 0.0, 20.0, c.structure_sigma);
  c.min_structure_points =
      static_cast<int>(r.integer("min_structure_points", 1, 10000, c.min_structure_points));
  c.use_known_structure = r.boolean("use_known_structure", c.use_known_structure);
  c.wide_cone_half_angle_rad =
      degreesOr(r, "wide_cone_half_angle_deg", 1.0, 80.0, c.wide_cone_half_angle_rad);
  c.min_cone_floor_points =
      static_cast<int>(r.integer("min_cone_floor_points", 0, 10000, c.min_cone_floor_points));
  if (c.wide_cone_half_angle_rad < c.cone_half_angle_rad)
  {
    r.fail("wide_cone_half_angle_deg", "must not be narrower than cone_half_angle_deg");
  }
  r.rejectUnknownKeys();
  return c;
}

StructureConfig loadStructureConfig(const YamlReader& root)
{
  StructureConfig c;
  YamlReader r = root;
  if (!section(root, "structure", &r))
  {
    return c;
  }
  c.period_s = r.has("period") ? r.inRange("period", 0.1, 3600.0) : c.period_s;
  c.voxel_size_m = r.has("voxel_size") ? r.inRange("voxel_size", 0.001, 1.0) : c.voxel_size_m;
  c.xy_margin_m = nonNegativeOr(r, "xy_margin", c.xy_margin_m);
  if (r.has("z_range"))
  {
    c.z_range_m = r.interval("z_range");
  }
  c.track_cell_m = r.inRange("track_cell", 0.002, 0.5, c.track_cell_m);
  c.track_revisit_time_s = r.inRange("track_revisit_time", 1.0, 1e6, c.track_revisit_time_s);
  c.ridge_half_width_m = r.inRange("ridge_half_width", 0.0, 1.0, c.ridge_half_width_m);
  c.track_margin_m = r.inRange("track_margin", 0.0, 1.0, c.track_margin_m);
  c.height_map_cell_m = r.inRange("height_map_cell", 0.002, 0.02, c.height_map_cell_m);
  c.height_map_returns = static_cast<int>(r.integer("height_map_returns", 1, 1000, c.height_map_returns));
  c.height_map_min_returns = static_cast<int>(
      r.integer("height_map_min_returns", 1, c.height_map_returns, c.height_map_min_returns));
  r.rejectUnknownKeys();
  return c;
}

namespace
{
LidarEstimationConfig loadAll(const YamlReader& root)
{
  if (!root.node().IsMap())
  {
    throw core::ConfigError(root.file(), "(root)", "(not a map)", "must be a map of sections");
  }
  LidarEstimationConfig c;
  c.lidar = loadLidarModelConfig(root);
  c.wall_localizer = loadWallLocalizerConfig(root);
  c.height_estimator = loadHeightEstimatorConfig(root);
  c.structure = loadStructureConfig(root);
  c.source = root.file();
  return c;
}
}  // namespace

LidarEstimationConfig loadLidarEstimationConfigFile(const std::string& path)
{
  return loadAll(YamlReader::fromFile(path));
}

LidarEstimationConfig loadLidarEstimationConfigString(const std::string& yaml_text,
                                                      const std::string& source_name)
{
  return loadAll(YamlReader::fromString(yaml_text, source_name));
}

std::string defaultEstimationConfigPath()
{
  return core::configPath("estimation.yaml");
}

}  // namespace estimation
}  // namespace cdpr_printer
