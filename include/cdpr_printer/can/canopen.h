// CANopen (CiA 301) codec: NMT, SYNC, heartbeat, EMCY, expedited SDO, PDO packing.
// Pure functions on Frame; no I/O, no allocation.
#ifndef CDPR_PRINTER_CAN_CANOPEN_H
#define CDPR_PRINTER_CAN_CANOPEN_H

#include <array>
#include <cstdint>

#include "cdpr_printer/can/frame.h"

namespace cdpr_printer
{
namespace can
{
namespace canopen
{
using cdpr_printer::can::Frame;

// Pre-defined connection set (CiA 301 7.3.5): COB-ID = function code + node ID.
constexpr uint32_t kCobNmt = 0x000;
constexpr uint32_t kCobSync = 0x080;
constexpr uint32_t kCobEmcyBase = 0x080;
constexpr uint32_t kCobTpdoBase[4] = {0x180, 0x280, 0x380, 0x480};
constexpr uint32_t kCobRpdoBase[4] = {0x200, 0x300, 0x400, 0x500};
constexpr uint32_t kCobSdoTxBase = 0x580;  ///< server -> client (responses)
constexpr uint32_t kCobSdoRxBase = 0x600;  ///< client -> server (requests)
constexpr uint32_t kCobHeartbeatBase = 0x700;

constexpr bool validNodeId(int node)
{
  return node >= 1 && node <= 127;
}

enum class NmtCommand : uint8_t
{
  kStart = 0x01,
  kStop = 0x02,
  kEnterPreOperational = 0x80,
  kResetNode = 0x81,
  kResetCommunication = 0x82
};

/// NMT state as reported in the heartbeat.
enum class NmtState : uint8_t
{
  kBootUp = 0x00,
  kStopped = 0x04,
  kOperational = 0x05,
  kPreOperational = 0x7F,
  kUnknown = 0xFF  ///< not yet heard from
};
const char* toString(NmtState state);

Frame makeNmt(NmtCommand command, uint8_t node_id /* 0 = all nodes */);
Frame makeSync();
Frame makeSync(uint8_t counter);  ///< with the optional counter byte (1..240)
Frame makeHeartbeat(uint8_t node_id, NmtState state);
Frame makeBootUp(uint8_t node_id);
Frame makeEmcy(uint8_t node_id, uint16_t error_code, uint8_t error_register,
               const std::array<uint8_t, 5>& manufacturer = {});

struct NmtMessage
{
  NmtCommand command;
  uint8_t node_id;
};
bool parseNmt(const Frame& frame, NmtMessage& out);
bool parseHeartbeat(const Frame& frame, uint8_t& node_id, NmtState& state);

struct Emcy
{
  uint8_t node_id = 0;
  uint16_t error_code = 0;
  uint8_t error_register = 0;
  std::array<uint8_t, 5> manufacturer{};
};
/// True for COB-IDs 0x81..0xFF with 8 data bytes (SYNC is 0x80 and is not an EMCY).
bool parseEmcy(const Frame& frame, Emcy& out);
/// Short description of an EMCY error code (CiA 301 table 21, CiA 402 annex).
const char* emcyText(uint16_t error_code);

// ---- SDO (expedited transfers only: at most 4 data bytes) ----

/// SDO abort codes (CiA 301 table 22).
enum SdoAbortCode : uint32_t
{
  kAbortToggleBit = 0x05030000,
  kAbortTimeout = 0x05040000,
  kAbortCommandSpecifier = 0x05040001,
  kAbortOutOfMemory = 0x05040005,
  kAbortUnsupportedAccess = 0x06010000,
  kAbortWriteOnly = 0x06010001,
  kAbortReadOnly = 0x06010002,
  kAbortNoObject = 0x06020000,
  kAbortNotMappable = 0x06040041,
  kAbortPdoLength = 0x06040042,
  kAbortParameterIncompatible = 0x06040043,
  kAbortHardware = 0x06060000,
  kAbortTypeLength = 0x06070010,
  kAbortTypeLengthHigh = 0x06070012,
  kAbortTypeLengthLow = 0x06070013,
  kAbortNoSubIndex = 0x06090011,
  kAbortInvalidValue = 0x06090030,
  kAbortValueHigh = 0x06090031,
  kAbortValueLow = 0x06090032,
  kAbortGeneral = 0x08000000,
  kAbortDataTransfer = 0x08000020,
  kAbortLocalControl = 0x08000021,
  kAbortDeviceState = 0x08000022
};
const char* sdoAbortText(uint32_t code);

/// Client requests (to COB-ID 0x600 + node).
Frame makeSdoDownload(uint8_t node_id, uint16_t index, uint8_t subindex, uint32_t value,
                      uint8_t size /* 1, 2 or 4 bytes */);
Frame makeSdoUpload(uint8_t node_id, uint16_t index, uint8_t subindex);
/// Server answers (to COB-ID 0x580 + node).
Frame makeSdoDownloadResponse(uint8_t node_id, uint16_t index, uint8_t subindex);
Frame makeSdoUploadResponse(uint8_t node_id, uint16_t index, uint8_t subindex, uint32_t value,
                            uint8_t size);
/// Abort in either direction: `from_server` selects 0x580 (server) or 0x600 (client).
Frame makeSdoAbort(uint8_t node_id, uint16_t index, uint8_t subindex, uint32_t code,
                   bool from_server = true);

struct SdoMessage
{
  enum class Type
  {
    kDownloadRequest,   ///< client writes (expedited)
    kUploadRequest,     ///< client reads
    kDownloadResponse,  ///< server confirms a write
    kUploadResponse,    ///< server returns data (expedited)
    kAbort,
    kUnsupported  ///< segmented/block transfer, or a malformed frame
  } type = Type::kUnsupported;
  uint8_t node_id = 0;
  uint16_t index = 0;
  uint8_t subindex = 0;
  uint32_t value = 0;   ///< data (little endian, unused bytes zero) or abort code
  uint8_t size = 0;     ///< data bytes, 0 when the size was not indicated
  uint8_t command = 0;  ///< raw command specifier byte
};
/// Parses a frame on 0x580+id (server side) or 0x600+id (client side).
bool parseSdo(const Frame& frame, SdoMessage& out);

// ---- PDO mapping ----

/// One mapped object: 0xIIIISSLL in the mapping parameter (index, subindex, bits).
struct PdoEntry
{
  uint16_t index;
  uint8_t subindex;
  uint8_t bits;  ///< 8, 16 or 32
  constexpr uint32_t encode() const
  {
    return (static_cast<uint32_t>(index) << 16) | (static_cast<uint32_t>(subindex) << 8) | bits;
  }
  static constexpr PdoEntry decode(uint32_t v)
  {
    return {static_cast<uint16_t>(v >> 16), static_cast<uint8_t>((v >> 8) & 0xFF),
            static_cast<uint8_t>(v & 0xFF)};
  }
};

/// Little-endian helpers for PDO and SDO payloads.
inline void putLe(std::array<uint8_t, 8>& data, int offset, uint32_t value, int bytes)
{
  for (int i = 0; i < bytes; ++i)
  {
    data[offset + i] = static_cast<uint8_t>(value >> (8 * i));
  }
}
inline uint32_t getLe(const std::array<uint8_t, 8>& data, int offset, int bytes)
{
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i)
  {
    v |= static_cast<uint32_t>(data[offset + i]) << (8 * i);
  }
  return v;
}
/// Sign extension of a `bytes`-byte two's complement value.
inline int32_t signExtend(uint32_t value, int bytes)
{
  if (bytes >= 4)
  {
    return static_cast<int32_t>(value);
  }
  const uint32_t sign = 1u << (8 * bytes - 1);
  const uint32_t mask = (1u << (8 * bytes)) - 1;
  value &= mask;
  return static_cast<int32_t>((value ^ sign) - sign);
}

}  // namespace canopen
}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_CANOPEN_H
