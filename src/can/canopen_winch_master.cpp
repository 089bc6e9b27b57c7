#include "cdpr_printer/can/canopen_winch_master.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "cdpr_printer/can/error_frame.h"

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

uint32_t ms(double s)
{
  return static_cast<uint32_t>(std::lround(s * 1000.0));
}
}  // namespace

const char* toString(DriveLink link)
{
  switch (link)
  {
    case DriveLink::kWaitingBootUp:
      return "waiting for boot-up";
    case DriveLink::kConfiguring:
      return "configuring";
    case DriveLink::kStarting:
      return "starting";
    case DriveLink::kOperational:
      return "operational";
    case DriveLink::kFailed:
      return "failed";
  }
  return "invalid";
}

const char* toString(CommandResult result)
{
  switch (result)
  {
    case CommandResult::kAccepted:
      return "accepted";
    case CommandResult::kWrongCount:
      return "wrong number of velocities";
    case CommandResult::kNonFinite:
      return "non-finite velocity";
    case CommandResult::kBeyondLimit:
      return "velocity beyond the motor limit";
    case CommandResult::kStampInFuture:
      return "stamp in the future";
    case CommandResult::kStale:
      return "older than the command timeout";
  }
  return "invalid";
}

const char* toString(SafetyState state)
{
  switch (state)
  {
    case SafetyState::kStarting:
      return "starting";
    case SafetyState::kReady:
      return "ready";
    case SafetyState::kEnabled:
      return "enabled";
    case SafetyState::kStopped:
      return "stopped";
  }
  return "invalid";
}

std::vector<SdoStep> makeConfigurationSteps(uint8_t n, const WinchDriverConfig& c)
{
  const uint32_t kInvalid = 0x80000000u;
  std::vector<SdoStep> s;
  auto w = [&](uint16_t index, uint8_t sub, uint32_t value, uint8_t size) {
    s.push_back({true, index, sub, value, size, 0});
  };
  auto r = [&](uint16_t index, uint8_t sub, uint32_t expected, uint32_t mask, uint8_t size) {
    s.push_back({false, index, sub, expected, size, mask});
  };
  r(0x1000, 0, 0x0192, 0xFFFF, 4);  // device type: profile 402
  w(0x1017, 0, ms(c.drive_heartbeat_period_s), 2);
  w(0x1016, 1,
    c.drive_master_timeout_s > 0.0
        ? (static_cast<uint32_t>(c.master_node_id) << 16) | ms(c.drive_master_timeout_s)
        : 0u,
    4);
  w(cia::kTargetVelocity, 0, 0, 4);
  w(cia::kModesOfOperation, 0, static_cast<uint8_t>(cia::kModeProfileVelocity), 1);
  // RPDO1: controlword + target velocity, applied on reception (type 255).
  w(0x1400, 1, kInvalid | (kCobRpdoBase[0] + n), 4);
  w(0x1400, 2, 255, 1);
  w(0x1600, 0, 0, 1);
  w(0x1600, 1, PdoEntry{cia::kControlword, 0, 16}.encode(), 4);
  w(0x1600, 2, PdoEntry{cia::kTargetVelocity, 0, 32}.encode(), 4);
  w(0x1600, 0, 2, 1);
  w(0x1400, 1, kCobRpdoBase[0] + n, 4);
  for (int i = 1; i < 4; ++i)
  {
    w(static_cast<uint16_t>(0x1400 + i), 1, kInvalid | (kCobRpdoBase[i] + n), 4);
  }
  // TPDO1: statusword + position actual; TPDO2: velocity actual; both on every SYNC.
  w(0x1800, 1, kInvalid | (kCobTpdoBase[0] + n), 4);
  w(0x1800, 2, 1, 1);
  w(0x1A00, 0, 0, 1);
  w(0x1A00, 1, PdoEntry{cia::kStatusword, 0, 16}.encode(), 4);
  w(0x1A00, 2, PdoEntry{cia::kPositionActual, 0, 32}.encode(), 4);
  w(0x1A00, 0, 2, 1);
  w(0x1800, 1, kCobTpdoBase[0] + n, 4);
  w(0x1801, 1, kInvalid | (kCobTpdoBase[1] + n), 4);
  w(0x1801, 2, 1, 1);
  w(0x1A01, 0, 0, 1);
  w(0x1A01, 1, PdoEntry{cia::kVelocityActual, 0, 32}.encode(), 4);
  w(0x1A01, 0, 1, 1);
  w(0x1801, 1, kCobTpdoBase[1] + n, 4);
  for (int i = 2; i < 4; ++i)
  {
    w(static_cast<uint16_t>(0x1800 + i), 1, kInvalid | (kCobTpdoBase[i] + n), 4);
  }
  r(cia::kModesOfOperationDisplay, 0, static_cast<uint8_t>(cia::kModeProfileVelocity), 0xFF, 1);
  return s;
}

CanopenWinchMaster::CanopenWinchMaster(const WinchDriverConfig& config, std::unique_ptr<CanBus> bus)
  : config_(config), bus_(std::move(bus)), jitter_(config.sync_period_s)
{
  validateWinchDriverConfig(config_);
  clock_epoch_ns_ = detail::monotonicNowNs();
  drives_.resize(config_.node_ids.size());
  for (std::size_t i = 0; i < drives_.size(); ++i)
  {
    drives_[i].node_id = config_.node_ids[i];
    drives_[i].steps = makeConfigurationSteps(config_.node_ids[i], config_);
  }
  enable_requested_ = config_.enable_on_start;
  fillState(latest_, nowNs());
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
  OutFrames out;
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
    Frame f;
    f.id = kCobRpdoBase[0] + d.node_id;
    f.dlc = 6;
    putLe(f.data, 0, cia::kCmdShutdown, 2);
    bus_->send(f);
  }
}

CanopenWinchMaster::Drive* CanopenWinchMaster::findDrive(uint8_t node_id)
{
  for (auto& d : drives_)
  {
    if (d.node_id == node_id)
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
    d.stop_step = 1;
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

void CanopenWinchMaster::setDriveFault(Drive& d, const char* format, ...)
{
  va_list args;
  va_start(args, format);
  vformatInto(d.fault_text, format, args);
  va_end(args);
}

void CanopenWinchMaster::restartBoot(Drive& d, int64_t now_ns, OutFrames& out)
{
  d.link = DriveLink::kWaitingBootUp;
  d.link_since_ns = now_ns;
  d.step = 0;
  d.sdo_pending = false;
  d.sdo_attempts = 0;
  d.heartbeat_seen = false;
  d.nmt = NmtState::kUnknown;
  d.have_position = false;
  d.missed_syncs = 0;
  out.push(makeNmt(NmtCommand::kResetCommunication, d.node_id));
}

void CanopenWinchMaster::sendNextSdo(Drive& d, int64_t now_ns, OutFrames& out)
{
  if (d.step >= d.steps.size())
  {
    d.sdo_pending = false;
    d.link = DriveLink::kStarting;
    d.link_since_ns = now_ns;
    out.push(makeNmt(NmtCommand::kStart, d.node_id));
    return;
  }
  const SdoStep& s = d.steps[d.step];
  out.push(s.write ? makeSdoDownload(d.node_id, s.index, s.subindex, s.value, s.size)
                   : makeSdoUpload(d.node_id, s.index, s.subindex));
  d.sdo_pending = true;
  d.sdo_sent_ns = now_ns;
  d.sdo_attempts++;
}

void CanopenWinchMaster::handleSdoReply(Drive& d, const Frame& frame, int64_t now_ns,
                                        OutFrames& out)
{
  SdoMessage m;
  if (!d.sdo_pending || d.link != DriveLink::kConfiguring || !parseSdo(frame, m))
  {
    return;  // late answer to a timed-out request, or not ours
  }
  const SdoStep& s = d.steps[d.step];
  if (m.index != s.index || m.subindex != s.subindex)
  {
    return;
  }
  if (m.type == SdoMessage::Type::kAbort)
  {
    setDriveFault(d, "SDO abort 0x%08X (%s) %s 0x%04X:%02X", m.value, sdoAbortText(m.value),
                  s.write ? "writing" : "reading", s.index, s.subindex);
    d.link = DriveLink::kFailed;
    d.sdo_pending = false;
    latch("drive %u configuration failed: %s", d.node_id, d.fault_text.data());
    return;
  }
  const bool ok_type = s.write ? m.type == SdoMessage::Type::kDownloadResponse
                               : m.type == SdoMessage::Type::kUploadResponse;
  if (!ok_type)
  {
    setDriveFault(d, "unexpected SDO answer (command 0x%02X) for 0x%04X:%02X", m.command, s.index,
                  s.subindex);
    d.link = DriveLink::kFailed;
    d.sdo_pending = false;
    latch("drive %u configuration failed: %s", d.node_id, d.fault_text.data());
    return;
  }
  if (!s.write && (m.value & s.mask) != (s.value & s.mask))
  {
    setDriveFault(d, "0x%04X:%02X reads 0x%X, expected 0x%X (mask 0x%X)", s.index, s.subindex,
                  m.value, s.value, s.mask);
    d.link = DriveLink::kFailed;
    d.sdo_pending = false;
    latch("drive %u configuration failed: %s", d.node_id, d.fault_text.data());
    return;
  }
  d.step++;
  d.sdo_attempts = 0;
  sendNextSdo(d, now_ns, out);
}

void CanopenWinchMaster::handleFrame(const Frame& frame, int64_t now_ns, OutFrames& out)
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
  const uint8_t node = frame.id & 0x7F;
  const uint32_t function = frame.id & 0x780;
  Drive* d = findDrive(node);
  if (d == nullptr)
  {
    return;
  }
  d->rx_frames++;
  d->last_rx_ns = now_ns;
  if (function == kCobHeartbeatBase)
  {
    uint8_t id;
    NmtState state;
    if (!parseHeartbeat(frame, id, state))
    {
      return;
    }
    d->last_heartbeat_ns = now_ns;
    d->heartbeat_seen = true;
    d->nmt = state;
    if (state == NmtState::kBootUp)
    {
      // Before operation a boot-up (re)starts the configuration: the drive may have sent
      // its power-on boot-up and then the one answering our reset communication.
      if (d->link == DriveLink::kWaitingBootUp || d->link == DriveLink::kConfiguring ||
          d->link == DriveLink::kStarting)
      {
        d->link = DriveLink::kConfiguring;
        d->link_since_ns = now_ns;
        d->step = 0;
        d->sdo_attempts = 0;
        clearText(d->fault_text);
        sendNextSdo(*d, now_ns, out);
      }
      else if (d->link != DriveLink::kFailed)
      {
        setDriveFault(*d, "unexpected boot-up (the drive restarted)");
        d->link = DriveLink::kFailed;
        latch("drive %u restarted (boot-up while %s)", node, "in use");
      }
      return;
    }
    if (d->link == DriveLink::kStarting && state == NmtState::kOperational)
    {
      d->link = DriveLink::kOperational;
    }
    else if (d->link == DriveLink::kOperational && state != NmtState::kOperational)
    {
      setDriveFault(*d, "left NMT operational (heartbeat: %s)", toString(state));
      d->link = DriveLink::kFailed;
      latch("drive %u left NMT operational (%s)", node, toString(state));
    }
    return;
  }
  if (function == kCobSdoTxBase)
  {
    handleSdoReply(*d, frame, now_ns, out);
    return;
  }
  if (function == kCobEmcyBase)
  {
    Emcy e;
    if (!parseEmcy(frame, e))
    {
      return;
    }
    d->emcy_code = e.error_code;
    if (e.error_code != 0)
    {
      setDriveFault(*d, "EMCY 0x%04X (%s), error register 0x%02X", e.error_code,
                    emcyText(e.error_code), e.error_register);
      latch("drive %u EMCY 0x%04X (%s)", node, e.error_code, emcyText(e.error_code));
    }
    return;
  }
  const bool tpdo1 = frame.id == kCobTpdoBase[0] + node;
  const bool tpdo2 = frame.id == kCobTpdoBase[1] + node;
  if (!tpdo1 && !tpdo2)
  {
    return;
  }
  if (d->link == DriveLink::kStarting)
  {
    d->link = DriveLink::kOperational;  // PDOs only flow in NMT operational
  }
  if (tpdo1)
  {
    if (frame.dlc != 6)
    {
      d->rejected++;
      return;
    }
    const uint16_t sw = static_cast<uint16_t>(getLe(frame.data, 0, 2));
    const cia::State state = cia::decodeStatusword(sw);
    const int32_t count = static_cast<int32_t>(getLe(frame.data, 2, 4));
    if (state == cia::State::kUnknown)
    {
      d->rejected++;
      return;
    }
    if (d->have_position)
    {
      // Wrap-safe increment, and a plausibility bound: a corrupted frame must not make
      // the winch angle jump (max speed over the elapsed time, 50 % margin + 64 counts).
      const int32_t delta =
          static_cast<int32_t>(static_cast<uint32_t>(count) - static_cast<uint32_t>(d->last_count));
      const double dt = (now_ns - d->last_count_ns) * 1e-9;
      const double max_delta =
          config_.max_speed_rpm / 60.0 * config_.encoder_counts_per_turn * dt * 1.5 + 64.0;
      if (std::abs(static_cast<double>(delta)) > max_delta)
      {
        d->rejected++;
        return;
      }
      d->total_counts += delta;
    }
    else
    {
      d->total_counts = count;
      d->have_position = true;
    }
    d->last_count = count;
    d->last_count_ns = now_ns;
    d->statusword = sw;
    d->state = state;
    const bool faulted = state == cia::State::kFault || state == cia::State::kFaultReactionActive;
    if (d->reset_phase > 0 && !faulted && d->reset_phase >= 3)
    {
      d->reset_phase = 0;
    }
    if (!faulted)
    {
      d->reset_on_start = false;
    }
    else if (d->reset_phase == 0 && d->reset_on_start)
    {
      // A drive restarted by recover() that faulted itself meanwhile (e.g. it lost the
      // master's heartbeat while silent): the recover covers its fault reset too.
      d->reset_on_start = false;
      d->reset_phase = 1;
      d->reset_deadline_ns = now_ns + toNs(1.0);
    }
    if (faulted && d->reset_phase == 0)
    {
      if (d->fault_text[0] == '\0')
      {
        setDriveFault(*d, "CiA 402 %s", cia::toString(state));
      }
      latch("drive %u in CiA 402 fault (%s)", node, d->fault_text.data());
    }
    if (cycle_open_)
    {
      d->got_tpdo1 = true;
      last_reply_ns_ = now_ns;
    }
  }
  else
  {
    if (frame.dlc != 4)
    {
      d->rejected++;
      return;
    }
    const double v = cia::centiRpmToRadPerSec(static_cast<int32_t>(getLe(frame.data, 0, 4)));
    if (std::abs(v) > 1.5 * config_.max_speed_rpm * 2.0 * cia::kPi / 60.0)
    {
      d->rejected++;
      return;
    }
    d->velocity_rad_s = v;
    if (cycle_open_)
    {
      d->got_tpdo2 = true;
      last_reply_ns_ = now_ns;
    }
  }
}

void CanopenWinchMaster::runTimers(int64_t now_ns, OutFrames& out)
{
  for (auto& d : drives_)
  {
    switch (d.link)
    {
      case DriveLink::kWaitingBootUp:
        if (now_ns - d.link_since_ns > toNs(config_.boot_timeout_s))
        {
          restartBoot(d, now_ns, out);  // ask again: the drive may still be powering up
          setDriveFault(d, "no boot-up within %.2f s of NMT reset communication (retrying)",
                        config_.boot_timeout_s);
        }
        break;
      case DriveLink::kConfiguring:
        if (d.sdo_pending && now_ns - d.sdo_sent_ns > toNs(config_.sdo_timeout_s))
        {
          const SdoStep& s = d.steps[d.step];
          if (d.sdo_attempts <= config_.sdo_retries)
          {
            out.push(makeSdoAbort(d.node_id, s.index, s.subindex, kAbortTimeout, false));
            sendNextSdo(d, now_ns, out);
          }
          else
          {
            out.push(makeSdoAbort(d.node_id, s.index, s.subindex, kAbortTimeout, false));
            setDriveFault(d, "SDO timeout (%d attempts of %.0f ms) %s 0x%04X:%02X", d.sdo_attempts,
                          config_.sdo_timeout_s * 1e3, s.write ? "writing" : "reading", s.index,
                          s.subindex);
            d.sdo_pending = false;
            d.link = DriveLink::kFailed;
            latch("drive %u configuration failed: %s", d.node_id, d.fault_text.data());
          }
        }
        break;
      case DriveLink::kStarting:
        if (now_ns - d.link_since_ns > toNs(config_.boot_timeout_s))
        {
          setDriveFault(d, "not operational %.2f s after NMT start", config_.boot_timeout_s);
          d.link = DriveLink::kFailed;
          latch("drive %u did not start", d.node_id);
        }
        break;
      case DriveLink::kOperational:
      case DriveLink::kFailed:
        break;
    }
    if (d.link != DriveLink::kWaitingBootUp && d.link != DriveLink::kFailed && d.heartbeat_seen &&
        now_ns - d.last_heartbeat_ns > toNs(config_.heartbeat_timeout_s * lossScale()))
    {
      setDriveFault(d, "heartbeat lost (none for %.0f ms)", (now_ns - d.last_heartbeat_ns) * 1e-6);
      d.link = DriveLink::kFailed;
      latch("drive %u heartbeat lost", d.node_id);
    }
    if (d.reset_phase > 0 && now_ns > d.reset_deadline_ns)
    {
      d.reset_phase = 0;
      if (d.state == cia::State::kFault || d.state == cia::State::kFaultReactionActive)
      {
        setDriveFault(d, "fault reset failed: still in CiA 402 fault");
        latch("drive %u fault reset failed", d.node_id);
      }
    }
  }
  superviseStop(now_ns);
}

bool CanopenWinchMaster::standstill(const Drive& d) const
{
  // Only a statusword received after the stop began counts.
  if (!d.have_position || d.last_count_ns < latched_ns_)
  {
    return false;
  }
  switch (d.state)
  {
    case cia::State::kOperationEnabled:
    case cia::State::kQuickStopActive:
    case cia::State::kFaultReactionActive:
      return (d.statusword & cia::kSwSpeedZero) != 0;
    case cia::State::kUnknown:
      return false;
    default:
      return true;  // power stage off: no torque, nothing to stop
  }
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
    d.stop_confirmed = standstill(d);
    if (d.stop_confirmed)
    {
      d.stop_step_ns = now_ns;  // the escalation clock counts unconfirmed time only
    }
    else if (d.stop_step < 3 && now_ns - d.stop_step_ns > timeout)
    {
      d.stop_step++;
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
    if (d.stop_confirmed || d.link == DriveLink::kWaitingBootUp)
    {
      continue;  // stopped, or restarted and not yet configured (PDOs off)
    }
    const bool silent = now_ns - d.last_rx_ns > timeout;
    const bool exhausted = d.stop_step >= 3 && now_ns - d.stop_step_ns > timeout;
    if (silent || exhausted)
    {
      return false;
    }
  }
  return true;
}

uint16_t CanopenWinchMaster::stopControlword(const Drive& d) const
{
  const bool powered = d.state == cia::State::kOperationEnabled ||
                       d.state == cia::State::kQuickStopActive;
  if (d.stop_step >= 3)
  {
    return cia::kCmdDisableVoltage;
  }
  if (d.stop_step == 2 && powered)
  {
    return cia::kCmdQuickStop;
  }
  // Halt: stop, but stay powered, so that the winch holds the load at zero speed.
  if (d.state == cia::State::kOperationEnabled)
  {
    return static_cast<uint16_t>(cia::kCmdEnableOperation | cia::kCwHalt);
  }
  return cia::nextControlword(d.state, false, false);
}

void CanopenWinchMaster::buildRpdos(int64_t now_ns, OutFrames& out, bool from_sync)
{
  bool all_enabled = true;
  for (const auto& d : drives_)
  {
    all_enabled = all_enabled && d.link == DriveLink::kOperational &&
                  d.state == cia::State::kOperationEnabled;
  }
  const bool command_valid = have_command_ && command_ns_ >= recovered_ns_ &&
                             now_ns - command_ns_ <= toNs(commandTimeoutS());
  const double limit = config_.max_speed_rpm * 2.0 * cia::kPi / 60.0;
  for (std::size_t i = 0; i < drives_.size(); ++i)
  {
    Drive& d = drives_[i];
    // Stopped: every drive that may hear its RPDO gets the stop, the lost one included.
    const bool addressed =
        latched_ ? d.link != DriveLink::kWaitingBootUp : d.link == DriveLink::kOperational;
    if (!addressed)
    {
      d.commanded_rad_s = 0.0;
      continue;
    }
    uint16_t cw;
    double target = 0.0;
    if (latched_)
    {
      cw = stopControlword(d);
    }
    else
    {
      if (d.reset_phase == 1)
      {
        cw = cia::kCmdDisableVoltage;  // low level first: the reset acts on the rising edge
        if (from_sync)
          d.reset_phase = 2;
      }
      else if (d.reset_phase == 2)
      {
        cw = cia::kCmdFaultReset;
        if (from_sync)
          d.reset_phase = 3;
      }
      else
      {
        cw = cia::nextControlword(d.state, enable_requested_, false);
      }
      if (enable_requested_ && all_enabled && command_valid && command_enable_)
      {
        // setCommand rejected anything beyond the margin: this only trims the margin.
        target = std::clamp(command_rad_s_[i], -limit, limit);
      }
    }
    const int32_t centi_rpm = cia::radPerSecToCentiRpm(target);
    d.commanded_rad_s = cia::centiRpmToRadPerSec(centi_rpm);
    Frame f;
    f.id = kCobRpdoBase[0] + d.node_id;
    f.dlc = 6;
    putLe(f.data, 0, cw, 2);
    putLe(f.data, 2, static_cast<uint32_t>(centi_rpm), 4);
    out.push(f);
  }
}

void CanopenWinchMaster::sendAll(const OutFrames& out)
{
  for (int i = 0; i < out.count; ++i)
  {
    bus_->send(out.frames[i]);
  }
}

int64_t CanopenWinchMaster::nowNs() const
{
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
  const int64_t hb_period = toNs(config_.master_heartbeat_period_s);
  int64_t deadline = nowNs() + period;
  int64_t next_heartbeat = deadline;
  int64_t previous = 0;
  const Frame sync = makeSync();
  while (running_)
  {
    sleepUntilNs(wallNs(deadline));
    const int64_t wake = nowNs();
    bus_->send(sync);
    const int64_t real = detail::realtimeNowNs();
    OutFrames out;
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
      if (previous != 0)
      {
        jitter_.add((wake - previous) * 1e-9, (wake - deadline) * 1e-9);
      }
      buildRpdos(wake, out, true);
      master_heartbeat_ = hb_period > 0 && heartbeatAllowed(wake);
      if (hb_period > 0 && wake >= next_heartbeat)
      {
        if (master_heartbeat_)
        {
          out.push(makeHeartbeat(config_.master_node_id, NmtState::kOperational));
        }
        next_heartbeat += hb_period;
        if (next_heartbeat <= wake)
        {
          next_heartbeat = wake + hb_period;
        }
      }
    }
    sendAll(out);
    if (publish_late)
    {
      publish(publish_sync_);
    }
    previous = wake;
    deadline += period;
    const int64_t now = nowNs();
    if (deadline <= now)
    {
      // More than a period late (the process was stopped?): skip, keep the phase.
      deadline += ((now - deadline) / period + 1) * period;
    }
  }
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
    if (d.link != DriveLink::kOperational)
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
    if (d.link != DriveLink::kOperational)
    {
      continue;
    }
    if (d.got_tpdo1 && d.got_tpdo2)
    {
      d.missed_syncs = 0;
    }
    else if (++d.missed_syncs > static_cast<uint32_t>(config_.max_missed_syncs * lossScale()))
    {
      setDriveFault(d, "no TPDO answer to %u consecutive SYNCs", d.missed_syncs);
      d.link = DriveLink::kFailed;
      latch("drive %u stopped answering SYNC", d.node_id);
    }
  }
  fillState(out, now_ns);
  out.complete = all_in && all_operational;
  latest_ = out;
  return true;
}

void CanopenWinchMaster::fillState(CycleState& s, int64_t now_ns) const
{
  s.sync_sequence = sync_sequence_;
  s.sync_stamp_ns = sync_real_ns_;
  s.reply_delay_s = (last_reply_ns_ - sync_mono_ns_) * 1e-9;
  bool all_operational = true;
  bool all_enabled = true;
  for (const auto& d : drives_)
  {
    all_operational = all_operational && d.link == DriveLink::kOperational;
    all_enabled = all_enabled && d.link == DriveLink::kOperational &&
                  d.state == cia::State::kOperationEnabled;
  }
  s.safety = latched_ ? SafetyState::kStopped
                      : (all_enabled && enable_requested_
                             ? SafetyState::kEnabled
                             : (all_operational ? SafetyState::kReady : SafetyState::kStarting));
  s.enable_requested = enable_requested_;
  s.command_timeout = !(have_command_ && command_ns_ >= recovered_ns_ &&
                        now_ns - command_ns_ <= toNs(commandTimeoutS()));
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
    o.node_id = d.node_id;
    o.link = d.link;
    o.nmt = d.nmt;
    o.state = d.state;
    o.statusword = d.statusword;
    o.encoder_count = d.last_count;
    o.motor_angle_rad = static_cast<double>(d.total_counts) * rad_per_count;
    o.velocity_rad_s = d.velocity_rad_s;
    o.commanded_rad_s = d.commanded_rad_s;
    o.fresh = d.got_tpdo1 && d.got_tpdo2;
    o.fault = d.link == DriveLink::kFailed || d.state == cia::State::kFault ||
              d.state == cia::State::kFaultReactionActive || d.emcy_code != 0;
    o.emcy_code = d.emcy_code;
    o.missed_syncs = d.missed_syncs;
    o.rx_frames = d.rx_frames;
    o.rejected_samples = d.rejected;
    o.stop_confirmed = latched_ && d.stop_confirmed;
    o.fault_text = d.fault_text;
  }
}

void CanopenWinchMaster::receiveLoop()
{
  int64_t last_reopen_try = 0;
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
    Frame frame;
    const BusResult r = bus_->receive(frame, timeout);
    const int64_t now = nowNs();
    OutFrames out;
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
        if (now - last_reopen_try > 200000000)
        {
          reopen = true;
          last_reopen_try = now;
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
    if (r.status == BusStatus::kClosed || r.status == BusStatus::kError)
    {
      // Do not spin on a dead socket, but keep the timers and the cycles on time.
      struct timespec ts
      {
        0, 1000000
      };
      nanosleep(&ts, nullptr);
    }
  }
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
  OutFrames out;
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
        reject(result, "drive %u: %g rad/s (limit %.1f rad/s + %.0f %%)", drives_[bad].node_id,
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
    if (d.link != DriveLink::kOperational)
    {
      return {false, "drive " + std::to_string(d.node_id) + " is " + toString(d.link) +
                         (d.fault_text[0] ? std::string(": ") + d.fault_text.data() : "")};
    }
  }
  enable_requested_ = true;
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
  OutFrames out;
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
      const bool heard_since_stop = !latched_ || d.last_rx_ns > latched_ns_;
      if (d.last_heartbeat_ns == 0 || now - d.last_heartbeat_ns > presence || !heard_since_stop)
      {
        char text[128];
        if (d.last_heartbeat_ns == 0)
          std::snprintf(text, sizeof(text), "drive %u is absent (never heard)", d.node_id);
        else
          std::snprintf(text, sizeof(text),
                        "drive %u is absent (last heartbeat %.0f ms ago%s)", d.node_id,
                        (now - d.last_heartbeat_ns) * 1e-6,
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
      d.stop_step = 0;
      d.stop_confirmed = false;
      if (d.link == DriveLink::kFailed)
      {
        restartBoot(d, now, out);
        d.reset_on_start = true;
        rebooting += " " + std::to_string(d.node_id);
      }
      else if (d.state == cia::State::kFault || d.state == cia::State::kFaultReactionActive)
      {
        d.reset_phase = 1;
        d.reset_deadline_ns = now + toNs(1.0);
        resetting += " " + std::to_string(d.node_id);
      }
      clearText(d.fault_text);
      d.emcy_code = 0;
      d.missed_syncs = 0;
    }
    const bool was_latched = latched_;
    latched_ = false;
    clearText(stop_reason_);
    clearText(bus_text_);
    bus_error_passive_ = false;
    recovered_ns_ = now;  // commands sent before the recover do not count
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
