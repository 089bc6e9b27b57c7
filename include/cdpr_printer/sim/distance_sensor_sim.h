// Range sensor under the valve, looking down the drum axis (-z of the drum frame)
// to the floor or the heap; and the drum's temperature / humidity sensor.
#ifndef CDPR_PRINTER_SIM_DISTANCE_SENSOR_SIM_H
#define CDPR_PRINTER_SIM_DISTANCE_SENSOR_SIM_H

#include "cdpr_printer/sim/noise.h"
#include "cdpr_printer/sim/room.h"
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
  void reset() { clock_.reset(); }

private:
  DistanceSensorConfig config_;
  NoiseRng rng_;
  SampleClock clock_;
};

struct EnvironmentConfig
{
  double rate_hz = 1.0;
  /// SHT31 class: slow drift (Gauss-Markov around the mean) + white noise.
  double temperature_mean_c = 21.0;
  double temperature_drift_sigma_c = 1.5;
  double temperature_drift_tau_s = 3600.0;
  double temperature_noise_c = 0.1;
  double humidity_mean_percent = 45.0;
  double humidity_drift_sigma_percent = 5.0;
  double humidity_drift_tau_s = 3600.0;
  double humidity_noise_percent = 1.0;
};

class EnvironmentSim
{
public:
  EnvironmentSim(const EnvironmentConfig& config, std::uint64_t seed);
  bool step(double t_s, EnvironmentSample* out);
  void reset()
  {
    clock_.reset();
    started_ = false;
  }

private:
  EnvironmentConfig config_;
  NoiseRng rng_;
  SampleClock clock_;
  GaussMarkov temperature_, humidity_;
  bool started_ = false;
  double last_t_s_ = 0.0;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_DISTANCE_SENSOR_SIM_H
