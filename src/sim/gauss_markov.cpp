#include "cdpr_printer/sim/gauss_markov.h"

#include <cmath>

namespace cdpr_printer
{
namespace sim
{
GaussMarkov::GaussMarkov(double stationary_sigma, double tau_s, double initial)
  : sigma_(stationary_sigma), tau_s_(tau_s), random_walk_(!std::isfinite(tau_s)), x_(initial)
{
}

GaussMarkov GaussMarkov::randomWalk(double density_per_sqrt_s, double initial)
{
  GaussMarkov g;
  g.sigma_ = density_per_sqrt_s;
  g.random_walk_ = true;
  g.x_ = initial;
  return g;
}

double GaussMarkov::step(double dt_s, NoiseRng& rng)
{
  if (dt_s <= 0.0 || sigma_ <= 0.0)
  {
    return x_;
  }
  if (random_walk_)
  {
    x_ += sigma_ * std::sqrt(dt_s) * rng.gaussian();
  }
  else
  {
    const double phi = std::exp(-dt_s / tau_s_);
    x_ = phi * x_ + sigma_ * std::sqrt(1.0 - phi * phi) * rng.gaussian();
  }
  return x_;
}

}  // namespace sim
}  // namespace cdpr_printer
