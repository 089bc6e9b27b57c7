#include "cdpr_printer/sim/sensor_types.h"

#include <algorithm>

namespace cdpr_printer
{
namespace sim
{
DrumPose interpolatePose(const DrumPose& a, const DrumPose& b, double s)
{
  s = std::clamp(s, 0.0, 1.0);
  DrumPose out;
  out.b_world = a.b_world + s * (b.b_world - a.b_world);
  out.drum_to_world = a.drum_to_world.slerp(s, b.drum_to_world).normalized();
  return out;
}

}  // namespace sim
}  // namespace cdpr_printer
