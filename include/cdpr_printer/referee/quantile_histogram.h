// Quantiles of a positive quantity over a whole run in fixed memory (the referee's FK times).
#ifndef CDPR_PRINTER_REFEREE_QUANTILE_HISTOGRAM_H
#define CDPR_PRINTER_REFEREE_QUANTILE_HISTOGRAM_H

#include <vector>

namespace cdpr_printer
{
namespace referee
{
/// Quantiles of a positive quantity over a whole run in fixed memory: bins 1 % wide on a log
/// scale from `min_value` to `max_value` (beyond: the largest bin; the maximum is kept exact).
class QuantileHistogram
{
public:
  QuantileHistogram(double min_value, double max_value);
  /// Non-finite values are not counted.
  void add(double value);
  long count() const { return n_; }
  /// The nearest-rank q-quantile (q in [0, 1]), as the upper edge of its bin (at most 1 % over,
  /// never above the largest value); 0 when empty.
  double quantile(double q) const;

private:
  double log_min_, log_step_;
  std::vector<long> bins_;
  long n_ = 0;
  double max_ = 0.0;
};

}  // namespace referee
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_REFEREE_QUANTILE_HISTOGRAM_H
