// SplitMix64 (Steele, Lea and Flood, 2014): a tiny generator of deterministic uniform random
// numbers, the same sequence on every platform and standard library (unlike
// std::uniform_real_distribution). It also derives independent seeds from one seed.
#ifndef CDPR_PRINTER_SIM_SPLIT_MIX64_H
#define CDPR_PRINTER_SIM_SPLIT_MIX64_H

#include <cstdint>

namespace cdpr_printer
{
namespace sim
{
class SplitMix64
{
public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  /// Uniform in [0, 1).
  double uniform();
  /// Uniform in [-1, 1).
  double symmetric() { return 2.0 * uniform() - 1.0; }

private:
  std::uint64_t state_;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_SPLIT_MIX64_H
