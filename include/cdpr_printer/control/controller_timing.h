// The controller's own timing: its period jitter and the /winch/state -> /winch/command latency.
// ROS-free; times are plain seconds of whichever clock the caller uses (the node uses the wall
// clock). Memory is taken at construction only.
#ifndef CDPR_PRINTER_CONTROL_CONTROLLER_TIMING_H
#define CDPR_PRINTER_CONTROL_CONTROLLER_TIMING_H

#include "cdpr_printer/control/window_statistics.h"
#include "cdpr_printer/core/ring_buffer.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace cdpr_printer
{
namespace control
{
/// Timing of the controller's periods. A command's latency runs from the reception of the
/// /winch/state whose SYNC the command's state was computed from to the command's
/// publication; its period is the time since the previous command computed from a state,
/// and the jitter is that period's deviation from the nominal one (absolute value). A gap
/// longer than `max_gap_periods` nominal periods (a stop, a restart) starts a new sequence
/// rather than counting as jitter.
class ControllerTiming
{
public:
  ControllerTiming(double nominal_period_s, std::size_t window, double max_gap_periods = 5.0);

  /// A /winch/state with this SYNC sequence arrived at `t_s`.
  void winchStateReceived(uint64_t sync_sequence, double t_s);
  /// A command computed from the state of `sync_sequence` was published at `t_s`. Returns
  /// its latency (s), or a negative value when that /winch/state was not seen (too old, or
  /// the state came from elsewhere).
  double commandSent(uint64_t sync_sequence, double t_s);
  /// A zero-speed or stop command: ends the current sequence of periods.
  void motionInterrupted() { have_last_command_ = false; }

  const WindowStatistics& latency() const { return latency_; }
  const WindowStatistics& jitter() const { return jitter_; }
  double lastLatency_s() const { return last_latency_s_; }
  double maxLatency_s() const { return max_latency_s_; }
  double nominalPeriod_s() const { return nominal_period_s_; }
  /// Commands whose /winch/state was not found.
  uint64_t unmatched() const { return unmatched_; }

private:
  static constexpr std::size_t kPending = 32;  // /winch/states remembered (0.32 s at 100 Hz)
  double nominal_period_s_;
  double max_gap_s_;
  struct Pending
  {
    uint64_t sequence;
    double received_s;
    bool used;
  };
  core::RingBuffer<Pending> pending_{kPending};
  WindowStatistics latency_;
  WindowStatistics jitter_;
  bool have_last_command_ = false;
  double last_command_s_ = 0.0;
  double last_latency_s_ = 0.0;
  double max_latency_s_ = 0.0;
  uint64_t unmatched_ = 0;
};

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_CONTROLLER_TIMING_H
