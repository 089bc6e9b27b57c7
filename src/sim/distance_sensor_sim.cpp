#include "cdpr_printer/sim/distance_sensor_sim.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace sim
{
DistanceSensorSim::DistanceSensorSim(const DistanceSensorConfig& config, std::uint64_t seed)
  : config_(config), rng_(seed), clock_(config.rate_hz)
{
}

double DistanceSensorSim::trueRange(const DrumPose& pose, const Room& room) const
{
  const Ray ray{pose.toWorld(Eigen::Vector3d(0.0, 0.0, -config_.below_b_m)),
                pose.drum_to_world * Eigen::Vector3d(0.0, 0.0, -1.0)};
  const RayHit hit = room.castRay(ray, config_.max_range_m);
  if (!(hit.t >= config_.min_range_m && hit.t <= config_.max_range_m))
  {
    return std::numeric_limits<double>::infinity();
  }
  return hit.t;
}

bool DistanceSensorSim::step(const DrumKinematics& kin, const Room& room, DistanceSample* out)
{
  if (!std::isfinite(kin.time_s) || !kin.pose.b_world.allFinite() ||
      !kin.pose.drum_to_world.coeffs().allFinite() || !clock_.due(kin.time_s))
  {
    return false;
  }
  const double u = rng_.uniform();
  const double g = rng_.gaussian();
  double r = trueRange(kin.pose, room);
  if (std::isfinite(r))
  {
    r += std::hypot(config_.sigma_abs_m, config_.sigma_rel * r) * g;
    if (u < config_.dropout_probability || r < config_.min_range_m || r > config_.max_range_m)
    {
      r = std::numeric_limits<double>::infinity();
    }
  }
  out->stamp_s = kin.time_s;
  out->range_m = r;
  out->min_range_m = config_.min_range_m;
  out->max_range_m = config_.max_range_m;
  return true;
}

}  // namespace sim
}  // namespace cdpr_printer
