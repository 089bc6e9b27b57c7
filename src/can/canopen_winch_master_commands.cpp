// Velocity commands (checked, then obeyed by the next RPDOs) and the safety latch: any stop
// brings every drive that hears the bus to zero, escalating while it does not confirm
// standstill, and silences the master's heartbeat while a stopped drive cannot be reached.
#include "cdpr_printer/can/canopen_winch_master.h"

#include <cmath>
#include <cstdarg>
#include <cstdio>

namespace cdpr_printer
{
namespace can
{
using namespace canopen;
namespace cia = cia402;

namespace
{
template <std::size_t N>
void vformatInto(std::array<char, N>& buffer, const char* format, va_list args)
{
  std::vsnprintf(buffer.data(), N, format, args);
}
}  // namespace

CommandResult CanopenWinchMaster::setCommand(const double* velocities_rad_s, int count,
                                             bool enable, double age_s)
{
  const double limit = maxSpeedRadS();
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
        reportCommand(velocities_rad_s, count, enable);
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

void CanopenWinchMaster::reportCommand(const double* velocities_rad_s, int count, bool enable)
{
  if (!pacer_)
  {
    return;
  }
  bool moving = false;
  for (int i = 0; i < count; ++i)
  {
    moving = moving || (enable && velocities_rad_s[i] != 0.0);
  }
  if (moving)
  {
    pacer_->report(command_consumer_, sync_sequence_);
  }
  else
  {
    pacer_->leave(command_consumer_);
  }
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

}  // namespace can
}  // namespace cdpr_printer
