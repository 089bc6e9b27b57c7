#include "cdpr_printer/can/realtime.h"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

namespace cdpr_printer
{
namespace can
{
std::string applyRealtime(const RealtimeRequest& request, bool* fully_applied)
{
  bool ok = true;
  std::string text;
  if (request.sched_fifo)
  {
    sched_param param{};
    param.sched_priority = std::clamp(request.priority, sched_get_priority_min(SCHED_FIFO),
                                      sched_get_priority_max(SCHED_FIFO));
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
    if (rc == 0)
    {
      text = "SCHED_FIFO " + std::to_string(param.sched_priority);
    }
    else
    {
      ok = false;
      text = "SCHED_OTHER (SCHED_FIFO " + std::to_string(param.sched_priority) +
             " refused: " + std::strerror(rc) + ")";
    }
  }
  else
  {
    text = "SCHED_OTHER";
  }
  if (request.lock_memory)
  {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
    {
      text += "; memory locked";
    }
    else
    {
      ok = false;
      text += std::string("; memory not locked (mlockall: ") + std::strerror(errno) + ")";
    }
  }
  if (fully_applied)
  {
    *fully_applied = ok;
  }
  return text;
}

void sleepUntilNs(int64_t deadline_ns)
{
  timespec ts;
  ts.tv_sec = deadline_ns / 1000000000LL;
  ts.tv_nsec = deadline_ns % 1000000000LL;
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR)
  {
  }
}

}  // namespace can
}  // namespace cdpr_printer
