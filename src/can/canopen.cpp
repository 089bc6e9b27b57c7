#include "cdpr_printer/can/canopen.h"

namespace cdpr_printer
{
namespace can
{
namespace canopen
{
const char* toString(NmtState state)
{
  switch (state)
  {
    case NmtState::kBootUp:
      return "boot-up";
    case NmtState::kStopped:
      return "stopped";
    case NmtState::kOperational:
      return "operational";
    case NmtState::kPreOperational:
      return "pre-operational";
    case NmtState::kUnknown:
      return "unknown";
  }
  return "invalid";
}

Frame makeNmt(NmtCommand command, uint8_t node_id)
{
  return Frame::make(kCobNmt, {static_cast<uint8_t>(command), node_id});
}

Frame makeSync()
{
  return Frame::make(kCobSync, {});
}

Frame makeSync(uint8_t counter)
{
  return Frame::make(kCobSync, {counter});
}

Frame makeHeartbeat(uint8_t node_id, NmtState state)
{
  return Frame::make(kCobHeartbeatBase + node_id, {static_cast<uint8_t>(state)});
}

Frame makeBootUp(uint8_t node_id)
{
  return makeHeartbeat(node_id, NmtState::kBootUp);
}

Frame makeEmcy(uint8_t node_id, uint16_t error_code, uint8_t error_register,
               const std::array<uint8_t, 5>& manufacturer)
{
  Frame f;
  f.id = kCobEmcyBase + node_id;
  f.dlc = 8;
  putLe(f.data, 0, error_code, 2);
  f.data[2] = error_register;
  for (int i = 0; i < 5; ++i)
  {
    f.data[3 + i] = manufacturer[i];
  }
  return f;
}

bool parseNmt(const Frame& frame, NmtMessage& out)
{
  if (frame.id != kCobNmt || frame.dlc != 2 || frame.extended || frame.rtr || frame.error)
  {
    return false;
  }
  switch (frame.data[0])
  {
    case 0x01:
    case 0x02:
    case 0x80:
    case 0x81:
    case 0x82:
      out.command = static_cast<NmtCommand>(frame.data[0]);
      out.node_id = frame.data[1];
      return true;
    default:
      return false;
  }
}

bool parseHeartbeat(const Frame& frame, uint8_t& node_id, NmtState& state)
{
  if (frame.extended || frame.rtr || frame.error || frame.dlc != 1 ||
      (frame.id & 0x780) != kCobHeartbeatBase || !validNodeId(frame.id & 0x7F))
  {
    return false;
  }
  const uint8_t s = frame.data[0] & 0x7F;  // bit 7 is the (node guarding) toggle bit
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F)
  {
    return false;
  }
  node_id = frame.id & 0x7F;
  state = static_cast<NmtState>(s);
  return true;
}

bool parseEmcy(const Frame& frame, Emcy& out)
{
  if (frame.extended || frame.rtr || frame.error || frame.dlc != 8 ||
      (frame.id & 0x780) != kCobEmcyBase || !validNodeId(frame.id & 0x7F))
  {
    return false;
  }
  out.node_id = frame.id & 0x7F;
  out.error_code = static_cast<uint16_t>(getLe(frame.data, 0, 2));
  out.error_register = frame.data[2];
  for (int i = 0; i < 5; ++i)
  {
    out.manufacturer[i] = frame.data[3 + i];
  }
  return true;
}

const char* emcyText(uint16_t code)
{
  switch (code)
  {
    case 0x0000:
      return "error reset / no error";
    case 0x1000:
      return "generic error";
    case 0x2310:
      return "continuous over-current";
    case 0x2320:
      return "short circuit at outputs";
    case 0x3210:
      return "DC link over-voltage";
    case 0x3220:
      return "DC link under-voltage";
    case 0x4210:
      return "excess temperature device";
    case 0x4310:
      return "excess temperature drive";
    case 0x5000:
      return "device hardware";
    case 0x6000:
      return "device software";
    case 0x7121:
      return "motor blocked";
    case 0x7305:
      return "incremental sensor 1 fault";
    case 0x8110:
      return "CAN overrun (objects lost)";
    case 0x8120:
      return "CAN in error passive mode";
    case 0x8130:
      return "life guard error or heartbeat error";
    case 0x8140:
      return "recovered from bus off";
    case 0x8210:
      return "PDO not processed due to length error";
    case 0x8400:
      return "velocity speed controller";
    case 0x8611:
      return "following error";
    case 0xFF00:
      return "device specific";
    default:
      break;
  }
  switch (code & 0xF000)
  {
    case 0x2000:
      return "current";
    case 0x3000:
      return "voltage";
    case 0x4000:
      return "temperature";
    case 0x5000:
      return "device hardware";
    case 0x6000:
      return "device software";
    case 0x7000:
      return "additional modules";
    case 0x8000:
      return "monitoring / communication";
    case 0x9000:
      return "external error";
    case 0xF000:
      return "additional functions / device specific";
    default:
      return "unknown error code";
  }
}

const char* sdoAbortText(uint32_t code)
{
  switch (code)
  {
    case kAbortToggleBit:
      return "toggle bit not alternated";
    case kAbortTimeout:
      return "SDO protocol timed out";
    case kAbortCommandSpecifier:
      return "client/server command specifier not valid or unknown";
    case kAbortOutOfMemory:
      return "out of memory";
    case kAbortUnsupportedAccess:
      return "unsupported access to an object";
    case kAbortWriteOnly:
      return "attempt to read a write only object";
    case kAbortReadOnly:
      return "attempt to write a read only object";
    case kAbortNoObject:
      return "object does not exist in the object dictionary";
    case kAbortNotMappable:
      return "object cannot be mapped to the PDO";
    case kAbortPdoLength:
      return "number and length of mapped objects exceed PDO length";
    case kAbortParameterIncompatible:
      return "general parameter incompatibility";
    case kAbortHardware:
      return "access failed due to a hardware error";
    case kAbortTypeLength:
      return "data type does not match, length does not match";
    case kAbortTypeLengthHigh:
      return "data type does not match, length too high";
    case kAbortTypeLengthLow:
      return "data type does not match, length too low";
    case kAbortNoSubIndex:
      return "sub-index does not exist";
    case kAbortInvalidValue:
      return "invalid value for parameter";
    case kAbortValueHigh:
      return "value of parameter written too high";
    case kAbortValueLow:
      return "value of parameter written too low";
    case kAbortGeneral:
      return "general error";
    case kAbortDataTransfer:
      return "data cannot be transferred or stored to the application";
    case kAbortLocalControl:
      return "data cannot be transferred because of local control";
    case kAbortDeviceState:
      return "data cannot be transferred because of the present device state";
    default:
      return "unknown abort code";
  }
}

namespace
{
Frame sdoFrame(uint32_t cob, uint8_t command, uint16_t index, uint8_t subindex, uint32_t value)
{
  Frame f;
  f.id = cob;
  f.dlc = 8;
  f.data[0] = command;
  putLe(f.data, 1, index, 2);
  f.data[3] = subindex;
  putLe(f.data, 4, value, 4);
  return f;
}

uint8_t sizeBits(uint8_t size)
{
  // n = number of bytes that do NOT contain data, in bits 2-3 (expedited, size indicated).
  return static_cast<uint8_t>(((4 - size) & 0x3) << 2);
}

uint32_t maskToSize(uint32_t value, uint8_t size)
{
  return size >= 4 ? value : (value & ((1u << (8 * size)) - 1));
}

/// An expedited transfer with its size indicated (1 to 3 bytes, else 4): `command` carries
/// the command specifier and e = s = 1, the size bits are added here.
Frame expeditedSdo(uint32_t cob, uint8_t command, uint16_t index, uint8_t subindex,
                   uint32_t value, uint8_t size)
{
  size = (size == 1 || size == 2 || size == 3) ? size : 4;
  return sdoFrame(cob, static_cast<uint8_t>(command | sizeBits(size)), index, subindex,
                  maskToSize(value, size));
}
}  // namespace

Frame makeSdoDownload(uint8_t node_id, uint16_t index, uint8_t subindex, uint32_t value,
                      uint8_t size)
{
  // ccs = 1 (initiate download), e = 1, s = 1.
  return expeditedSdo(kCobSdoRxBase + node_id, 0x23, index, subindex, value, size);
}

Frame makeSdoUpload(uint8_t node_id, uint16_t index, uint8_t subindex)
{
  return sdoFrame(kCobSdoRxBase + node_id, 0x40, index, subindex, 0);
}

Frame makeSdoDownloadResponse(uint8_t node_id, uint16_t index, uint8_t subindex)
{
  return sdoFrame(kCobSdoTxBase + node_id, 0x60, index, subindex, 0);
}

Frame makeSdoUploadResponse(uint8_t node_id, uint16_t index, uint8_t subindex, uint32_t value,
                            uint8_t size)
{
  // scs = 2 (initiate upload), e = 1, s = 1.
  return expeditedSdo(kCobSdoTxBase + node_id, 0x43, index, subindex, value, size);
}

Frame makeSdoAbort(uint8_t node_id, uint16_t index, uint8_t subindex, uint32_t code,
                   bool from_server)
{
  return sdoFrame((from_server ? kCobSdoTxBase : kCobSdoRxBase) + node_id, 0x80, index, subindex,
                  code);
}

bool parseSdo(const Frame& frame, SdoMessage& out)
{
  if (frame.extended || frame.rtr || frame.error)
  {
    return false;
  }
  const uint32_t function = frame.id & 0x780;
  const bool from_server = function == kCobSdoTxBase;
  if ((!from_server && function != kCobSdoRxBase) || !validNodeId(frame.id & 0x7F))
  {
    return false;
  }
  out = SdoMessage();
  out.node_id = frame.id & 0x7F;
  if (frame.dlc != 8)
  {
    return true;  // kUnsupported: SDO frames always have 8 bytes
  }
  const uint8_t cmd = frame.data[0];
  out.command = cmd;
  out.index = static_cast<uint16_t>(getLe(frame.data, 1, 2));
  out.subindex = frame.data[3];
  out.value = getLe(frame.data, 4, 4);
  const uint8_t cs = cmd >> 5;
  const bool expedited = (cmd & 0x02) != 0;
  const bool size_indicated = (cmd & 0x01) != 0;
  const uint8_t size = size_indicated ? static_cast<uint8_t>(4 - ((cmd >> 2) & 0x3)) : 0;
  if (cs == 4)
  {
    out.type = SdoMessage::Type::kAbort;
    return true;
  }
  if (from_server)
  {
    if (cs == 3)
    {
      out.type = SdoMessage::Type::kDownloadResponse;
      out.value = 0;
    }
    else if (cs == 2 && expedited)
    {
      out.type = SdoMessage::Type::kUploadResponse;
      out.size = size;
      out.value = maskToSize(out.value, size == 0 ? 4 : size);
    }
    return true;
  }
  if (cs == 1 && expedited)
  {
    out.type = SdoMessage::Type::kDownloadRequest;
    out.size = size;
    out.value = maskToSize(out.value, size == 0 ? 4 : size);
  }
  else if (cs == 2)
  {
    out.type = SdoMessage::Type::kUploadRequest;
    out.value = 0;
  }
  return true;
}

}  // namespace canopen
}  // namespace can
}  // namespace cdpr_printer
