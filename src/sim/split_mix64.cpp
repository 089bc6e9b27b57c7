#include "cdpr_printer/sim/split_mix64.h"

namespace cdpr_printer
{
namespace sim
{
std::uint64_t SplitMix64::next()
{
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double SplitMix64::uniform()
{
  return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0);
}

}  // namespace sim
}  // namespace cdpr_printer
