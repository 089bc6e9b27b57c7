// The calling thread's CPU clock: what a computation cost, without the time the thread
// waited for a CPU (a wall-clock maximum on a busy computer is mostly preemption).
#ifndef CDPR_PRINTER_CORE_THREAD_CPU_CLOCK_H
#define CDPR_PRINTER_CORE_THREAD_CPU_CLOCK_H

#include <time.h>

namespace cdpr_printer
{
namespace core
{
/// CPU time of the calling thread (us, CLOCK_THREAD_CPUTIME_ID); 0 if the clock is missing.
inline double threadCpuNowUs()
{
  struct timespec ts
  {
  };
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) != 0)
  {
    return 0.0;
  }
  return static_cast<double>(ts.tv_sec) * 1e6 + static_cast<double>(ts.tv_nsec) * 1e-3;
}
}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_THREAD_CPU_CLOCK_H
