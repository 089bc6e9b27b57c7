// The operator's services: enable, disable, and recover from the safety latch once every
// drive is back on the bus.
#include "cdpr_printer/can/canopen_winch_master.h"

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
void clearText(std::array<char, N>& buffer)
{
  buffer[0] = '\0';
}
}  // namespace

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

}  // namespace can
}  // namespace cdpr_printer
