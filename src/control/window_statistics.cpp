#include "cdpr_printer/control/window_statistics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cdpr_printer
{
namespace control
{
namespace
{
std::size_t checkedWindow(std::size_t window)
{
  if (window == 0)
  {
    throw std::invalid_argument("WindowStatistics: the window must hold at least one sample");
  }
  return window;
}
}  // namespace

WindowStatistics::WindowStatistics(std::size_t window)
  : samples_(checkedWindow(window)), scratch_(window, 0.0)
{
}

void WindowStatistics::add(double value)
{
  if (!std::isfinite(value))
  {
    ++rejected_;
    return;
  }
  samples_.push(value);
  ++total_;
}

void WindowStatistics::clear()
{
  samples_.clear();
  total_ = 0;
  rejected_ = 0;
}

WindowStatistics::Summary WindowStatistics::summary() const
{
  Summary s;
  const std::size_t count = samples_.size();
  s.count = count;
  if (count == 0)
  {
    return s;
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < count; ++i)
  {
    scratch_[i] = samples_[i];
    sum += scratch_[i];
  }
  const auto begin = scratch_.begin();
  const auto end = begin + static_cast<std::ptrdiff_t>(count);
  std::sort(begin, end);
  const auto rank = [count](double p)
  {
    // Nearest rank: ceil(p * count) as a 1-based index, at least 1.
    const auto k = static_cast<std::size_t>(std::ceil(p * static_cast<double>(count) - 1e-9));
    return std::max<std::size_t>(1, std::min(k, count)) - 1;
  };
  s.p50 = scratch_[rank(0.50)];
  s.p99 = scratch_[rank(0.99)];
  s.max = scratch_[count - 1];
  s.mean = sum / static_cast<double>(count);
  return s;
}

}  // namespace control
}  // namespace cdpr_printer
