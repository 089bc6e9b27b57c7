#include "cdpr_printer/referee/quantile_histogram.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace referee
{
QuantileHistogram::QuantileHistogram(double min_value, double max_value)
  : log_min_(std::log(min_value)), log_step_(std::log(1.01))
{
  bins_.assign(static_cast<std::size_t>(std::ceil((std::log(max_value) - log_min_) / log_step_)) + 2, 0);
}

void QuantileHistogram::add(double value)
{
  if (!std::isfinite(value))
  {
    return;
  }
  const double x = value > 0.0 ? (std::log(value) - log_min_) / log_step_ : -1.0;
  const long last = static_cast<long>(bins_.size()) - 1;
  const long bin = x <= 0.0 ? 0 : std::min(last, static_cast<long>(std::ceil(x)));
  ++bins_[static_cast<std::size_t>(bin)];
  max_ = n_ == 0 ? value : std::max(max_, value);
  ++n_;
}

double QuantileHistogram::quantile(double q) const
{
  if (n_ == 0)
  {
    return 0.0;
  }
  const long rank = std::max(1L, static_cast<long>(std::ceil(std::min(1.0, std::max(0.0, q)) * n_)));
  long seen = 0;
  for (std::size_t i = 0; i < bins_.size(); ++i)
  {
    seen += bins_[i];
    if (seen >= rank)
    {
      // The last bin holds everything beyond the range: its edge says nothing, the maximum does.
      return i + 1 == bins_.size() ? max_
                                   : std::min(max_, std::exp(log_min_ + static_cast<double>(i) * log_step_));
    }
  }
  return max_;
}

}  // namespace referee
}  // namespace cdpr_printer
