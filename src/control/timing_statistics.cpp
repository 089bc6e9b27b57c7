#include "cdpr_printer/control/timing_statistics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cdpr_printer
{
namespace control
{
WindowStatistics::WindowStatistics(std::size_t window)
{
  if (window == 0)
  {
    throw std::invalid_argument("WindowStatistics: the window must hold at least one sample");
  }
  samples_.assign(window, 0.0);
  scratch_.assign(window, 0.0);
}

void WindowStatistics::add(double value)
{
  if (!std::isfinite(value))
  {
    ++rejected_;
    return;
  }
  samples_[next_] = value;
  next_ = (next_ + 1) % samples_.size();
  count_ = std::min(count_ + 1, samples_.size());
  ++total_;
}

void WindowStatistics::clear()
{
  next_ = 0;
  count_ = 0;
  total_ = 0;
  rejected_ = 0;
}

WindowStatistics::Summary WindowStatistics::summary() const
{
  Summary s;
  s.count = count_;
  if (count_ == 0)
  {
    return s;
  }
  // The newest count_ samples end just before next_; while the window is not full they are
  // the first count_ slots.
  const std::size_t n = samples_.size();
  const std::size_t first = count_ < n ? 0 : next_;
  double sum = 0.0;
  for (std::size_t i = 0; i < count_; ++i)
  {
    scratch_[i] = samples_[(first + i) % n];
    sum += scratch_[i];
  }
  const auto begin = scratch_.begin();
  const auto end = begin + static_cast<std::ptrdiff_t>(count_);
  std::sort(begin, end);
  const auto rank = [this](double p)
  {
    // Nearest rank: ceil(p * count) as a 1-based index, at least 1.
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(count_) - 1e-9));
    return std::max<std::size_t>(1, std::min(k, count_)) - 1;
  };
  s.p50 = scratch_[rank(0.50)];
  s.p99 = scratch_[rank(0.99)];
  s.max = scratch_[count_ - 1];
  s.mean = sum / static_cast<double>(count_);
  return s;
}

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
  used_.fill(true);
}

void ControllerTiming::winchStateReceived(uint64_t sync_sequence, double t_s)
{
  next_ = (next_ + 1) % kPending;
  sequences_[next_] = sync_sequence;
  received_s_[next_] = t_s;
  used_[next_] = false;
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

  for (std::size_t i = 0; i < kPending; ++i)
  {
    if (!used_[i] && sequences_[i] == sync_sequence)
    {
      // One latency per /winch/state: a second command from the same state is not a new sample.
      used_[i] = true;
      last_latency_s_ = t_s - received_s_[i];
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
