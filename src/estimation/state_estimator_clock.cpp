#include "cdpr_printer/estimation/state_estimator_clock.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
SyncClock::SyncClock(double period_s, double leak_s_per_s)
  : period_s_(period_s > 0.0 && std::isfinite(period_s) ? period_s : 0.01)
  , leak_(leak_s_per_s >= 0.0 && std::isfinite(leak_s_per_s) ? leak_s_per_s : 0.0)
{
}

double SyncClock::time(std::uint64_t sequence, double stamp_s)
{
  if (have_ && sequence < last_sequence_)
  {
    have_ = false;  // the driver restarted: a new counter
  }
  const double nominal = static_cast<double>(sequence) * period_s_;
  if (!std::isfinite(stamp_s))
  {
    return have_ ? offset_s_ + nominal : std::numeric_limits<double>::quiet_NaN();
  }
  const double candidate = stamp_s - nominal;
  if (!have_)
  {
    offset_s_ = candidate;
    have_ = true;
  }
  else
  {
    const double elapsed = static_cast<double>(sequence - last_sequence_) * period_s_;
    offset_s_ = std::min(offset_s_ + leak_ * elapsed, candidate);
  }
  last_sequence_ = sequence;
  lateness_s_ = candidate - offset_s_;
  return offset_s_ + nominal;
}

}  // namespace estimation
}  // namespace cdpr_printer
