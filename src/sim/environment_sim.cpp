#include "cdpr_printer/sim/environment_sim.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace sim
{
EnvironmentSim::EnvironmentSim(const EnvironmentConfig& config, std::uint64_t seed)
  : config_(config)
  , rng_(seed)
  , clock_(config.rate_hz)
  , temperature_(config.temperature_drift_sigma_c, config.temperature_drift_tau_s, 0.0)
  , humidity_(config.humidity_drift_sigma_percent, config.humidity_drift_tau_s, 0.0)
{
  // Start somewhere on the stationary distribution.
  temperature_.set(rng_.gaussian(config.temperature_drift_sigma_c));
  humidity_.set(rng_.gaussian(config.humidity_drift_sigma_percent));
}

bool EnvironmentSim::step(double t_s, EnvironmentSample* out)
{
  if (!std::isfinite(t_s) || !clock_.due(t_s))
  {
    return false;
  }
  const double dt = started_ ? t_s - last_t_s_ : 0.0;
  started_ = true;
  last_t_s_ = t_s;
  temperature_.step(dt, rng_);
  humidity_.step(dt, rng_);
  out->stamp_s = t_s;
  out->temperature_c = config_.temperature_mean_c + temperature_.value() +
                       rng_.gaussian(config_.temperature_noise_c);
  out->relative_humidity_percent = std::clamp(config_.humidity_mean_percent + humidity_.value() +
                                                  rng_.gaussian(config_.humidity_noise_percent),
                                              0.0, 100.0);
  return true;
}

}  // namespace sim
}  // namespace cdpr_printer
