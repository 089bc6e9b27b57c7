// Received frames, layer by layer: bus errors, the CANopen services of each drive (NMT error
// control, SDO, EMCY), then the CiA 402 process data; and the per-drive timers.
#include "cdpr_printer/can/canopen_winch_master.h"

#include <cstdio>

#include "cdpr_printer/can/error_frame.h"
#include "cdpr_printer/can/pdo_mapping.h"

namespace cdpr_printer
{
namespace can
{
using namespace canopen;
namespace cia = cia402;

void CanopenWinchMaster::restartBoot(Drive& d, int64_t now_ns, FrameBatch& out)
{
  d.node.restartBoot(now_ns, out);
  d.profile.forgetPosition();
  d.missed_syncs = 0;
}

void CanopenWinchMaster::bootAll(FrameBatch& out)
{
  const int64_t now = nowNs();
  for (auto& d : drives_)
  {
    restartBoot(d, now, out);
  }
}

void CanopenWinchMaster::handleFrame(const Frame& frame, int64_t now_ns, FrameBatch& out)
{
  if (frame.error)
  {
    handleErrorFrame(frame);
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
  d->node.noteRx(now_ns);
  if (!handleNodeService(*d, frame, now_ns, out))
  {
    handleProcessData(*d, frame, now_ns);
  }
}

void CanopenWinchMaster::handleErrorFrame(const Frame& frame)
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
}

bool CanopenWinchMaster::handleNodeService(Drive& d, const Frame& frame, int64_t now_ns,
                                           FrameBatch& out)
{
  RemoteNode& node = d.node;
  const uint32_t function = frame.id & 0x780;
  // CANopen layer: NMT error control, SDO (boot configuration), EMCY.
  if (function == kCobHeartbeatBase)
  {
    if (node.onHeartbeat(frame, now_ns, out))
    {
      latch("%s", node.failure());
    }
    return true;
  }
  if (function == kCobSdoTxBase)
  {
    if (node.onSdo(frame, now_ns, out))
    {
      latch("%s", node.failure());
    }
    return true;
  }
  if (function == kCobEmcyBase)
  {
    if (node.onEmcy(frame))
    {
      latch("%s", node.failure());
    }
    return true;
  }
  return false;
}

void CanopenWinchMaster::handleProcessData(Drive& d, const Frame& frame, int64_t now_ns)
{
  RemoteNode& node = d.node;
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
    const Cia402Drive::Sample sample = d.profile.onStatusPosition(frame, now_ns);
    if (sample == Cia402Drive::Sample::kRejected)
    {
      return;
    }
    if (sample == Cia402Drive::Sample::kFault)
    {
      if (node.faultText()[0] == '\0')
      {
        node.setFaultText("CiA 402 %s", cia::toString(d.profile.state()));
      }
      latch("drive %u in CiA 402 fault (%s)", node.id(), node.faultText().data());
    }
    if (cycle_open_)
    {
      d.got_tpdo1 = true;
      last_reply_ns_ = now_ns;
    }
  }
  else
  {
    if (d.profile.onVelocity(frame) == Cia402Drive::Sample::kRejected)
    {
      return;
    }
    if (cycle_open_)
    {
      d.got_tpdo2 = true;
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

}  // namespace can
}  // namespace cdpr_printer
