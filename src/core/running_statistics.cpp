#include "cdpr_printer/core/running_statistics.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace core
{
void RunningStatistics::add(double value)
{
  ++n_;
  const double delta = value - mean_;
  mean_ += delta / n_;
  m2_ += delta * (value - mean_);
  sum_sq_ += value * value;
  max_abs_ = std::max(max_abs_, std::abs(value));
}

double RunningStatistics::stddev() const { return n_ > 1 ? std::sqrt(m2_ / (n_ - 1)) : 0.0; }

double RunningStatistics::rms() const { return n_ ? std::sqrt(sum_sq_ / n_) : 0.0; }

}  // namespace core
}  // namespace cdpr_printer
