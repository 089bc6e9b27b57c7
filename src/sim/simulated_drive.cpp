#include "cdpr_printer/sim/simulated_drive.h"

#include <algorithm>
#include <cmath>

#include "cdpr_printer/core/config.h"

namespace cdpr_printer
{
namespace sim
{
using namespace can::canopen;
namespace cia = can::cia402;

namespace
{
constexpr double kTwoPi = 2.0 * cia::kPi;
constexpr double kRpmToRadS = kTwoPi / 60.0;
// Below this speed the fault reaction counts as finished (0.5 rpm).
constexpr double kStoppedRadS = 0.5 * kRpmToRadS;

}  // namespace

DriveModelParams driveModelFromGeometry(const core::Geometry& geometry)
{
  DriveModelParams p;
  p.max_speed_rpm = geometry.motor.max_speed_rpm;
  p.encoder_counts_per_turn = geometry.winch.encoder_counts_per_motor_turn;
  return p;
}

SimulatedDrive::SimulatedDrive(uint8_t node_id, const DriveModelParams& params)
  : node_id_(node_id), params_(params)
{
  resetCommunication();
  resetApplication();
}

void SimulatedDrive::resetCommunication()
{
  heartbeat_ms_ = params_.default_heartbeat_ms;
  consumer_heartbeat_ = 0;
  consumer_last_s_ = -1.0;
  for (int i = 0; i < 4; ++i)
  {
    rpdo_[i] = Pdo();
    tpdo_[i] = Pdo();
    rpdo_[i].cob_id = 0x80000000u | (kCobRpdoBase[i] + node_id_);
    tpdo_[i].cob_id = 0x80000000u | (kCobTpdoBase[i] + node_id_);
    rpdo_[i].transmission_type = 255;
    tpdo_[i].transmission_type = 1;
  }
  // Factory mapping (CiA 402 style): RPDO1 = controlword, TPDO1 = statusword. The master
  // has to configure the mapping it wants.
  rpdo_[0].cob_id = kCobRpdoBase[0] + node_id_;
  rpdo_[0].count = 1;
  rpdo_[0].mapping[0] = PdoEntry{cia::kControlword, 0, 16}.encode();
  tpdo_[0].cob_id = kCobTpdoBase[0] + node_id_;
  tpdo_[0].count = 1;
  tpdo_[0].mapping[0] = PdoEntry{cia::kStatusword, 0, 16}.encode();
}

void SimulatedDrive::resetApplication()
{
  controlword_ = 0;
  target_velocity_ = 0;
  mode_ = 0;
  error_code_ = 0;
  error_register_ = 0;
  machine_.reset();
}

void SimulatedDrive::powerOn(double now_s, const FrameSink& sink)
{
  time_s_ = now_s;
  powered_ = true;
  resetCommunication();
  resetApplication();
  machine_.powerOn();
  nmt_ = NmtState::kPreOperational;
  emit(makeBootUp(node_id_), sink);
  next_heartbeat_s_ = now_s + heartbeat_ms_ * 1e-3;
}

void SimulatedDrive::emit(const Frame& frame, const FrameSink& sink)
{
  if (mute() || !powered_)
  {
    return;
  }
  sink(frame);
}

double SimulatedDrive::loopTargetRadS() const
{
  if (machine_.state() != cia::State::kOperationEnabled || mode_ != cia::kModeProfileVelocity ||
      (controlword_ & cia::kCwHalt))
  {
    return 0.0;
  }
  const double limit = params_.max_speed_rpm * kRpmToRadS;
  return std::clamp(cia::centiRpmToRadPerSec(target_velocity_), -limit, limit);
}

int32_t SimulatedDrive::encoderCount() const
{
  const double counts = std::floor(angle_rad_ / kTwoPi * params_.encoder_counts_per_turn);
  // INTEGER32 wraps like a hardware counter.
  return static_cast<int32_t>(static_cast<uint32_t>(static_cast<int64_t>(counts)));
}

int32_t SimulatedDrive::velocityActualCentiRpm() const
{
  return cia::radPerSecToCentiRpm(omega_rad_s_);
}

uint16_t SimulatedDrive::statusword() const
{
  const cia::State s = machine_.state();
  uint16_t sw = cia::statusBits(s) | cia::kSwRemote;
  if (machine_.powerStageOn() || s == cia::State::kSwitchedOn || s == cia::State::kReadyToSwitchOn)
  {
    sw |= cia::kSwVoltageEnabled;
  }
  const double target = loopTargetRadS();
  if (std::abs(omega_rad_s_ - target) < 0.01 * params_.max_speed_rpm * kRpmToRadS)
  {
    sw |= cia::kSwTargetReached;
  }
  if (std::abs(omega_rad_s_) < kStoppedRadS)
  {
    sw |= cia::kSwSpeedZero;
  }
  if (speed_limited_)
  {
    sw |= cia::kSwInternalLimit;
  }
  return sw;
}

void SimulatedDrive::advanceTo(double now_s, const FrameSink& sink)
{
  if (!powered_ || !(now_s > time_s_))
  {
    return;
  }
  const double dt = now_s - time_s_;
  time_s_ = now_s;

  // Motor: exact solution of the first-order loop for a target constant over dt.
  const cia::State s = machine_.state();
  const bool stopping = s == cia::State::kQuickStopActive ||
                        s == cia::State::kFaultReactionActive ||
                        (s == cia::State::kOperationEnabled && (controlword_ & cia::kCwHalt));
  const double tau = stopping ? params_.stop_time_constant_s : params_.velocity_time_constant_s;
  const double target = loopTargetRadS();
  const double limit = params_.max_speed_rpm * kRpmToRadS;
  speed_limited_ = s == cia::State::kOperationEnabled &&
                   std::abs(cia::centiRpmToRadPerSec(target_velocity_)) > limit;
  const double decay = std::exp(-dt / tau);
  angle_rad_ += target * dt + (omega_rad_s_ - target) * tau * (1.0 - decay);
  omega_rad_s_ = target + (omega_rad_s_ - target) * decay;
  if (s == cia::State::kFaultReactionActive && std::abs(omega_rad_s_) < kStoppedRadS)
  {
    machine_.faultReactionDone();
  }

  // Injected fault durations.
  if (fault_ != InjectedFault::kNone && fault_ != InjectedFault::kDriveFault &&
      fault_until_s_ > 0.0 && now_s >= fault_until_s_)
  {
    clearInjectedFault();
  }

  // Heartbeat producer.
  if (heartbeat_ms_ > 0 && nmt_ != NmtState::kBootUp)
  {
    const double period = heartbeat_ms_ * 1e-3;
    if (now_s >= next_heartbeat_s_)
    {
      if (fault_ != InjectedFault::kHeartbeatLoss)
      {
        emit(makeHeartbeat(node_id_, nmt_), sink);
      }
      next_heartbeat_s_ += period;
      if (next_heartbeat_s_ <= now_s)
      {
        next_heartbeat_s_ = now_s + period;
      }
    }
  }

  // Heartbeat consumer (0x1016:01): monitoring starts with the first heartbeat received.
  const uint16_t consumer_ms = consumer_heartbeat_ & 0xFFFF;
  if (consumer_ms > 0 && consumer_last_s_ >= 0.0 && now_s - consumer_last_s_ > consumer_ms * 1e-3)
  {
    consumer_last_s_ = -1.0;  // re-armed by the next heartbeat
    raiseFault(0x8130, 0x11, sink);
  }
}

void SimulatedDrive::raiseFault(uint16_t error_code, uint8_t error_register, const FrameSink& sink)
{
  error_code_ = error_code;
  error_register_ = error_register;
  const cia::State s = machine_.state();
  if (s != cia::State::kFault && s != cia::State::kFaultReactionActive)
  {
    machine_.fault();
    if (std::abs(omega_rad_s_) < kStoppedRadS)
    {
      machine_.faultReactionDone();
    }
  }
  emit(makeEmcy(node_id_, error_code, error_register), sink);
}

void SimulatedDrive::injectFault(InjectedFault fault, double duration_s, double now_s,
                                 const FrameSink& sink)
{
  advanceTo(now_s, sink);
  switch (fault)
  {
    case InjectedFault::kNone:
      clearInjectedFault();
      return;
    case InjectedFault::kDriveFault:
      raiseFault(0x2310, 0x03, sink);  // current + generic bits of the error register
      return;
    case InjectedFault::kSilence:
    case InjectedFault::kHeartbeatLoss:
    case InjectedFault::kTransmitLoss:
      fault_ = fault;
      fault_until_s_ = duration_s > 0.0 ? now_s + duration_s : 0.0;
      return;
  }
}

void SimulatedDrive::clearInjectedFault()
{
  fault_ = InjectedFault::kNone;
  fault_until_s_ = 0.0;
}

void SimulatedDrive::applyControlword(uint16_t controlword)
{
  const cia::State before = machine_.state();
  controlword_ = controlword;
  machine_.applyControlword(controlword);
  if (before == cia::State::kFault && machine_.state() == cia::State::kSwitchOnDisabled)
  {
    error_code_ = 0;
    error_register_ = 0;
    reset_emcy_pending_ = true;
  }
}

void SimulatedDrive::handleFrame(const Frame& frame, double now_s, const FrameSink& sink)
{
  advanceTo(now_s, sink);
  if (!powered_ || silenced() || frame.error || frame.rtr || frame.extended)
  {
    return;
  }
  NmtMessage nmt;
  if (parseNmt(frame, nmt))
  {
    if (nmt.node_id != 0 && nmt.node_id != node_id_)
    {
      return;
    }
    switch (nmt.command)
    {
      case NmtCommand::kStart:
        nmt_ = NmtState::kOperational;
        break;
      case NmtCommand::kStop:
        nmt_ = NmtState::kStopped;
        break;
      case NmtCommand::kEnterPreOperational:
        nmt_ = NmtState::kPreOperational;
        break;
      case NmtCommand::kResetNode:
        resetApplication();
        machine_.powerOn();
        [[fallthrough]];
      case NmtCommand::kResetCommunication:
        resetCommunication();
        nmt_ = NmtState::kPreOperational;
        emit(makeBootUp(node_id_), sink);
        next_heartbeat_s_ = now_s + heartbeat_ms_ * 1e-3;
        break;
    }
    return;
  }
  if (frame.id == kCobSync)
  {
    if (nmt_ == NmtState::kOperational)
    {
      handleSync(sink);
    }
    return;
  }
  if (frame.id == kCobSdoRxBase + node_id_)
  {
    if (nmt_ == NmtState::kPreOperational || nmt_ == NmtState::kOperational)
    {
      SdoMessage request;
      if (parseSdo(frame, request))
      {
        handleSdo(request, now_s, sink);
      }
    }
    return;
  }
  uint8_t producer = 0;
  NmtState producer_state;
  if (parseHeartbeat(frame, producer, producer_state))
  {
    if ((consumer_heartbeat_ & 0xFFFF) != 0 && producer == ((consumer_heartbeat_ >> 16) & 0x7F))
    {
      consumer_last_s_ = now_s;
    }
    return;
  }
  if (nmt_ != NmtState::kOperational)
  {
    return;
  }
  for (auto& pdo : rpdo_)
  {
    if (pdo.valid() && frame.id == (pdo.cob_id & 0x7FF))
    {
      if (pdo.transmission_type <= 240)
      {
        pdo.rx_pending = true;  // synchronous: actuated at the next SYNC
        pdo.rx_frame = frame;
      }
      else
      {
        applyRpdo(pdo, frame, now_s, sink);
      }
      return;
    }
  }
}

void SimulatedDrive::applyRpdo(const Pdo& pdo, const Frame& frame, double now_s,
                               const FrameSink& sink)
{
  int bytes = 0;
  for (int i = 0; i < pdo.count; ++i)
  {
    bytes += PdoEntry::decode(pdo.mapping[i]).bits / 8;
  }
  if (frame.dlc < bytes)
  {
    // CiA 301: a too short RPDO is not processed, and the device signals it.
    emit(makeEmcy(node_id_, 0x8210, 0x11), sink);
    return;
  }
  int offset = 0;
  for (int i = 0; i < pdo.count; ++i)
  {
    const PdoEntry e = PdoEntry::decode(pdo.mapping[i]);
    const int n = e.bits / 8;
    writeObject(e.index, e.subindex, getLe(frame.data, offset, n), static_cast<uint8_t>(n), now_s,
                sink);
    offset += n;
  }
}

void SimulatedDrive::handleSync(const FrameSink& sink)
{
  for (auto& pdo : rpdo_)
  {
    if (pdo.valid() && pdo.rx_pending)
    {
      pdo.rx_pending = false;
      applyRpdo(pdo, pdo.rx_frame, time_s_, sink);
    }
  }
  for (auto& pdo : tpdo_)
  {
    if (!pdo.valid() || pdo.transmission_type == 0 || pdo.transmission_type > 240)
    {
      continue;
    }
    if (++pdo.sync_count < pdo.transmission_type)
    {
      continue;
    }
    pdo.sync_count = 0;
    Frame f;
    f.id = pdo.cob_id & 0x7FF;
    int offset = 0;
    for (int i = 0; i < pdo.count; ++i)
    {
      const PdoEntry e = PdoEntry::decode(pdo.mapping[i]);
      uint32_t value = 0;
      uint8_t size = 0;
      readObject(e.index, e.subindex, value, size);
      putLe(f.data, offset, value, e.bits / 8);
      offset += e.bits / 8;
    }
    f.dlc = static_cast<uint8_t>(offset);
    emit(f, sink);
  }
}

void SimulatedDrive::handleSdo(const SdoMessage& request, double now_s, const FrameSink& sink)
{
  switch (request.type)
  {
    case SdoMessage::Type::kUploadRequest:
    {
      uint32_t value = 0;
      uint8_t size = 0;
      const uint32_t abort = readObject(request.index, request.subindex, value, size);
      emit(abort ? makeSdoAbort(node_id_, request.index, request.subindex, abort)
                 : makeSdoUploadResponse(node_id_, request.index, request.subindex, value, size),
           sink);
      return;
    }
    case SdoMessage::Type::kDownloadRequest:
    {
      const uint32_t abort =
          writeObject(request.index, request.subindex, request.value, request.size, now_s, sink);
      emit(abort ? makeSdoAbort(node_id_, request.index, request.subindex, abort)
                 : makeSdoDownloadResponse(node_id_, request.index, request.subindex),
           sink);
      return;
    }
    case SdoMessage::Type::kAbort:
      return;  // the client gave up; nothing to answer
    default:
      // Segmented/block transfers: every object here fits an expedited transfer.
      emit(makeSdoAbort(node_id_, request.index, request.subindex, kAbortCommandSpecifier), sink);
      return;
  }
}

}  // namespace sim
}  // namespace cdpr_printer
