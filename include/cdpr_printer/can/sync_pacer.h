// The pace of a simulated machine: when the master may send its next SYNC.
//
// In simulation the SYNC count is the machine clock (the simulator steps once per SYNC), so
// the master decides how fast machine time runs. A SYNC goes out when its wall deadline has
// come (period / speedup after the previous one) AND every consumer that a machine-time
// watchdog depends on has caught up: it reported a SYNC sequence no more than its allowed lag
// behind. On a busy computer machine time therefore slows down instead of running away from
// a process that lacked CPU for a moment. A consumer that stays behind for max_wait (wall) is
// treated as gone (killed, faulted: its own watchdogs must catch that at their usual machine
// time) and is not waited for again until it catches up by itself.
//
// Sequences: SYNC n is the n-th SYNC sent (1, 2, ...); a consumer reports the newest SYNC
// whose consequence it has seen (the drives answered it, the clock of its step arrived, a
// state computed from it, a command received after it).
//
// ROS-free. poll() is the decision at a given wall time (what the tests drive with their own
// clock); waitForTurn() is the SYNC thread's blocking loop around it.
#ifndef CDPR_PRINTER_CAN_SYNC_PACER_H
#define CDPR_PRINTER_CAN_SYNC_PACER_H

#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace cdpr_printer
{
namespace can
{
/// What the pace was: the achieved real-time factor and the wall time spent waiting.
struct PaceStatistics
{
  static constexpr int kMaxConsumers = 8;
  uint64_t syncs = 0;
  double machine_s = 0.0;
  double wall_s = 0.0;
  /// machine_s / wall_s since the first SYNC (0 before two SYNCs).
  double rtf_mean = 0.0;
  /// Lowest real-time factor of the completed 10 s wall windows (-1: no window completed).
  double rtf_lowest = -1.0;
  uint64_t windows = 0;
  /// Wall time a due SYNC waited for lagging consumers, and per consumer.
  double waited_s = 0.0;
  /// The longest single wait.
  double longest_wait_s = 0.0;
  int consumer_count = 0;
  std::array<const char*, kMaxConsumers> names{};
  std::array<double, kMaxConsumers> consumer_waited_s{};
  /// Times the consumer was given up (waited for max_wait without catching up).
  std::array<uint64_t, kMaxConsumers> gone{};
  std::array<bool, kMaxConsumers> present{};
};

class SyncPacer
{
public:
  static constexpr int kMaxConsumers = PaceStatistics::kMaxConsumers;
  static constexpr double kWindowS = 10.0;

  /// sync_period_s: machine s per SYNC; speedup: machine s per wall s at most; max_wait_s:
  /// wall s a due SYNC waits for one consumer before that consumer counts as gone.
  SyncPacer(double sync_period_s, double speedup, double max_wait_s);

  /// Before the first SYNC. `name` must outlive the pacer (a literal). Returns the id.
  int addConsumer(const char* name, uint32_t max_lag_syncs);
  /// Any thread: consumer `id` has seen the consequence of SYNC `sequence`.
  void report(int id, uint64_t sequence);
  /// Any thread: consumer `id` has nothing to say for now (a controller at rest): not waited
  /// for until its next report.
  void leave(int id);

  /// May SYNC `next` go at wall time now_ns? Updates waits and gives up consumers that
  /// waited max_wait. Before the first sent(), the deadline is now.
  bool poll(uint64_t next, int64_t now_ns);
  /// The SYNC thread: blocks until SYNC `next` may go (or `running` turns false).
  void waitForTurn(uint64_t next, const std::atomic<bool>& running);
  /// SYNC `sequence` went out at now_ns: the next deadline and the statistics.
  void sent(uint64_t sequence, int64_t now_ns);
  /// Wakes waitForTurn (shutdown).
  void wake();

  PaceStatistics statistics() const;
  double wallPeriodS() const { return wall_period_ns_ * 1e-9; }

private:
  struct Consumer
  {
    const char* name = "";
    uint32_t max_lag = 0;
    bool reported = false;
    uint64_t sequence = 0;
    bool present = false;
    int64_t waiting_since_ns = -1;
    double waited_s = 0.0;
    uint64_t gone = 0;
  };
  bool caughtUp(const Consumer& c, uint64_t next) const;
  /// The deadline passed: which consumers hold SYNC `next` back (and who is given up).
  bool consumersReady(uint64_t next, int64_t now_ns);

  const double period_s_;
  const int64_t wall_period_ns_;
  const int64_t max_wait_ns_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool woken_ = false;
  std::array<Consumer, kMaxConsumers> consumers_{};
  int count_ = 0;
  bool started_ = false;
  int64_t deadline_ns_ = 0;
  int64_t blocked_since_ns_ = -1;
  // Statistics.
  uint64_t syncs_ = 0;
  int64_t first_ns_ = 0, last_ns_ = 0;
  int64_t window_start_ns_ = 0;
  uint64_t window_start_syncs_ = 0;
  double rtf_lowest_ = -1.0;
  uint64_t windows_ = 0;
  double waited_s_ = 0.0, longest_wait_s_ = 0.0;
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_SYNC_PACER_H
