// Period and wake-up lateness of a periodic thread (the SYNC thread's jitter).
#ifndef CDPR_PRINTER_CAN_PERIOD_STATS_ACCUMULATOR_H
#define CDPR_PRINTER_CAN_PERIOD_STATS_ACCUMULATOR_H

#include <cstdint>

namespace cdpr_printer
{
namespace can
{
/// Period and wake-up lateness statistics of a periodic thread (Welford; no allocation).
struct PeriodStatistics
{
  uint64_t samples = 0;
  double mean_period_s = 0.0;
  double min_period_s = 0.0;
  double max_period_s = 0.0;
  double std_period_s = 0.0;
  /// Wake-up after the absolute deadline.
  double mean_lateness_s = 0.0;
  double max_lateness_s = 0.0;
  /// Largest |period - nominal|.
  double max_jitter_s = 0.0;
};

class PeriodStatsAccumulator
{
public:
  explicit PeriodStatsAccumulator(double nominal_period_s) : nominal_s_(nominal_period_s) {}
  /// One cycle: the time since the previous event and how late the wake-up was.
  void add(double period_s, double lateness_s);
  void addLatenessOnly(double lateness_s);
  PeriodStatistics get() const;

private:
  double nominal_s_;
  uint64_t n_ = 0;
  uint64_t n_lateness_ = 0;
  double mean_ = 0.0, m2_ = 0.0, min_ = 0.0, max_ = 0.0;
  double lateness_sum_ = 0.0, lateness_max_ = 0.0, jitter_max_ = 0.0;
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_PERIOD_STATS_ACCUMULATOR_H
