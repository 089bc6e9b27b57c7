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

void PeriodStatsAccumulator::add(double period_s, double lateness_s)
{
  ++n_;
  if (n_ == 1)
  {
    min_ = max_ = period_s;
  }
  min_ = std::min(min_, period_s);
  max_ = std::max(max_, period_s);
  const double delta = period_s - mean_;
  mean_ += delta / static_cast<double>(n_);
  m2_ += delta * (period_s - mean_);
  jitter_max_ = std::max(jitter_max_, std::abs(period_s - nominal_s_));
  addLatenessOnly(lateness_s);
}

void PeriodStatsAccumulator::addLatenessOnly(double lateness_s)
{
  ++n_lateness_;
  lateness_sum_ += lateness_s;
  lateness_max_ = std::max(lateness_max_, lateness_s);
}

PeriodStatistics PeriodStatsAccumulator::get() const
{
  PeriodStatistics s;
  s.samples = n_;
  s.mean_period_s = mean_;
  s.min_period_s = min_;
  s.max_period_s = max_;
  s.std_period_s = n_ > 1 ? std::sqrt(m2_ / static_cast<double>(n_ - 1)) : 0.0;
  s.mean_lateness_s = n_lateness_ > 0 ? lateness_sum_ / static_cast<double>(n_lateness_) : 0.0;
  s.max_lateness_s = lateness_max_;
  s.max_jitter_s = jitter_max_;
  return s;
}

void PeriodStatsAccumulator::reset()
{
  *this = PeriodStatsAccumulator(nominal_s_);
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
