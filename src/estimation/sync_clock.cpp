#include "cdpr_printer/estimation/sync_clock.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
SyncClock::SyncClock(double period_s, int window)
  : period_s_(period_s > 0.0 && std::isfinite(period_s) ? period_s : 0.01)
  , candidates_(static_cast<std::size_t>(std::max(1, std::min(window, kMaxWindow))))
{
}

double SyncClock::time(std::uint64_t sequence, double stamp_s)
{
  if (have_ && sequence < last_sequence_)
  {
    have_ = false;  // the driver restarted: a new counter
    candidates_.clear();
  }
  const double nominal = static_cast<double>(sequence) * period_s_;
  if (!std::isfinite(stamp_s))
  {
    return have_ ? offset_s_ + nominal : std::numeric_limits<double>::quiet_NaN();
  }
  const double candidate = stamp_s - nominal;
  candidates_.push(candidate);
  const std::size_t n = candidates_.size();
  std::array<double, kMaxWindow> sorted;
  for (std::size_t k = 0; k < n; ++k)
  {
    sorted[k] = candidates_[k];
  }
  std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.begin() + n);
  const double offset = sorted[n / 2];
  offset_s_ = offset;
  have_ = true;
  last_sequence_ = sequence;
  lateness_s_ = candidate - offset_s_;
  return offset_s_ + nominal;
}

}  // namespace estimation
}  // namespace cdpr_printer
