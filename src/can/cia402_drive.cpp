#include "cdpr_printer/can/cia402_drive.h"

#include <cmath>
#include <cstdlib>

#include "cdpr_printer/can/canopen.h"

namespace cdpr_printer
{
namespace can
{
namespace cia = cia402;
using canopen::getLe;

namespace
{
constexpr int64_t kFaultResetTimeoutNs = 1000000000;
}

Cia402Drive::Cia402Drive(double max_speed_rpm, int encoder_counts_per_turn)
  : max_speed_rpm_(max_speed_rpm), counts_per_turn_(encoder_counts_per_turn)
{
}

Cia402Drive::Sample Cia402Drive::onStatusPosition(const Frame& frame, int64_t now_ns)
{
  if (frame.dlc != 6)
  {
    rejected_++;
    return Sample::kRejected;
  }
  const uint16_t sw = static_cast<uint16_t>(getLe(frame.data, 0, 2));
  const cia::State state = cia::decodeStatusword(sw);
  const int32_t count = static_cast<int32_t>(getLe(frame.data, 2, 4));
  if (state == cia::State::kUnknown)
  {
    rejected_++;
    return Sample::kRejected;
  }
  if (have_position_)
  {
    // Wrap-safe increment, and a plausibility bound: a corrupted frame must not make the
    // winch angle jump (max speed over the elapsed time, 50 % margin + 64 counts).
    const int32_t delta =
        static_cast<int32_t>(static_cast<uint32_t>(count) - static_cast<uint32_t>(last_count_));
    const double dt = (now_ns - last_count_ns_) * 1e-9;
    const double max_delta = max_speed_rpm_ / 60.0 * counts_per_turn_ * dt * 1.5 + 64.0;
    if (std::abs(static_cast<double>(delta)) > max_delta)
    {
      rejected_++;
      return Sample::kRejected;
    }
    total_counts_ += delta;
  }
  else
  {
    total_counts_ = count;
    have_position_ = true;
  }
  last_count_ = count;
  last_count_ns_ = now_ns;
  statusword_ = sw;
  state_ = state;
  if (reset_phase_ >= 3 && !faulted())
  {
    reset_phase_ = 0;
  }
  if (!faulted())
  {
    reset_on_start_ = false;
  }
  else if (reset_phase_ == 0 && reset_on_start_)
  {
    // A drive restarted by recover() that faulted itself meanwhile (e.g. it lost the
    // master's heartbeat while silent): the recover covers its fault reset too.
    reset_on_start_ = false;
    requestFaultReset(now_ns);
  }
  return faulted() && reset_phase_ == 0 ? Sample::kFault : Sample::kAccepted;
}

Cia402Drive::Sample Cia402Drive::onVelocity(const Frame& frame)
{
  if (frame.dlc != 4)
  {
    rejected_++;
    return Sample::kRejected;
  }
  const double v = cia::centiRpmToRadPerSec(static_cast<int32_t>(getLe(frame.data, 0, 4)));
  if (std::abs(v) > 1.5 * max_speed_rpm_ * 2.0 * cia::kPi / 60.0)
  {
    rejected_++;
    return Sample::kRejected;
  }
  velocity_rad_s_ = v;
  return Sample::kAccepted;
}

void Cia402Drive::requestFaultReset(int64_t now_ns)
{
  reset_phase_ = 1;
  reset_deadline_ns_ = now_ns + kFaultResetTimeoutNs;
}

bool Cia402Drive::faultResetFailed(int64_t now_ns)
{
  if (reset_phase_ == 0 || now_ns <= reset_deadline_ns_)
  {
    return false;
  }
  reset_phase_ = 0;
  return faulted();
}

uint16_t Cia402Drive::controlword(bool enable, bool from_sync)
{
  if (reset_phase_ == 1)
  {
    if (from_sync)
      reset_phase_ = 2;
    return cia::kCmdDisableVoltage;  // low level first: the reset acts on the rising edge
  }
  if (reset_phase_ == 2)
  {
    if (from_sync)
      reset_phase_ = 3;
    return cia::kCmdFaultReset;
  }
  return cia::nextControlword(state_, enable, false);
}

uint16_t Cia402Drive::stopControlword(StopStep step) const
{
  const bool powered =
      state_ == cia::State::kOperationEnabled || state_ == cia::State::kQuickStopActive;
  if (step == StopStep::kDisableVoltage)
  {
    return cia::kCmdDisableVoltage;
  }
  if (step == StopStep::kQuickStop && powered)
  {
    return cia::kCmdQuickStop;
  }
  // Halt: stop, but stay powered, so that the winch holds the load at zero speed.
  if (state_ == cia::State::kOperationEnabled)
  {
    return static_cast<uint16_t>(cia::kCmdEnableOperation | cia::kCwHalt);
  }
  return cia::nextControlword(state_, false, false);
}

bool Cia402Drive::standstillSince(int64_t since_ns) const
{
  if (!have_position_ || last_count_ns_ < since_ns)
  {
    return false;  // only a statusword received after the stop began counts
  }
  switch (state_)
  {
    case cia::State::kOperationEnabled:
    case cia::State::kQuickStopActive:
    case cia::State::kFaultReactionActive:
      return (statusword_ & cia::kSwSpeedZero) != 0;
    case cia::State::kUnknown:
      return false;
    default:
      return true;  // power stage off: no torque, nothing to stop
  }
}

}  // namespace can
}  // namespace cdpr_printer
