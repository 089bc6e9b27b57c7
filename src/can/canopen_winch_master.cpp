// The master's life: construction, start and stop, its two threads (or the caller's steps in
// lockstep), the machine clock, and what the receive thread does with each receive.
#include "cdpr_printer/can/canopen_winch_master.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "cdpr_printer/can/pdo_mapping.h"
#include "cdpr_printer/can/realtime.h"

namespace cdpr_printer
{
namespace can
{
using namespace canopen;
namespace cia = cia402;

CanopenWinchMaster::CanopenWinchMaster(const WinchDriverConfig& config, std::unique_ptr<CanBus> bus)
  : config_(config), bus_(std::move(bus)), jitter_(config.sync_period_s)
{
  validateWinchDriverConfig(config_);
  clock_epoch_ns_ = detail::monotonicNowNs();
  NodeTiming timing;
  timing.boot_timeout_ns = toNs(config_.boot_timeout_s);
  timing.sdo_timeout_ns = toNs(config_.sdo_timeout_s);
  timing.sdo_retries = config_.sdo_retries;
  timing.heartbeat_timeout_ns = toNs(config_.heartbeat_timeout_s * lossScale());
  drives_.reserve(config_.node_ids.size());
  for (uint8_t id : config_.node_ids)
  {
    drives_.emplace_back(id, makeConfigurationSteps(id, config_), timing, config_);
  }
  enable_requested_ = config_.enable_on_start;
  fillState(latest_);
  if (config_.paced)
  {
    pacer_ = std::make_unique<SyncPacer>(config_.sync_period_s, config_.time_scale,
                                         config_.pace_max_wait_s);
    // Every operational drive answered the previous SYNC (their encoders stay fresh).
    drives_consumer_ = pacer_->addConsumer("drives", 0);
    // While moving, the controller commands once per state: a few SYNCs of lag at most.
    command_consumer_ = pacer_->addConsumer("commands", 3);
  }
}

CanopenWinchMaster::~CanopenWinchMaster()
{
  stop();
}

void CanopenWinchMaster::start()
{
  if (running_.exchange(true))
  {
    return;
  }
  FrameBatch out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    bootAll(out);
  }
  sendAll(out);
  receive_thread_ = std::thread([this] { receiveLoop(); });
  sync_thread_ = std::thread([this] { pacer_ ? syncLoopPaced() : syncLoop(); });
}

void CanopenWinchMaster::stop()
{
  if (!running_.exchange(false))
  {
    return;
  }
  if (pacer_)
  {
    pacer_->wake();
  }
  if (sync_thread_.joinable())
  {
    sync_thread_.join();
  }
  if (receive_thread_.joinable())
  {
    receive_thread_.join();
  }
  // Leave the drives standing still, powered down to ready-to-switch-on.
  for (const auto& d : drives_)
  {
    bus_->send(makeCommandRpdo(d.node.id(), cia::kCmdShutdown, 0));
  }
}

CanopenWinchMaster::Drive* CanopenWinchMaster::findDrive(uint8_t node_id)
{
  for (auto& d : drives_)
  {
    if (d.node.id() == node_id)
    {
      return &d;
    }
  }
  return nullptr;
}

void CanopenWinchMaster::sendAll(const FrameBatch& out)
{
  for (int i = 0; i < out.count; ++i)
  {
    bus_->send(out.frames[i]);
  }
}

int64_t CanopenWinchMaster::nowNs() const
{
  if (stepped_clock_)
  {
    return stepped_clock_();
  }
  if (pacer_)
  {
    // The machine clock of a paced simulation: the SYNC count.
    return clock_epoch_ns_ + static_cast<int64_t>(paced_syncs_.load()) * toNs(config_.sync_period_s);
  }
  const int64_t wall = detail::monotonicNowNs();
  if (config_.time_scale == 1.0)
  {
    return wall;
  }
  return clock_epoch_ns_ +
         static_cast<int64_t>(static_cast<double>(wall - clock_epoch_ns_) * config_.time_scale);
}

double CanopenWinchMaster::lossScale() const
{
  // Scheduling hiccups of the processes on the bus are wall time: against an accelerated
  // simulator, loss detection keeps at least the wall-clock length it has in real time.
  return std::max(1.0, config_.time_scale);
}

double CanopenWinchMaster::commandTimeoutS() const
{
  return config_.command_timeout_s * lossScale();
}

double CanopenWinchMaster::maxSpeedRadS() const
{
  return config_.max_speed_rpm * 2.0 * cia::kPi / 60.0;
}

int64_t CanopenWinchMaster::wallNs(int64_t machine_ns) const
{
  if (config_.time_scale == 1.0)
  {
    return machine_ns;
  }
  return clock_epoch_ns_ + static_cast<int64_t>(static_cast<double>(machine_ns - clock_epoch_ns_) /
                                                config_.time_scale);
}

void CanopenWinchMaster::syncLoop()
{
  bool applied = false;
  const std::string rt = applyRealtime(config_.realtime, &applied);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    realtime_status_ = rt;
  }
  const int64_t period = toNs(config_.sync_period_s);
  int64_t deadline = nowNs() + period;
  while (running_)
  {
    sleepUntilNs(wallNs(deadline));
    syncCycle(nowNs(), deadline);
    deadline += period;
    const int64_t now = nowNs();
    if (deadline <= now)
    {
      // More than a period late (the process was stopped?): skip, keep the phase.
      deadline += ((now - deadline) / period + 1) * period;
    }
  }
}

void CanopenWinchMaster::syncLoopPaced()
{
  {
    std::lock_guard<std::mutex> lock(mutex_);
    realtime_status_ = "paced by the simulated machine's consumers (SYNC count = machine clock)";
  }
  while (running_)
  {
    const uint64_t next = paced_syncs_.load() + 1;
    pacer_->waitForTurn(next, running_);
    if (!running_)
    {
      break;
    }
    paced_syncs_.store(next);
    const int64_t now = nowNs();
    syncCycle(now, now);
    pacer_->sent(next, detail::monotonicNowNs());
  }
}

PaceStatistics CanopenWinchMaster::paceStatistics() const
{
  return pacer_ ? pacer_->statistics() : PaceStatistics();
}

uint64_t CanopenWinchMaster::syncSequence() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return sync_sequence_;
}

void CanopenWinchMaster::startStepped(std::function<int64_t()> clock_ns)
{
  if (running_.exchange(true))
  {
    return;
  }
  stepped_clock_ = std::move(clock_ns);
  FrameBatch out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    realtime_status_ = "stepped by the caller (lockstep)";
    bootAll(out);
  }
  sendAll(out);
}

void CanopenWinchMaster::syncNow()
{
  const int64_t now = nowNs();
  syncCycle(now, now);
}

int CanopenWinchMaster::pollNow()
{
  int handled = 0;
  while (receiveOnce(0))
  {
    ++handled;
  }
  return handled;
}

void CanopenWinchMaster::publish(const CycleState& s)
{
  std::lock_guard<std::mutex> lock(callback_mutex_);
  if (callback_)
  {
    callback_(s);
  }
}

void CanopenWinchMaster::receiveLoop()
{
  while (running_)
  {
    int64_t timeout = 1000000;  // at least every ms: timers and cycle deadlines
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (cycle_open_)
      {
        const int64_t left = sync_mono_ns_ + toNs(config_.sync_reply_timeout_s) - nowNs();
        // Machine time left -> wall time to wait.
        timeout = std::clamp<int64_t>(static_cast<int64_t>(left / config_.time_scale), 0, timeout);
      }
    }
    receiveOnce(timeout);
  }
}

bool CanopenWinchMaster::receiveOnce(int64_t timeout_ns)
{
  Frame frame;
  const BusResult r = bus_->receive(frame, timeout_ns);
  const int64_t now = nowNs();
  FrameBatch out;
  bool cycle_closed = false;
  bool reopen = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (r.ok())
    {
      handleFrame(frame, now, out);
      bus_closed_since_ns_ = 0;
    }
    else if (r.status == BusStatus::kClosed || r.status == BusStatus::kError)
    {
      if (bus_closed_since_ns_ == 0)
      {
        bus_closed_since_ns_ = now;
        std::snprintf(bus_text_.data(), bus_text_.size(), "bus %s: %s", bus_->describe().c_str(),
                      toString(r.status));
        latch("CAN bus connection lost (%s)", toString(r.status));
      }
      if (now - last_reopen_try_ns_ > 200000000)
      {
        reopen = true;
        last_reopen_try_ns_ = now;
      }
    }
    if (reopen_requested_)
    {
      reopen_requested_ = false;
      reopen = true;
    }
    runTimers(now, out);
    cycle_closed = closeCycleIfDue(now, false, publish_rx_);
  }
  sendAll(out);
  if (reopen)
  {
    try
    {
      bus_->reopen();
    }
    catch (const BusError& e)
    {
      std::lock_guard<std::mutex> lock(mutex_);
      std::snprintf(bus_text_.data(), bus_text_.size(), "%s", e.what());
    }
  }
  if (cycle_closed)
  {
    publish(publish_rx_);
  }
  if ((r.status == BusStatus::kClosed || r.status == BusStatus::kError) && !stepped_clock_)
  {
    // Do not spin on a dead socket, but keep the timers and the cycles on time.
    struct timespec ts
    {
      0, 1000000
    };
    nanosleep(&ts, nullptr);
  }
  return r.ok();
}

void CanopenWinchMaster::setCycleCallback(CycleCallback callback)
{
  std::lock_guard<std::mutex> lock(callback_mutex_);
  callback_ = std::move(callback);
}

CycleState CanopenWinchMaster::latest() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return latest_;
}

std::string CanopenWinchMaster::realtimeStatus() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return realtime_status_;
}

}  // namespace can
}  // namespace cdpr_printer
