// Running statistics of one quantity in fixed memory (Welford's update: no catastrophic
// cancellation over long runs).
#ifndef CDPR_PRINTER_CORE_RUNNING_STATISTICS_H
#define CDPR_PRINTER_CORE_RUNNING_STATISTICS_H

namespace cdpr_printer
{
namespace core
{
/// Running mean, standard deviation, RMS and extremes of one quantity.
class RunningStatistics
{
public:
  void add(double value);
  long count() const { return n_; }
  double mean() const { return n_ ? mean_ : 0.0; }
  /// Sample standard deviation (n - 1); 0 below two samples.
  double stddev() const;
  double rms() const;
  double maxAbs() const { return max_abs_; }

private:
  long n_ = 0;
  double mean_ = 0.0, m2_ = 0.0, sum_sq_ = 0.0, max_abs_ = 0.0;
};

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_RUNNING_STATISTICS_H
