#include "cdpr_printer/can/sync_pacer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "cdpr_printer/can/can_bus.h"

namespace cdpr_printer
{
namespace can
{
namespace
{
int64_t toNs(double s)
{
  return static_cast<int64_t>(std::llround(s * 1e9));
}
// After a long wait the SYNCs may run at most this many periods behind their phase; beyond,
// the phase restarts (no long burst at full speed after a stall).
constexpr int64_t kCatchUpPeriods = 10;
}  // namespace

SyncPacer::SyncPacer(double sync_period_s, double speedup, double max_wait_s)
  : period_s_(sync_period_s)
  , wall_period_ns_(toNs(sync_period_s / speedup))
  , max_wait_ns_(toNs(max_wait_s))
{
  if (!(sync_period_s > 0.0) || !(speedup > 0.0) || !(max_wait_s > 0.0))
  {
    throw std::invalid_argument("SyncPacer: period, speedup and max_wait must be positive");
  }
}

int SyncPacer::addConsumer(const char* name, uint32_t max_lag_syncs)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (count_ >= kMaxConsumers)
  {
    throw std::invalid_argument("SyncPacer: too many consumers");
  }
  Consumer& c = consumers_[count_];
  c.name = name;
  c.max_lag = max_lag_syncs;
  return count_++;
}

void SyncPacer::report(int id, uint64_t sequence)
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (id < 0 || id >= count_)
    {
      return;
    }
    Consumer& c = consumers_[id];
    if (!c.reported || sequence > c.sequence)
    {
      c.sequence = sequence;
    }
    c.reported = true;
    // Caught up with the SYNCs sent so far: waited for from the next one on.
    c.present = c.present || caughtUp(c, syncs_ + 1);
  }
  cv_.notify_all();
}

void SyncPacer::leave(int id)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (id < 0 || id >= count_)
  {
    return;
  }
  Consumer& c = consumers_[id];
  c.present = false;
  c.reported = false;
  if (c.waiting_since_ns >= 0)
  {
    c.waited_s += (detail::monotonicNowNs() - c.waiting_since_ns) * 1e-9;
    c.waiting_since_ns = -1;
  }
}

bool SyncPacer::caughtUp(const Consumer& c, uint64_t next) const
{
  return c.reported && c.sequence + c.max_lag + 1 >= next;
}

bool SyncPacer::consumersReady(uint64_t next, int64_t now_ns)
{
  bool ready = true;
  for (int i = 0; i < count_; ++i)
  {
    Consumer& c = consumers_[i];
    const bool caught = caughtUp(c, next);
    if (caught || !c.present)
    {
      if (c.waiting_since_ns >= 0)
      {
        c.waited_s += (now_ns - c.waiting_since_ns) * 1e-9;
        c.waiting_since_ns = -1;
      }
      // Caught up: waited for from now on (again, if it had been given up).
      c.present = c.present || caught;
      continue;
    }
    if (c.waiting_since_ns < 0)
    {
      c.waiting_since_ns = now_ns;
    }
    if (now_ns - c.waiting_since_ns >= max_wait_ns_)
    {
      c.present = false;
      c.gone++;
      c.waited_s += (now_ns - c.waiting_since_ns) * 1e-9;
      c.waiting_since_ns = -1;
      continue;
    }
    ready = false;
  }
  if (!ready && blocked_since_ns_ < 0)
  {
    blocked_since_ns_ = now_ns;
  }
  if (ready && blocked_since_ns_ >= 0)
  {
    const double w = (now_ns - blocked_since_ns_) * 1e-9;
    waited_s_ += w;
    longest_wait_s_ = std::max(longest_wait_s_, w);
    blocked_since_ns_ = -1;
  }
  return ready;
}

bool SyncPacer::poll(uint64_t next, int64_t now_ns)
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (started_ && now_ns < deadline_ns_)
  {
    return false;
  }
  return consumersReady(next, now_ns);
}

void SyncPacer::waitForTurn(uint64_t next, const std::atomic<bool>& running)
{
  std::unique_lock<std::mutex> lock(mutex_);
  while (running && !woken_)
  {
    const int64_t now = detail::monotonicNowNs();
    if (started_ && now < deadline_ns_)
    {
      cv_.wait_for(lock, std::chrono::nanoseconds(deadline_ns_ - now));
      continue;
    }
    if (consumersReady(next, now))
    {
      return;
    }
    // A report wakes the wait; the bound keeps the give-up time honest.
    cv_.wait_for(lock, std::chrono::milliseconds(1));
  }
  woken_ = false;
}

void SyncPacer::sent(uint64_t sequence, int64_t now_ns)
{
  (void)sequence;
  std::lock_guard<std::mutex> lock(mutex_);
  if (!started_)
  {
    started_ = true;
    first_ns_ = window_start_ns_ = now_ns;
    deadline_ns_ = now_ns;
  }
  deadline_ns_ += wall_period_ns_;
  deadline_ns_ = std::max(deadline_ns_, now_ns - (kCatchUpPeriods - 1) * wall_period_ns_);
  syncs_++;
  last_ns_ = now_ns;
  if (now_ns - window_start_ns_ >= toNs(kWindowS))
  {
    const double rtf = static_cast<double>(syncs_ - window_start_syncs_ - (windows_ == 0 ? 1 : 0)) *
                       period_s_ / ((now_ns - window_start_ns_) * 1e-9);
    rtf_lowest_ = windows_ == 0 ? rtf : std::min(rtf_lowest_, rtf);
    windows_++;
    window_start_ns_ = now_ns;
    window_start_syncs_ = syncs_;
  }
}

void SyncPacer::wake()
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    woken_ = true;
  }
  cv_.notify_all();
}

PaceStatistics SyncPacer::statistics() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  PaceStatistics s;
  s.syncs = syncs_;
  s.machine_s = static_cast<double>(syncs_) * period_s_;
  s.wall_s = (last_ns_ - first_ns_) * 1e-9;
  s.rtf_mean = syncs_ >= 2 && s.wall_s > 0.0 ? static_cast<double>(syncs_ - 1) * period_s_ / s.wall_s : 0.0;
  s.rtf_lowest = rtf_lowest_;
  s.windows = windows_;
  s.waited_s = waited_s_;
  s.longest_wait_s = longest_wait_s_;
  s.consumer_count = count_;
  for (int i = 0; i < count_; ++i)
  {
    s.names[i] = consumers_[i].name;
    s.consumer_waited_s[i] = consumers_[i].waited_s;
    s.gone[i] = consumers_[i].gone;
    s.present[i] = consumers_[i].present;
  }
  return s;
}

}  // namespace can
}  // namespace cdpr_printer
