// Real-time helpers of the SYNC thread: scheduling, memory locking, absolute-deadline sleep
// (its period statistics: period_stats_accumulator.h).
#ifndef CDPR_PRINTER_CAN_REALTIME_H
#define CDPR_PRINTER_CAN_REALTIME_H

#include <cstdint>
#include <string>

namespace cdpr_printer
{
namespace can
{
struct RealtimeRequest
{
  bool sched_fifo = false;
  int priority = 80;
  bool lock_memory = false;
};

/// Applies the request to the calling thread. Never fails: what could not be done
/// (EPERM without CAP_SYS_NICE / RLIMIT_MEMLOCK) is said in the returned text,
/// e.g. "SCHED_OTHER (SCHED_FIFO 80 refused: Operation not permitted); memory not locked".
std::string applyRealtime(const RealtimeRequest& request, bool* fully_applied = nullptr);

/// Absolute-deadline sleep on CLOCK_MONOTONIC (clock_nanosleep TIMER_ABSTIME, EINTR-safe).
void sleepUntilNs(int64_t monotonic_deadline_ns);

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_REALTIME_H
