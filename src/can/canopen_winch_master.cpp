#include "cdpr_printer/can/canopen_winch_master.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "cdpr_printer/can/error_frame.h"
#include "cdpr_printer/can/pdo_mapping.h"

namespace cdpr_printer
{
namespace can
{
using namespace canopen;
namespace cia = cia402;

namespace
{
int64_t toNs(double s)
{
  return static_cast<int64_t>(std::llround(s * 1e9));
}

template <std::size_t N>
void vformatInto(std::array<char, N>& buffer, const char* format, va_list args)
{
  std::vsnprintf(buffer.data(), N, format, args);
}

template <std::size_t N>
void clearText(std::array<char, N>& buffer)
{
  buffer[0] = '\0';
}

}  // namespace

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
    const int64_t now = nowNs();
    for (auto& d : drives_)
    {
      restartBoot(d, now, out);
    }
  }
  sendAll(out);
  receive_thread_ = std::thread([this] { receiveLoop(); });
  sync_thread_ = std::thread([this] { syncLoop(); });
}

void CanopenWinchMaster::stop()
{
  if (!running_.exchange(false))
  {
    return;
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

void CanopenWinchMaster::latch(const char* format, ...)
{
  if (latched_)
  {
    return;  // the first cause is the one to report
  }
  latched_ = true;
  latched_ns_ = nowNs();
  // Motion after a stop needs an explicit enable, whatever recovers it.
  enable_requested_ = false;
  for (auto& d : drives_)
  {
    d.stop_step = StopStep::kHalt;
    d.stop_step_ns = latched_ns_;
    d.stop_confirmed = false;
  }
  va_list args;
  va_start(args, format);
  vformatInto(stop_reason_, format, args);
  va_end(args);
}

void CanopenWinchMaster::reject(CommandResult result, const char* format, ...)
{
  rejected_commands_++;
  const int n = std::snprintf(last_rejection_.data(), last_rejection_.size(), "%s: ",
                              toString(result));
  if (n > 0 && static_cast<std::size_t>(n) < last_rejection_.size())
  {
    va_list args;
    va_start(args, format);
    std::vsnprintf(last_rejection_.data() + n, last_rejection_.size() - n, format, args);
    va_end(args);
  }
  // Nothing moves on a bad command: zero until a valid one.
  have_command_ = false;
}

void CanopenWinchMaster::restartBoot(Drive& d, int64_t now_ns, FrameBatch& out)
{
  d.node.restartBoot(now_ns, out);
  d.profile.forgetPosition();
  d.missed_syncs = 0;
}

void CanopenWinchMaster::handleFrame(const Frame& frame, int64_t now_ns, FrameBatch& out)
{
  if (frame.error)
  {
    const BusErrorInfo info = decodeErrorFrame(frame);  // rare path: may allocate
    std::snprintf(bus_text_.data(), bus_text_.size(), "%s", info.text.c_str());
    if (info.error_passive)
    {
      bus_error_passive_ = true;
    }
    if (info.back_to_active)
    {
      bus_error_passive_ = false;
    }
    if (info.bus_off)
    {
      bus_off_ = true;
      latch("CAN bus-off (%s)", info.text.c_str());
    }
    if (info.restarted)
    {
      bus_off_ = false;
      reopen_requested_ = true;
    }
    return;
  }
  if (frame.extended || frame.rtr)
  {
    return;
  }
  Drive* d = findDrive(frame.id & 0x7F);
  if (d == nullptr)
  {
    return;
  }
  RemoteNode& node = d->node;
  node.noteRx(now_ns);
  const uint32_t function = frame.id & 0x780;
  // CANopen layer: NMT error control, SDO (boot configuration), EMCY.
  if (function == kCobHeartbeatBase)
  {
    if (node.onHeartbeat(frame, now_ns, out))
    {
      latch("%s", node.failure());
    }
    return;
  }
  if (function == kCobSdoTxBase)
  {
    if (node.onSdo(frame, now_ns, out))
    {
      latch("%s", node.failure());
    }
    return;
  }
  if (function == kCobEmcyBase)
  {
    if (node.onEmcy(frame))
    {
      latch("%s", node.failure());
    }
    return;
  }
  // CiA 402 layer: the process data of kWinchPdos.
  const bool status = frame.id == kWinchPdos[kTpdoStatus].cobId(node.id());
  const bool velocity = frame.id == kWinchPdos[kTpdoVelocity].cobId(node.id());
  if (!status && !velocity)
  {
    return;
  }
  node.onPdo();
  if (status)
  {
    const Cia402Drive::Sample sample = d->profile.onStatusPosition(frame, now_ns);
    if (sample == Cia402Drive::Sample::kRejected)
    {
      return;
    }
    if (sample == Cia402Drive::Sample::kFault)
    {
      if (node.faultText()[0] == '\0')
      {
        node.setFaultText("CiA 402 %s", cia::toString(d->profile.state()));
      }
      latch("drive %u in CiA 402 fault (%s)", node.id(), node.faultText().data());
    }
    if (cycle_open_)
    {
      d->got_tpdo1 = true;
      last_reply_ns_ = now_ns;
    }
  }
  else
  {
    if (d->profile.onVelocity(frame) == Cia402Drive::Sample::kRejected)
    {
      return;
    }
    if (cycle_open_)
    {
      d->got_tpdo2 = true;
      last_reply_ns_ = now_ns;
    }
  }
}

void CanopenWinchMaster::runTimers(int64_t now_ns, FrameBatch& out)
{
  for (auto& d : drives_)
  {
    if (d.node.runTimers(now_ns, out))
    {
      latch("%s", d.node.failure());
    }
    if (d.profile.faultResetFailed(now_ns))
    {
      d.node.setFaultText("fault reset failed: still in CiA 402 fault");
      latch("drive %u fault reset failed", d.node.id());
    }
  }
  superviseStop(now_ns);
}

void CanopenWinchMaster::superviseStop(int64_t now_ns)
{
  if (!latched_)
  {
    return;
  }
  const int64_t timeout = toNs(config_.stop_confirm_timeout_s * lossScale());
  for (auto& d : drives_)
  {
    d.stop_confirmed = d.profile.standstillSince(latched_ns_);
    if (d.stop_confirmed)
    {
      d.stop_step_ns = now_ns;  // the escalation clock counts unconfirmed time only
    }
    else if (d.stop_step < StopStep::kDisableVoltage && now_ns - d.stop_step_ns > timeout)
    {
      d.stop_step = static_cast<StopStep>(static_cast<int>(d.stop_step) + 1);
      d.stop_step_ns = now_ns;
    }
  }
}

bool CanopenWinchMaster::heartbeatAllowed(int64_t now_ns) const
{
  if (!latched_)
  {
    return true;
  }
  const int64_t timeout = toNs(config_.stop_confirm_timeout_s * lossScale());
  for (const auto& d : drives_)
  {
    if (d.stop_confirmed || d.node.link() == DriveLink::kWaitingBootUp)
    {
      continue;  // stopped, or restarted and not yet configured (PDOs off)
    }
    const bool silent = now_ns - d.node.lastRxNs() > timeout;
    const bool exhausted =
        d.stop_step == StopStep::kDisableVoltage && now_ns - d.stop_step_ns > timeout;
    if (silent || exhausted)
    {
      return false;
    }
  }
  return true;
}

void CanopenWinchMaster::buildRpdos(int64_t now_ns, FrameBatch& out, bool from_sync)
{
  bool all_enabled = true;
  for (const auto& d : drives_)
  {
    all_enabled = all_enabled && d.node.link() == DriveLink::kOperational &&
                  d.profile.state() == cia::State::kOperationEnabled;
  }
  const bool command_valid = have_command_ && command_ns_ >= commands_valid_from_ns_ &&
                             now_ns - command_ns_ <= toNs(commandTimeoutS());
  rpdo_command_valid_ = command_valid;
  const double limit = config_.max_speed_rpm * 2.0 * cia::kPi / 60.0;
  for (std::size_t i = 0; i < drives_.size(); ++i)
  {
    Drive& d = drives_[i];
    // Stopped: every drive that may hear its RPDO gets the stop, the lost one included.
    const DriveLink link = d.node.link();
    const bool addressed =
        latched_ ? link != DriveLink::kWaitingBootUp : link == DriveLink::kOperational;
    if (!addressed)
    {
      d.commanded_rad_s = 0.0;
      continue;
    }
    uint16_t cw;
    double target = 0.0;
    if (latched_)
    {
      cw = d.profile.stopControlword(d.stop_step);
    }
    else
    {
      cw = d.profile.controlword(enable_requested_, from_sync);
      if (enable_requested_ && all_enabled && command_valid && command_enable_)
      {
        // setCommand rejected anything beyond the margin: this only trims the margin.
        target = std::clamp(command_rad_s_[i], -limit, limit);
      }
    }
    const int32_t centi_rpm = cia::radPerSecToCentiRpm(target);
    d.commanded_rad_s = cia::centiRpmToRadPerSec(centi_rpm);
    out.push(makeCommandRpdo(d.node.id(), cw, centi_rpm));
  }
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

void CanopenWinchMaster::syncCycle(int64_t wake, int64_t deadline)
{
  const int64_t hb_period = toNs(config_.master_heartbeat_period_s);
  if (next_heartbeat_ns_ < 0)
  {
    next_heartbeat_ns_ = deadline;
  }
  const Frame sync = makeSync();
  bus_->send(sync);
  const int64_t real = stepped_clock_ ? wake : stamp_clock_ ? stamp_clock_() : detail::realtimeNowNs();
  FrameBatch out;
  bool publish_late = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (cycle_open_)
    {
      // The receive thread did not get to close the last cycle (stuck on a dead bus?):
      // publish it from here, incomplete, so that the state never goes quiet.
      cycle_overruns_++;
      publish_late = closeCycleIfDue(wake, true, publish_sync_);
    }
    sync_sequence_++;
    sync_mono_ns_ = wake;
    sync_real_ns_ = real;
    last_reply_ns_ = wake;
    cycle_open_ = true;
    for (auto& d : drives_)
    {
      d.got_tpdo1 = d.got_tpdo2 = false;
    }
    if (previous_sync_ns_ != 0)
    {
      jitter_.add((wake - previous_sync_ns_) * 1e-9, (wake - deadline) * 1e-9);
    }
    buildRpdos(wake, out, true);
    master_heartbeat_ = hb_period > 0 && heartbeatAllowed(wake);
    if (hb_period > 0 && wake >= next_heartbeat_ns_)
    {
      if (master_heartbeat_)
      {
        out.push(makeHeartbeat(config_.master_node_id, NmtState::kOperational));
      }
      next_heartbeat_ns_ += hb_period;
      if (next_heartbeat_ns_ <= wake)
      {
        next_heartbeat_ns_ = wake + hb_period;
      }
    }
  }
  sendAll(out);
  if (publish_late)
  {
    publish(publish_sync_);
  }
  previous_sync_ns_ = wake;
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
    const int64_t now = nowNs();
    for (auto& d : drives_)
    {
      restartBoot(d, now, out);
    }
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

bool CanopenWinchMaster::closeCycleIfDue(int64_t now_ns, bool force, CycleState& out)
{
  if (!cycle_open_)
  {
    return false;
  }
  bool all_in = true;  // every operational drive answered
  bool all_operational = true;
  for (const auto& d : drives_)
  {
    if (d.node.link() != DriveLink::kOperational)
    {
      all_operational = false;
    }
    else if (!(d.got_tpdo1 && d.got_tpdo2))
    {
      all_in = false;
    }
  }
  if (!all_in && !force && now_ns < sync_mono_ns_ + toNs(config_.sync_reply_timeout_s))
  {
    return false;
  }
  cycle_open_ = false;
  if (all_in)
  {
    last_reply_ns_ = std::max(last_reply_ns_, sync_mono_ns_);
  }
  else
  {
    last_reply_ns_ = now_ns;
  }
  for (auto& d : drives_)
  {
    if (d.node.link() != DriveLink::kOperational)
    {
      continue;
    }
    if (d.got_tpdo1 && d.got_tpdo2)
    {
      d.missed_syncs = 0;
    }
    else if (++d.missed_syncs > static_cast<uint32_t>(config_.max_missed_syncs * lossScale()))
    {
      char text[64];
      std::snprintf(text, sizeof(text), "no TPDO answer to %u consecutive SYNCs", d.missed_syncs);
      char failure[64];
      std::snprintf(failure, sizeof(failure), "drive %u stopped answering SYNC", d.node.id());
      d.node.fail(text, failure);
      latch("%s", failure);
    }
  }
  fillState(out);
  out.complete = all_in && all_operational;
  latest_ = out;
  return true;
}

void CanopenWinchMaster::fillState(CycleState& s) const
{
  s.sync_sequence = sync_sequence_;
  s.sync_stamp_ns = sync_real_ns_;
  s.reply_delay_s = (last_reply_ns_ - sync_mono_ns_) * 1e-9;
  bool all_operational = true;
  bool all_enabled = true;
  for (const auto& d : drives_)
  {
    all_operational = all_operational && d.node.link() == DriveLink::kOperational;
    all_enabled = all_enabled && d.node.link() == DriveLink::kOperational &&
                  d.profile.state() == cia::State::kOperationEnabled;
  }
  s.safety = latched_ ? SafetyState::kStopped
                      : (all_enabled && enable_requested_
                             ? SafetyState::kEnabled
                             : (all_operational ? SafetyState::kReady : SafetyState::kStarting));
  s.enable_requested = enable_requested_;
  // What the RPDOs of this cycle did, not the clock at publishing: a state never says
  // "timed out" beside the non-zero speeds its SYNC still sent.
  s.command_timeout = !rpdo_command_valid_;
  s.bus_off = bus_off_;
  s.bus_error_passive = bus_error_passive_;
  s.stop_reason = stop_reason_;
  s.bus_text = bus_text_;
  s.sync_jitter = jitter_.get();
  const BusCounters& c = bus_->counters();
  s.tx_frames = c.tx_frames;
  s.rx_frames = c.rx_frames;
  s.rx_error_frames = c.rx_error_frames;
  s.tx_failures = c.tx_failures;
  s.rx_malformed = c.rx_malformed;
  s.cycle_overruns = cycle_overruns_;
  s.master_heartbeat = master_heartbeat_;
  s.rejected_commands = rejected_commands_;
  s.last_rejection = last_rejection_;
  s.drive_count = static_cast<int>(drives_.size());
  const double rad_per_count = 2.0 * cia::kPi / config_.encoder_counts_per_turn;
  for (std::size_t i = 0; i < drives_.size(); ++i)
  {
    const Drive& d = drives_[i];
    DriveStatus& o = s.drives[i];
    o.node_id = d.node.id();
    o.link = d.node.link();
    o.nmt = d.node.nmt();
    o.state = d.profile.state();
    o.statusword = d.profile.statusword();
    o.encoder_count = d.profile.lastCount();
    o.motor_angle_rad = static_cast<double>(d.profile.totalCounts()) * rad_per_count;
    o.velocity_rad_s = d.profile.velocityRadS();
    o.commanded_rad_s = d.commanded_rad_s;
    o.fresh = d.got_tpdo1 && d.got_tpdo2;
    o.fault =
        d.node.link() == DriveLink::kFailed || d.profile.faulted() || d.node.emcyCode() != 0;
    o.emcy_code = d.node.emcyCode();
    o.missed_syncs = d.missed_syncs;
    o.rx_frames = d.node.rxFrames();
    o.rejected_samples = d.profile.rejected();
    o.stop_confirmed = latched_ && d.stop_confirmed;
    o.fault_text = d.node.faultText();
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

CommandResult CanopenWinchMaster::setCommand(const double* velocities_rad_s, int count,
                                             bool enable, double age_s)
{
  const double limit = config_.max_speed_rpm * 2.0 * cia::kPi / 60.0;
  const double accepted = limit * (1.0 + config_.command_speed_margin);
  CommandResult result = CommandResult::kAccepted;
  int bad = -1;
  if (count != static_cast<int>(drives_.size()))
  {
    result = CommandResult::kWrongCount;
  }
  for (int i = 0; i < count && result == CommandResult::kAccepted; ++i)
  {
    if (!std::isfinite(velocities_rad_s[i]))
    {
      result = CommandResult::kNonFinite;
      bad = i;
    }
    else if (std::abs(velocities_rad_s[i]) > accepted)
    {
      result = CommandResult::kBeyondLimit;
      bad = i;
    }
  }
  if (result == CommandResult::kAccepted)
  {
    if (!(age_s >= -config_.command_clock_tolerance_s))
    {
      result = CommandResult::kStampInFuture;
    }
    else if (age_s > commandTimeoutS())
    {
      result = CommandResult::kStale;
    }
  }
  FrameBatch out;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    switch (result)
    {
      case CommandResult::kAccepted:
        for (int i = 0; i < count; ++i)
        {
          command_rad_s_[i] = velocities_rad_s[i];
        }
        command_enable_ = enable;
        command_ns_ = nowNs();
        have_command_ = true;
        break;
      case CommandResult::kWrongCount:
        reject(result, "%d velocities for %zu drives", count, drives_.size());
        break;
      case CommandResult::kNonFinite:
      case CommandResult::kBeyondLimit:
        reject(result, "drive %u: %g rad/s (limit %.1f rad/s + %.0f %%)", drives_[bad].node.id(),
               velocities_rad_s[bad], limit, config_.command_speed_margin * 100.0);
        break;
      case CommandResult::kStampInFuture:
      case CommandResult::kStale:
        reject(result, "stamp %+.3f s from now (tolerance %.3f s, timeout %.3f s)", -age_s,
               config_.command_clock_tolerance_s, commandTimeoutS());
        break;
    }
    if (running_)
    {
      buildRpdos(nowNs(), out, false);  // a rejected command gives zero at once
    }
  }
  sendAll(out);
  return result;
}

ServiceResult CanopenWinchMaster::enable()
{
  std::lock_guard<std::mutex> lock(mutex_);
  if (latched_)
  {
    return {false, std::string("stopped (") + stop_reason_.data() + "): call recover first"};
  }
  for (const auto& d : drives_)
  {
    if (d.node.link() != DriveLink::kOperational)
    {
      const char* fault = d.node.faultText().data();
      return {false, "drive " + std::to_string(d.node.id()) + " is " + toString(d.node.link()) +
                         (fault[0] ? std::string(": ") + fault : "")};
    }
  }
  enable_requested_ = true;
  // Motion needs a command sent after the enable: one still fresh from before it does not
  // count (a controller's last command before a stop or a pause).
  commands_valid_from_ns_ = nowNs();
  return {true, "enabling: drives go to operation enabled"};
}

ServiceResult CanopenWinchMaster::disable()
{
  std::lock_guard<std::mutex> lock(mutex_);
  enable_requested_ = false;
  return {true, "disabled: drives go to ready to switch on"};
}

ServiceResult CanopenWinchMaster::recover()
{
  FrameBatch out;
  std::string message;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (bus_off_)
    {
      return {false, "the CAN controller is still bus-off; wait for its restart"};
    }
    if (bus_closed_since_ns_ != 0)
    {
      return {false, "the CAN bus connection is down: " + std::string(bus_text_.data())};
    }
    const int64_t now = nowNs();
    const int64_t presence = toNs(config_.heartbeat_timeout_s * lossScale());
    std::string absent;
    for (const auto& d : drives_)
    {
      // Present: a recent heartbeat, and heard at all since the stop (a drive that went
      // away within its last heartbeat period has a recent heartbeat but nothing newer).
      const int64_t heartbeat = d.node.lastHeartbeatNs();
      const bool heard_since_stop = !latched_ || d.node.lastRxNs() > latched_ns_;
      if (heartbeat == 0 || now - heartbeat > presence || !heard_since_stop)
      {
        char text[128];
        if (heartbeat == 0)
          std::snprintf(text, sizeof(text), "drive %u is absent (never heard)", d.node.id());
        else
          std::snprintf(text, sizeof(text), "drive %u is absent (last heartbeat %.0f ms ago%s)",
                        d.node.id(), (now - heartbeat) * 1e-6,
                        heard_since_stop ? "" : ", nothing heard since the stop");
        absent += (absent.empty() ? "" : "; ") + std::string(text);
      }
    }
    if (!absent.empty())
    {
      return {false, absent + ": recover once every drive is back on the bus"};
    }
    std::string rebooting, resetting;
    for (auto& d : drives_)
    {
      d.stop_step = StopStep::kNone;
      d.stop_confirmed = false;
      if (d.node.link() == DriveLink::kFailed)
      {
        restartBoot(d, now, out);
        d.profile.resetWhenFaulted();
        rebooting += " " + std::to_string(d.node.id());
      }
      else if (d.profile.faulted())
      {
        d.profile.requestFaultReset(now);
        resetting += " " + std::to_string(d.node.id());
      }
      d.node.clearFault();
      d.missed_syncs = 0;
    }
    const bool was_latched = latched_;
    latched_ = false;
    clearText(stop_reason_);
    clearText(bus_text_);
    bus_error_passive_ = false;
    commands_valid_from_ns_ = now;  // commands sent before the recover do not count
    message = was_latched ? "recovered" : "nothing to recover";
    if (!resetting.empty())
      message += "; fault reset of drives" + resetting;
    if (!rebooting.empty())
      message += "; restarting drives" + rebooting;
    message += "; enable, then send a new command to move";
  }
  sendAll(out);
  return {true, message};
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
