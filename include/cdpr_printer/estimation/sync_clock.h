// The time of a SYNC from its counter and its stamps. The state estimator aligns lidar fixes
// (stamped by the sensors' clock) with encoder states; a /winch/state stamp taken when the
// driver publishes jitters (on the simulator /clock follows the plant thread: stamps are
// 0-20 ms late, and now and then 0.1 s early or late), while SYNCs come every period from
// the master's timer. So t = offset + sequence x period, the offset being the median of
// stamp - sequence x period over a sliding window: outliers on either side do not move it,
// a clock frozen at start is forgotten, a slow drift between counter and clock is followed.
// A counter that goes back (driver restart) restarts the clock. Fixed-size, no allocation.
#ifndef CDPR_PRINTER_ESTIMATION_SYNC_CLOCK_H
#define CDPR_PRINTER_ESTIMATION_SYNC_CLOCK_H

#include "cdpr_printer/core/ring_buffer.h"

#include <cstdint>

namespace cdpr_printer
{
namespace estimation
{
class SyncClock
{
public:
  static constexpr int kMaxWindow = 512;
  /// period_s > 0; window: samples over which the median offset is taken (<= kMaxWindow).
  explicit SyncClock(double period_s = 0.01, int window = 200);

  /// The SYNC time of `sequence`, given the stamp it arrived with. A non-finite stamp: the
  /// clock's own time (NaN before the first sample).
  double time(std::uint64_t sequence, double stamp_s);
  /// Latest stamp minus its SYNC time (s): how far off the latest stamp was.
  double lastLateness() const { return lateness_s_; }
  double period() const { return period_s_; }

private:
  double period_s_;
  core::RingBuffer<double> candidates_;  // stamp - sequence x period, the last `window`
  double offset_s_ = 0.0;
  bool have_ = false;
  std::uint64_t last_sequence_ = 0;
  double lateness_s_ = 0.0;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_SYNC_CLOCK_H
