// A slowly drifting error of a sensor model (bias, temperature): first-order Gauss-Markov
// process or random walk, drawn from a NoiseRng.
#ifndef CDPR_PRINTER_SIM_GAUSS_MARKOV_H
#define CDPR_PRINTER_SIM_GAUSS_MARKOV_H

#include "cdpr_printer/sim/noise.h"

namespace cdpr_printer
{
namespace sim
{
/// First-order Gauss-Markov (Ornstein-Uhlenbeck) process, exact discretisation:
/// x' = -x/tau + w, stationary standard deviation sigma. tau = inf gives a random walk
/// with the given random-walk density (sigma per sqrt(s)).
class GaussMarkov
{
public:
  GaussMarkov() = default;
  GaussMarkov(double stationary_sigma, double tau_s, double initial = 0.0);
  /// Random walk: x += density * sqrt(dt) * N(0,1).
  static GaussMarkov randomWalk(double density_per_sqrt_s, double initial = 0.0);
  double step(double dt_s, NoiseRng& rng);
  double value() const { return x_; }
  void set(double x) { x_ = x; }

private:
  double sigma_ = 0.0;
  double tau_s_ = 1.0;
  bool random_walk_ = false;
  double x_ = 0.0;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_GAUSS_MARKOV_H
