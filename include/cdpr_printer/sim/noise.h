// Deterministic random numbers for the sensor models: the same seed gives the
// same numbers on every platform (own generator and Gaussian, no std::
// distribution whose output is implementation defined).
#ifndef CDPR_PRINTER_SIM_NOISE_H
#define CDPR_PRINTER_SIM_NOISE_H

#include <cmath>
#include <cstdint>

namespace cdpr_printer
{
namespace sim
{
/// Seed for stream `stream_id` of the master seed (SplitMix64; stable when other sensors are
/// added).
std::uint64_t deriveSeed(std::uint64_t master_seed, std::uint64_t stream_id);

/// xoshiro256** generator with uniform and Gaussian draws.
class NoiseRng
{
public:
  explicit NoiseRng(std::uint64_t seed = 1);
  void seed(std::uint64_t seed);
  std::uint64_t next();
  /// Uniform in [0, 1).
  double uniform();
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box-Muller, cached second value).
  double gaussian();
  double gaussian(double sigma) { return sigma * gaussian(); }
  bool bernoulli(double p) { return uniform() < p; }

private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0.0;
};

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

/// Sample times of a sensor with its own rate, driven by the simulation's steps: the first
/// call samples, then one sample per period (a late step samples once and re-phases).
class SampleClock
{
public:
  explicit SampleClock(double rate_hz = 100.0) : period_s_(1.0 / rate_hz) {}
  bool due(double t_s)
  {
    if (!started_)
    {
      started_ = true;
      next_s_ = t_s;
    }
    // 1 ns tolerance: step times are sums of 10 ms and carry rounding.
    if (t_s + 1e-9 < next_s_)
    {
      return false;
    }
    next_s_ += period_s_;
    if (next_s_ <= t_s + 1e-9)
    {
      next_s_ = t_s + period_s_;
    }
    return true;
  }
  void reset() { started_ = false; }
  double period() const { return period_s_; }

private:
  double period_s_;
  double next_s_ = 0.0;
  bool started_ = false;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_NOISE_H
