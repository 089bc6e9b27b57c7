// Range sensor under the valve, looking down the drum axis (-z of the drum frame)
// to the floor or the heap.
#ifndef CDPR_PRINTER_SIM_DISTANCE_SENSOR_SIM_H
#define CDPR_PRINTER_SIM_DISTANCE_SENSOR_SIM_H

#include "cdpr_printer/sim/noise.h"
#include "cdpr_printer/sim/room.h"
#include "cdpr_printer/sim/sample_clock.h"
#include "cdpr_printer/sim/sensor_types.h"

#include <cstdint>

namespace cdpr_printer
{
namespace sim
{
struct DistanceSensorConfig
{
  double rate_hz = 50.0;
  /// VL53L1X class time-of-flight sensor.
  double min_range_m = 0.04;
  double max_range_m = 4.0;
  double sigma_abs_m = 0.003;
  double sigma_rel = 0.005;
  double dropout_probability = 0.002;
  /// Sensor position below B along the drum axis (defaults to platform.valve_below_B).
  double below_b_m = 0.75;
};

class DistanceSensorSim
{
public:
  DistanceSensorSim(const DistanceSensorConfig& config, std::uint64_t seed);
  bool step(const DrumKinematics& kin, const Room& room, DistanceSample* out);
  /// Exact range (no noise), +inf outside [min, max].
  double trueRange(const DrumPose& pose, const Room& room) const;

private:
  DistanceSensorConfig config_;
  NoiseRng rng_;
  SampleClock clock_;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_DISTANCE_SENSOR_SIM_H
