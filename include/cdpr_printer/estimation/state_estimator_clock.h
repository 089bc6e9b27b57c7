// The time of a SYNC from its counter. The state estimator aligns lidar fixes (stamped by the
// sensors' clock) with encoder states; a /winch/state stamp taken when the driver publishes
// can be late (on the simulator, /clock follows the plant thread, which may lag the bus by
// tens of steps under load), but SYNCs are produced every period by the master's timer. So
// t = offset + sequence x period, the offset tracking the earliest stamp - sequence x period
// seen (a stamp is never early), with a slow upward leak that follows a SYNC timer running
// a little slow. A counter that goes back (driver restart) restarts the clock.
#ifndef CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_CLOCK_H
#define CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_CLOCK_H

#include <cstdint>

namespace cdpr_printer
{
namespace estimation
{
class SyncClock
{
public:
  /// period_s > 0; leak: how fast (s per s) the offset may rise to follow a slow timer.
  explicit SyncClock(double period_s = 0.01, double leak_s_per_s = 1e-3);

  /// The SYNC time of `sequence`, given the stamp it arrived with. Non-finite stamps: the
  /// clock's own time (NaN before the first sample).
  double time(std::uint64_t sequence, double stamp_s);
  /// Latest stamp minus its SYNC time (s, >= 0 up to the leak): how late stamps are.
  double lastLateness() const { return lateness_s_; }
  double period() const { return period_s_; }

private:
  double period_s_;
  double leak_;
  bool have_ = false;
  double offset_s_ = 0.0;
  std::uint64_t last_sequence_ = 0;
  double lateness_s_ = 0.0;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_CLOCK_H
