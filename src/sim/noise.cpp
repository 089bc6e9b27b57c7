#include "cdpr_printer/sim/noise.h"

#include "cdpr_printer/sim/split_mix64.h"

#include <limits>

namespace cdpr_printer
{
namespace sim
{
std::uint64_t deriveSeed(std::uint64_t master_seed, std::uint64_t stream_id)
{
  SplitMix64 seeds(master_seed ^ (0xD1B54A32D192ED03ULL * (stream_id + 1)));
  seeds.next();
  return seeds.next();
}

NoiseRng::NoiseRng(std::uint64_t seed_value)
{
  seed(seed_value);
}

void NoiseRng::seed(std::uint64_t seed_value)
{
  SplitMix64 seeds(seed_value);
  for (auto& s : s_)
  {
    s = seeds.next();
  }
  has_spare_ = false;
}

static inline std::uint64_t rotl(std::uint64_t x, int k)
{
  return (x << k) | (x >> (64 - k));
}

std::uint64_t NoiseRng::next()
{
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double NoiseRng::uniform()
{
  // 53 random bits -> [0, 1).
  return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0);
}

double NoiseRng::gaussian()
{
  if (has_spare_)
  {
    has_spare_ = false;
    return spare_;
  }
  double u1 = uniform();
  if (u1 < std::numeric_limits<double>::min())
  {
    u1 = std::numeric_limits<double>::min();
  }
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  const double phi = 2.0 * M_PI * u2;
  spare_ = r * std::sin(phi);
  has_spare_ = true;
  return r * std::cos(phi);
}

}  // namespace sim
}  // namespace cdpr_printer
