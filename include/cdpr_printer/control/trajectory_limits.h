// The trajectory contract: config/trajectory_limits.yaml, read by the trajectory loader (the
// defaults of TrajectoryChecks) and by tools/design_trajectories (python/cdpr_tools/
// trajectory_limits.py), so that the designer and the controller accept the same curves.
#ifndef CDPR_PRINTER_CONTROL_TRAJECTORY_LIMITS_H
#define CDPR_PRINTER_CONTROL_TRAJECTORY_LIMITS_H

#include <string>

namespace cdpr_printer
{
namespace control
{
struct TrajectoryLimits
{
  double workspace_margin_m = 0.0;
  double min_radius_of_curvature_m = 0.0;
  /// Smallest |dC/du| of the chord-length spline: below it, a cusp.
  double min_parametric_speed = 0.0;
  int min_self_intersections = 0;
  double min_speed_m_s = 0.0;
  double max_speed_m_s = 0.0;
  long max_layers = 0;
};

/// Reads and validates a limits file (core::ConfigError naming file, key, value and why).
TrajectoryLimits loadTrajectoryLimits(const std::string& path);
/// core::configPath("trajectory_limits.yaml"), read once (ConfigError while it is bad).
const TrajectoryLimits& trajectoryLimits();

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_TRAJECTORY_LIMITS_H
