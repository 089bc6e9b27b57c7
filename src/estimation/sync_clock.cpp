#include "cdpr_printer/estimation/sync_clock.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
SyncClock::SyncClock(double period_s, int window)
  : period_s_(period_s > 0.0 && std::isfinite(period_s) ? period_s : 0.01)
  , window_(std::max(1, std::min(window, kMaxWindow)))
{
}

double SyncClock::time(std::uint64_t sequence, double stamp_s)
{
  if (have_ && sequence < last_sequence_)
  {
    have_ = false;  // the driver restarted: a new counter
    size_ = 0;
  }
  const double nominal = static_cast<double>(sequence) * period_s_;
  if (!std::isfinite(stamp_s))
  {
    return have_ ? offset_s_ + nominal : std::numeric_limits<double>::quiet_NaN();
  }
  const double candidate = stamp_s - nominal;
  candidates_[head_] = candidate;
  head_ = (head_ + 1) % window_;
  size_ = std::min(size_ + 1, window_);
  std::array<double, kMaxWindow> sorted;
  std::copy(candidates_.begin(), candidates_.begin() + size_, sorted.begin());
  std::nth_element(sorted.begin(), sorted.begin() + size_ / 2, sorted.begin() + size_);
  const double offset = sorted[size_ / 2];
  offset_s_ = offset;
  have_ = true;
  last_sequence_ = sequence;
  lateness_s_ = candidate - offset_s_;
  return offset_s_ + nominal;
}

}  // namespace estimation
}  // namespace cdpr_printer
