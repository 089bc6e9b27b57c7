#include "cdpr_printer/can/period_stats_accumulator.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace can
{
void PeriodStatsAccumulator::add(double period_s, double lateness_s)
{
  ++n_;
  if (n_ == 1)
  {
    min_ = max_ = period_s;
  }
  min_ = std::min(min_, period_s);
  max_ = std::max(max_, period_s);
  const double delta = period_s - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_ += delta * (period_s - mean_);
  jitter_max_ = std::max(jitter_max_, std::abs(period_s - nominal_s_));
  addLatenessOnly(lateness_s);
}

void PeriodStatsAccumulator::addLatenessOnly(double lateness_s)
{
  ++n_lateness_;
  lateness_sum_ += lateness_s;
  lateness_max_ = std::max(lateness_max_, lateness_s);
}

PeriodStatistics PeriodStatsAccumulator::get() const
{
  PeriodStatistics s;
  s.samples = n_;
  s.mean_period_s = mean_;
  s.min_period_s = min_;
  s.max_period_s = max_;
  s.std_period_s = n_ > 1 ? std::sqrt(m2_ / static_cast<double>(n_ - 1)) : 0.0;
  s.mean_lateness_s = n_lateness_ > 0 ? lateness_sum_ / static_cast<double>(n_lateness_) : 0.0;
  s.max_lateness_s = lateness_max_;
  s.max_jitter_s = jitter_max_;
  return s;
}

}  // namespace can
}  // namespace cdpr_printer
