#include "cdpr_printer/control/trajectory_limits.h"

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"

#include <Eigen/Core>

namespace cdpr_printer
{
namespace control
{
TrajectoryLimits loadTrajectoryLimits(const std::string& path)
{
  const core::YamlReader root = core::YamlReader::fromFile(path);
  const core::YamlReader r = root.child("trajectory_limits");
  TrajectoryLimits l;
  l.workspace_margin_m = r.inRange("workspace_margin_m", 0.0, 1.0);
  l.min_radius_of_curvature_m = r.inRange("min_radius_of_curvature_m", 1e-3, 10.0);
  l.min_parametric_speed = r.inRange("min_parametric_speed", 1e-6, 1.0);
  l.min_self_intersections = static_cast<int>(r.integer("min_self_intersections", 0, 1000));
  const Eigen::Vector2d speed = r.interval("speed_m_s");
  if (!(speed[0] > 0.0 && speed[1] <= 10.0))
  {
    r.fail("speed_m_s", "must be [min, max] m/s with 0 < min < max <= 10");
  }
  l.min_speed_m_s = speed[0];
  l.max_speed_m_s = speed[1];
  l.max_layers = r.integer("max_layers", 1, 10000000);
  root.rejectUnknownKeys();
  return l;
}

const TrajectoryLimits& trajectoryLimits()
{
  static const TrajectoryLimits limits =
      loadTrajectoryLimits(core::configPath("trajectory_limits.yaml"));
  return limits;
}

}  // namespace control
}  // namespace cdpr_printer
