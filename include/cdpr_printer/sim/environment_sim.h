// The drum's temperature / humidity sensor: slow drift around the mean plus white noise.
#ifndef CDPR_PRINTER_SIM_ENVIRONMENT_SIM_H
#define CDPR_PRINTER_SIM_ENVIRONMENT_SIM_H

#include "cdpr_printer/sim/gauss_markov.h"
#include "cdpr_printer/sim/noise.h"
#include "cdpr_printer/sim/sample_clock.h"
#include "cdpr_printer/sim/sensor_types.h"

#include <cstdint>

namespace cdpr_printer
{
namespace sim
{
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

#endif  // CDPR_PRINTER_SIM_ENVIRONMENT_SIM_H
