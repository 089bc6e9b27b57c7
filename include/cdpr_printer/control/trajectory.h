// The printed curve: a closed x-y curve through the artist's points, the periodic cubic
// spline parameterised by cumulative chord length (what scipy's
// CubicSpline(t, points, bc_type="periodic") gives for the same points), so that anyone can
// recompute the distance from B to it. Heights come from the layer number.
#ifndef CDPR_PRINTER_CONTROL_TRAJECTORY_H
#define CDPR_PRINTER_CONTROL_TRAJECTORY_H

#include "cdpr_printer/control/periodic_spline.h"
#include "cdpr_printer/control/trajectory_limits.h"
#include "cdpr_printer/core/config.h"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace cdpr_printer
{
namespace control
{
/// What the controller needs of the curve, by arc length s (wrapped into [0, length)).
class Trajectory
{
public:
  explicit Trajectory(const std::vector<Eigen::Vector2d>& points);

  double length_m() const { return length_m_; }
  const PeriodicSpline& spline() const { return spline_; }
  /// Arc length of spline parameter t, and its inverse (tables + Newton, no allocation).
  double arcLength(double t) const;
  double parameterAt(double s) const;
  Eigen::Vector2d point(double s) const;
  /// Unit tangent and signed curvature (1/m, positive turning left) at arc length s.
  Eigen::Vector2d tangent(double s) const;
  double curvature(double s) const;
  /// The curve sampled every `step_m` of arc length (closed: the first point is not repeated).
  std::vector<Eigen::Vector2d> sample(double step_m) const;
  /// Proper crossings of the curve with itself.
  int selfIntersections() const;
  double minRadiusOfCurvature_m() const;
  /// Smallest |dp/dt| over the spline (chord parameterisation: ~1; near 0 at a cusp).
  double minParametricSpeed() const;

private:
  PeriodicSpline spline_;
  // Arc length at regularly spaced parameter values (table_step_ apart).
  std::vector<double> arc_table_;
  double table_step_ = 0.0;
  double length_m_ = 0.0;
};

/// Most points a trajectory file may hold (more are refused before any computation). With the
/// points at least 1 mm apart, 30000 points are a curve of 30 m or more.
constexpr int kMaxTrajectoryPoints = 30000;

/// A trajectory file (config/trajectories/*.yaml), validated on load.
struct TrajectoryConfig
{
  std::string name;
  std::vector<Eigen::Vector2d> points;
  double speed_m_s = 0.03;
  int layers = 1;
  double first_layer_height_m = 1.0;
  double layer_rise_m = 0.0;
  std::string source;
  /// Nominal height of B on layer k (1-based).
  double layerHeight_m(int layer) const
  {
    return first_layer_height_m + (layer - 1) * layer_rise_m;
  }
};

/// How strict the load is. The defaults are the artist's constraints, from
/// config/trajectory_limits.yaml (shared with tools/design_trajectories).
struct TrajectoryChecks
{
  double workspace_margin_m = trajectoryLimits().workspace_margin_m;
  int min_self_intersections = trajectoryLimits().min_self_intersections;
  /// Tighter turns than this are a cusp for a drum hanging on cables.
  double min_radius_of_curvature_m = trajectoryLimits().min_radius_of_curvature_m;
  double min_parametric_speed = trajectoryLimits().min_parametric_speed;
  double min_speed_m_s = trajectoryLimits().min_speed_m_s;
  double max_speed_m_s = trajectoryLimits().max_speed_m_s;
  long max_layers = trajectoryLimits().max_layers;
};

/// Reads `trajectory:` (name, points, speed, layers, first_layer_height, layer_rise) and
/// checks it against the machine: core::ConfigError naming file, key, value and reason. Points
/// are [x, y] of unquoted finite numbers, 4 to kMaxTrajectoryPoints of them.
TrajectoryConfig loadTrajectoryFile(const std::string& path, const core::Geometry& geometry,
                                    const TrajectoryChecks& checks = TrajectoryChecks());
TrajectoryConfig loadTrajectoryString(const std::string& text, const std::string& source_name,
                                      const core::Geometry& geometry,
                                      const TrajectoryChecks& checks = TrajectoryChecks());

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_TRAJECTORY_H
