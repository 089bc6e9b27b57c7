#include "cdpr_printer/control/controller_timing.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cdpr_printer
{
namespace control
{
ControllerTiming::ControllerTiming(double nominal_period_s, std::size_t window,
                                   double max_gap_periods)
  : nominal_period_s_(nominal_period_s)
  , max_gap_s_(max_gap_periods * nominal_period_s)
  , latency_(window)
  , jitter_(window)
{
  if (!(nominal_period_s > 0.0) || !(max_gap_periods >= 1.0))
  {
    throw std::invalid_argument(
        "ControllerTiming: the nominal period must be > 0 and the gap >= 1 period");
  }
}

void ControllerTiming::winchStateReceived(uint64_t sync_sequence, double t_s)
{
  pending_.push(Pending{sync_sequence, t_s, false});
}

double ControllerTiming::commandSent(uint64_t sync_sequence, double t_s)
{
  if (have_last_command_)
  {
    const double period_s = t_s - last_command_s_;
    if (period_s >= 0.0 && period_s <= max_gap_s_)
    {
      jitter_.add(std::fabs(period_s - nominal_period_s_));
    }
  }
  have_last_command_ = true;
  last_command_s_ = t_s;

  for (std::size_t i = 0; i < pending_.size(); ++i)
  {
    Pending& p = pending_[i];
    if (!p.used && p.sequence == sync_sequence)
    {
      // One latency per /winch/state: a second command from the same state is not a new sample.
      p.used = true;
      last_latency_s_ = t_s - p.received_s;
      max_latency_s_ = std::max(max_latency_s_, last_latency_s_);
      latency_.add(last_latency_s_);
      return last_latency_s_;
    }
  }
  ++unmatched_;
  return -1.0;
}

}  // namespace control
}  // namespace cdpr_printer
