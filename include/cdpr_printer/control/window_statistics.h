// p50 / p99 / max of a quantity over a sliding window of samples (the controller's timing). Memory
// is taken at construction only: adding samples and summarising allocate nothing.
#ifndef CDPR_PRINTER_CONTROL_WINDOW_STATISTICS_H
#define CDPR_PRINTER_CONTROL_WINDOW_STATISTICS_H

#include "cdpr_printer/core/ring_buffer.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace cdpr_printer
{
namespace control
{
/// p50 / p99 / max of the last `window` samples (nearest-rank percentiles: the p-th
/// percentile is the smallest sample with at least p % of the window at or below it).
class WindowStatistics
{
public:
  struct Summary
  {
    std::size_t count = 0;  // samples in the window
    double p50 = 0.0;
    double p99 = 0.0;
    double max = 0.0;
    double mean = 0.0;
  };

  /// `window` >= 1 (std::invalid_argument otherwise).
  explicit WindowStatistics(std::size_t window);

  /// A non-finite sample is not added (counted in rejected()).
  void add(double value);
  void clear();
  /// All zero when the window is empty.
  Summary summary() const;

  std::size_t window() const { return samples_.capacity(); }
  std::size_t count() const { return samples_.size(); }
  /// Samples added since construction or clear(), including those the window dropped.
  uint64_t total() const { return total_; }
  uint64_t rejected() const { return rejected_; }

private:
  core::RingBuffer<double> samples_;
  mutable std::vector<double> scratch_;  // summary() sorts a copy here
  uint64_t total_ = 0;
  uint64_t rejected_ = 0;
};

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_WINDOW_STATISTICS_H
