#include "cdpr_printer/can/remote_node.h"

#include <cstdarg>
#include <cstdio>

namespace cdpr_printer
{
namespace can
{
using namespace canopen;

RemoteNode::RemoteNode(uint8_t node_id, std::vector<SdoStep> steps, const NodeTiming& timing)
  : id_(node_id), steps_(std::move(steps)), timing_(timing)
{
}

void RemoteNode::setFaultText(const char* format, ...)
{
  va_list args;
  va_start(args, format);
  std::vsnprintf(fault_text_.data(), fault_text_.size(), format, args);
  va_end(args);
}

void RemoteNode::setFailure(const char* format, ...)
{
  va_list args;
  va_start(args, format);
  std::vsnprintf(failure_.data(), failure_.size(), format, args);
  va_end(args);
}

void RemoteNode::fail(const char* fault_text, const char* failure)
{
  setFaultText("%s", fault_text);
  setFailure("%s", failure);
  link_ = DriveLink::kFailed;
  sdo_pending_ = false;
}

void RemoteNode::clearFault()
{
  fault_text_[0] = '\0';
  emcy_code_ = 0;
}

void RemoteNode::restartBoot(int64_t now_ns, FrameBatch& out)
{
  link_ = DriveLink::kWaitingBootUp;
  link_since_ns_ = now_ns;
  step_ = 0;
  sdo_pending_ = false;
  sdo_attempts_ = 0;
  heartbeat_seen_ = false;
  nmt_ = NmtState::kUnknown;
  out.push(makeNmt(NmtCommand::kResetCommunication, id_));
}

void RemoteNode::noteRx(int64_t now_ns)
{
  rx_frames_++;
  last_rx_ns_ = now_ns;
}

void RemoteNode::sendNextSdo(int64_t now_ns, FrameBatch& out)
{
  if (step_ >= steps_.size())
  {
    sdo_pending_ = false;
    link_ = DriveLink::kStarting;
    link_since_ns_ = now_ns;
    out.push(makeNmt(NmtCommand::kStart, id_));
    return;
  }
  const SdoStep& s = steps_[step_];
  out.push(s.write ? makeSdoDownload(id_, s.index, s.subindex, s.value, s.size)
                   : makeSdoUpload(id_, s.index, s.subindex));
  sdo_pending_ = true;
  sdo_sent_ns_ = now_ns;
  sdo_attempts_++;
}

bool RemoteNode::configurationFailed()
{
  link_ = DriveLink::kFailed;
  sdo_pending_ = false;
  setFailure("drive %u configuration failed: %s", id_, fault_text_.data());
  return true;
}

bool RemoteNode::onSdo(const Frame& frame, int64_t now_ns, FrameBatch& out)
{
  SdoMessage m;
  if (!sdo_pending_ || link_ != DriveLink::kConfiguring || !parseSdo(frame, m))
  {
    return false;  // late answer to a timed-out request, or not ours
  }
  const SdoStep& s = steps_[step_];
  if (m.index != s.index || m.subindex != s.subindex)
  {
    return false;
  }
  if (m.type == SdoMessage::Type::kAbort)
  {
    setFaultText("SDO abort 0x%08X (%s) %s 0x%04X:%02X", m.value, sdoAbortText(m.value),
                 s.write ? "writing" : "reading", s.index, s.subindex);
    return configurationFailed();
  }
  const bool ok_type = s.write ? m.type == SdoMessage::Type::kDownloadResponse
                               : m.type == SdoMessage::Type::kUploadResponse;
  if (!ok_type)
  {
    setFaultText("unexpected SDO answer (command 0x%02X) for 0x%04X:%02X", m.command, s.index,
                 s.subindex);
    return configurationFailed();
  }
  if (!s.write && (m.value & s.mask) != (s.value & s.mask))
  {
    setFaultText("0x%04X:%02X reads 0x%X, expected 0x%X (mask 0x%X)", s.index, s.subindex, m.value,
                 s.value, s.mask);
    return configurationFailed();
  }
  step_++;
  sdo_attempts_ = 0;
  sendNextSdo(now_ns, out);
  return false;
}

bool RemoteNode::onHeartbeat(const Frame& frame, int64_t now_ns, FrameBatch& out)
{
  uint8_t id;
  NmtState state;
  if (!parseHeartbeat(frame, id, state))
  {
    return false;
  }
  last_heartbeat_ns_ = now_ns;
  heartbeat_seen_ = true;
  nmt_ = state;
  if (state == NmtState::kBootUp)
  {
    // Before operation a boot-up (re)starts the configuration: the drive may have sent its
    // power-on boot-up and then the one answering our reset communication.
    if (link_ == DriveLink::kWaitingBootUp || link_ == DriveLink::kConfiguring ||
        link_ == DriveLink::kStarting)
    {
      link_ = DriveLink::kConfiguring;
      link_since_ns_ = now_ns;
      step_ = 0;
      sdo_attempts_ = 0;
      fault_text_[0] = '\0';
      sendNextSdo(now_ns, out);
      return false;
    }
    if (link_ != DriveLink::kFailed)
    {
      fail("unexpected boot-up (the drive restarted)", "");
      setFailure("drive %u restarted (boot-up while in use)", id_);
      return true;
    }
    return false;
  }
  if (link_ == DriveLink::kStarting && state == NmtState::kOperational)
  {
    link_ = DriveLink::kOperational;
  }
  else if (link_ == DriveLink::kOperational && state != NmtState::kOperational)
  {
    setFaultText("left NMT operational (heartbeat: %s)", toString(state));
    link_ = DriveLink::kFailed;
    setFailure("drive %u left NMT operational (%s)", id_, toString(state));
    return true;
  }
  return false;
}

bool RemoteNode::onEmcy(const Frame& frame)
{
  Emcy e;
  if (!parseEmcy(frame, e))
  {
    return false;
  }
  emcy_code_ = e.error_code;
  if (e.error_code == 0)
  {
    return false;  // "error reset"
  }
  setFaultText("EMCY 0x%04X (%s), error register 0x%02X", e.error_code, emcyText(e.error_code),
               e.error_register);
  setFailure("drive %u EMCY 0x%04X (%s)", id_, e.error_code, emcyText(e.error_code));
  return true;
}

void RemoteNode::onPdo()
{
  if (link_ == DriveLink::kStarting)
  {
    link_ = DriveLink::kOperational;
  }
}

bool RemoteNode::runTimers(int64_t now_ns, FrameBatch& out)
{
  switch (link_)
  {
    case DriveLink::kWaitingBootUp:
      if (now_ns - link_since_ns_ > timing_.boot_timeout_ns)
      {
        restartBoot(now_ns, out);  // ask again: the drive may still be powering up
        setFaultText("no boot-up within %.2f s of NMT reset communication (retrying)",
                     timing_.boot_timeout_ns * 1e-9);
      }
      break;
    case DriveLink::kConfiguring:
      if (sdo_pending_ && now_ns - sdo_sent_ns_ > timing_.sdo_timeout_ns)
      {
        const SdoStep& s = steps_[step_];
        out.push(makeSdoAbort(id_, s.index, s.subindex, kAbortTimeout, false));
        if (sdo_attempts_ <= timing_.sdo_retries)
        {
          sendNextSdo(now_ns, out);
        }
        else
        {
          setFaultText("SDO timeout (%d attempts of %.0f ms) %s 0x%04X:%02X", sdo_attempts_,
                       timing_.sdo_timeout_ns * 1e-6, s.write ? "writing" : "reading", s.index,
                       s.subindex);
          return configurationFailed();
        }
      }
      break;
    case DriveLink::kStarting:
      if (now_ns - link_since_ns_ > timing_.boot_timeout_ns)
      {
        setFaultText("not operational %.2f s after NMT start", timing_.boot_timeout_ns * 1e-9);
        link_ = DriveLink::kFailed;
        setFailure("drive %u did not start", id_);
        return true;
      }
      break;
    case DriveLink::kOperational:
    case DriveLink::kFailed:
      break;
  }
  if (link_ != DriveLink::kWaitingBootUp && link_ != DriveLink::kFailed && heartbeat_seen_ &&
      now_ns - last_heartbeat_ns_ > timing_.heartbeat_timeout_ns)
  {
    setFaultText("heartbeat lost (none for %.0f ms)", (now_ns - last_heartbeat_ns_) * 1e-6);
    link_ = DriveLink::kFailed;
    setFailure("drive %u heartbeat lost", id_);
    return true;
  }
  return false;
}

}  // namespace can
}  // namespace cdpr_printer
