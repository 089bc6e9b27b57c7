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

private:
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_NOISE_H
