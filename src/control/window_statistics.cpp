#include "cdpr_printer/control/window_statistics.h"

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

}  // namespace control
}  // namespace cdpr_printer
