// The object dictionary of the simulated drive as a table: one row per object (or range
// of PDO objects) and sub-index range, with its size, access, PDO mappability and the
// accessors. SDO and PDO access both go through readObject / writeObject.
#include <algorithm>

#include "cdpr_printer/sim/simulated_drive.h"

namespace cdpr_printer
{
namespace sim
{
using namespace can::canopen;
namespace cia = can::cia402;

namespace
{
/// CiA 301 7.3.5 table 3: IDs that never carry a PDO (NMT, SYNC, SDO, NMT error control
/// and the reserved ranges); 0x080 is the SYNC of this bus.
bool restrictedCobId(uint32_t id)
{
  return id <= 0x080 || (id >= 0x101 && id <= 0x180) || (id >= 0x581 && id <= 0x5FF) ||
         (id >= 0x601 && id <= 0x67F) || (id >= 0x6E0 && id <= 0x6FF) || id >= 0x701;
}

enum class Access : uint8_t
{
  kReadOnly,
  kReadWrite,
};

enum class Mapping : uint8_t
{
  kNone,
  kRpdo,  ///< may be mapped into a receive PDO (written by the master)
  kTpdo,  ///< may be mapped into a transmit PDO (read on SYNC)
};
}  // namespace

struct DriveObjects
{
  using Read = uint32_t (*)(const SimulatedDrive& d, uint16_t index, uint8_t sub);
  /// Returns 0 or an SDO abort code.
  using Write = uint32_t (*)(SimulatedDrive& d, uint16_t index, uint8_t sub, uint32_t value,
                             double now_s, const FrameSink& sink);
  struct Entry
  {
    uint16_t first_index, last_index;
    uint8_t first_sub, last_sub;
    uint8_t size;  ///< bytes
    Access access;
    Mapping mapping;
    Read read;
    Write write;  ///< nullptr for read-only entries
  };

  static const Entry* find(uint16_t index, uint8_t sub, uint32_t& abort);
  /// The dictionary: one row per object (or range of PDO objects) and sub-index range.
  static const Entry kEntries[];

  /// 0x14xx/0x16xx: receive PDOs, 0x18xx/0x1Axx: transmit PDOs (bit 11), number in bits 0-1.
  static SimulatedDrive::Pdo& pdo(SimulatedDrive& d, uint16_t index)
  {
    return (index & 0x0800) ? d.tpdo_[index & 0x3] : d.rpdo_[index & 0x3];
  }
  static const SimulatedDrive::Pdo& pdo(const SimulatedDrive& d, uint16_t index)
  {
    return (index & 0x0800) ? d.tpdo_[index & 0x3] : d.rpdo_[index & 0x3];
  }
};

namespace
{
using D = SimulatedDrive;
constexpr Access ro = Access::kReadOnly;
constexpr Access rw = Access::kReadWrite;
constexpr Mapping none = Mapping::kNone;
constexpr Mapping rx = Mapping::kRpdo;
constexpr Mapping tx = Mapping::kTpdo;
}  // namespace

const DriveObjects::Entry DriveObjects::kEntries[] = {
    {0x1000, 0x1000, 0, 0, 4, ro, none,  // CiA 402 device, servo drive
     [](const D&, uint16_t, uint8_t) -> uint32_t { return 0x00020192; }, nullptr},
    {0x1001, 0x1001, 0, 0, 1, ro, tx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return d.error_register_; }, nullptr},
    {0x1016, 0x1016, 0, 0, 1, ro, none,
     [](const D&, uint16_t, uint8_t) -> uint32_t { return 1; }, nullptr},
    {0x1016, 0x1016, 1, 1, 4, rw, none,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return d.consumer_heartbeat_; },
     [](D& d, uint16_t, uint8_t, uint32_t v, double, const FrameSink&) -> uint32_t
     {
       if ((v & 0xFF000000u) != 0)
         return kAbortInvalidValue;
       d.consumer_heartbeat_ = v;
       d.consumer_last_s_ = -1.0;
       return 0;
     }},
    {0x1017, 0x1017, 0, 0, 2, rw, none,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return d.heartbeat_ms_; },
     [](D& d, uint16_t, uint8_t, uint32_t v, double now, const FrameSink&) -> uint32_t
     {
       d.heartbeat_ms_ = static_cast<uint16_t>(v);
       d.next_heartbeat_s_ = now + d.heartbeat_ms_ * 1e-3;
       return 0;
     }},
    {0x1018, 0x1018, 0, 0, 1, ro, none,
     [](const D&, uint16_t, uint8_t) -> uint32_t { return 4; }, nullptr},
    // Identity: vendor (simulated), product (PBLCB60-118 sim), revision, serial = node ID.
    {0x1018, 0x1018, 1, 4, 4, ro, none,
     [](const D& d, uint16_t, uint8_t sub) -> uint32_t
     {
       const uint32_t identity[] = {0x00000CD9, 0x00060118, 0x00010000, d.node_id_};
       return identity[sub - 1];
     },
     nullptr},
    // PDO communication parameters: 0x1400-0x1403 receive, 0x1800-0x1803 transmit.
    {0x1400, 0x1403, 0, 0, 1, ro, none,
     [](const D&, uint16_t, uint8_t) -> uint32_t { return 2; }, nullptr},
    {0x1800, 0x1803, 0, 0, 1, ro, none,
     [](const D&, uint16_t, uint8_t) -> uint32_t { return 2; }, nullptr},
    {0x1400, 0x1403, 1, 1, 4, rw, none,
     [](const D& d, uint16_t i, uint8_t) -> uint32_t { return pdo(d, i).cob_id; },
     [](D& d, uint16_t i, uint8_t s, uint32_t v, double, const FrameSink&) -> uint32_t
     { return d.writePdoParameter(true, i & 0x3, s, v); }},
    {0x1800, 0x1803, 1, 1, 4, rw, none,
     [](const D& d, uint16_t i, uint8_t) -> uint32_t { return pdo(d, i).cob_id; },
     [](D& d, uint16_t i, uint8_t s, uint32_t v, double, const FrameSink&) -> uint32_t
     { return d.writePdoParameter(false, i & 0x3, s, v); }},
    {0x1400, 0x1403, 2, 2, 1, rw, none,
     [](const D& d, uint16_t i, uint8_t) -> uint32_t { return pdo(d, i).transmission_type; },
     [](D& d, uint16_t i, uint8_t s, uint32_t v, double, const FrameSink&) -> uint32_t
     { return d.writePdoParameter(true, i & 0x3, s, v); }},
    {0x1800, 0x1803, 2, 2, 1, rw, none,
     [](const D& d, uint16_t i, uint8_t) -> uint32_t { return pdo(d, i).transmission_type; },
     [](D& d, uint16_t i, uint8_t s, uint32_t v, double, const FrameSink&) -> uint32_t
     { return d.writePdoParameter(false, i & 0x3, s, v); }},
    // PDO mapping: 0x1600-0x1603 receive, 0x1A00-0x1A03 transmit.
    {0x1600, 0x1603, 0, 0, 1, rw, none,
     [](const D& d, uint16_t i, uint8_t) -> uint32_t { return pdo(d, i).count; },
     [](D& d, uint16_t i, uint8_t s, uint32_t v, double, const FrameSink&) -> uint32_t
     { return d.writePdoMapping(true, i & 0x3, s, v); }},
    {0x1A00, 0x1A03, 0, 0, 1, rw, none,
     [](const D& d, uint16_t i, uint8_t) -> uint32_t { return pdo(d, i).count; },
     [](D& d, uint16_t i, uint8_t s, uint32_t v, double, const FrameSink&) -> uint32_t
     { return d.writePdoMapping(false, i & 0x3, s, v); }},
    {0x1600, 0x1603, 1, 8, 4, rw, none,
     [](const D& d, uint16_t i, uint8_t s) -> uint32_t { return pdo(d, i).mapping[s - 1]; },
     [](D& d, uint16_t i, uint8_t s, uint32_t v, double, const FrameSink&) -> uint32_t
     { return d.writePdoMapping(true, i & 0x3, s, v); }},
    {0x1A00, 0x1A03, 1, 8, 4, rw, none,
     [](const D& d, uint16_t i, uint8_t s) -> uint32_t { return pdo(d, i).mapping[s - 1]; },
     [](D& d, uint16_t i, uint8_t s, uint32_t v, double, const FrameSink&) -> uint32_t
     { return d.writePdoMapping(false, i & 0x3, s, v); }},
    // Fault injection (manufacturer-specific).
    {kSimFaultObject, kSimFaultObject, 0, 0, 1, rw, none,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return static_cast<uint8_t>(d.fault_); },
     [](D& d, uint16_t, uint8_t, uint32_t v, double now, const FrameSink& sink) -> uint32_t
     {
       if (v > static_cast<uint32_t>(InjectedFault::kTransmitLoss))
         return kAbortValueHigh;
       d.injectFault(static_cast<InjectedFault>(v), d.fault_duration_ms_ * 1e-3, now, sink);
       return 0;
     }},
    {kSimFaultDurationObject, kSimFaultDurationObject, 0, 0, 4, rw, none,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return d.fault_duration_ms_; },
     [](D& d, uint16_t, uint8_t, uint32_t v, double, const FrameSink&) -> uint32_t
     {
       d.fault_duration_ms_ = v;
       return 0;
     }},
    // CiA 402.
    {cia::kErrorCode, cia::kErrorCode, 0, 0, 2, ro, tx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return d.error_code_; }, nullptr},
    {cia::kControlword, cia::kControlword, 0, 0, 2, rw, rx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return d.controlword_; },
     [](D& d, uint16_t, uint8_t, uint32_t v, double, const FrameSink& sink) -> uint32_t
     {
       d.applyControlword(static_cast<uint16_t>(v));
       if (d.reset_emcy_pending_)
       {
         d.reset_emcy_pending_ = false;
         d.emit(makeEmcy(d.node_id_, 0x0000, 0x00), sink);  // CiA 301: EMCY "error reset"
       }
       return 0;
     }},
    {cia::kStatusword, cia::kStatusword, 0, 0, 2, ro, tx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return d.statusword(); }, nullptr},
    {cia::kModesOfOperation, cia::kModesOfOperation, 0, 0, 1, rw, rx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return static_cast<uint8_t>(d.mode_); },
     [](D& d, uint16_t, uint8_t, uint32_t v, double, const FrameSink&) -> uint32_t
     {
       const int8_t mode = static_cast<int8_t>(signExtend(v, 1));
       if (mode != 0 &&
           (mode < 1 || mode > 31 || !(d.params_.supported_modes & (1u << (mode - 1)))))
       {
         return kAbortInvalidValue;
       }
       d.mode_ = mode;
       return 0;
     }},
    {cia::kModesOfOperationDisplay, cia::kModesOfOperationDisplay, 0, 0, 1, ro, tx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return static_cast<uint8_t>(d.mode_); },
     nullptr},
    {cia::kPositionActual, cia::kPositionActual, 0, 0, 4, ro, tx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t
     { return static_cast<uint32_t>(d.encoderCount()); },
     nullptr},
    {cia::kVelocityActual, cia::kVelocityActual, 0, 0, 4, ro, tx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t
     { return static_cast<uint32_t>(d.velocityActualCentiRpm()); },
     nullptr},
    {cia::kTargetVelocity, cia::kTargetVelocity, 0, 0, 4, rw, rx,
     [](const D& d, uint16_t, uint8_t) -> uint32_t
     { return static_cast<uint32_t>(d.target_velocity_); },
     [](D& d, uint16_t, uint8_t, uint32_t v, double, const FrameSink&) -> uint32_t
     {
       d.target_velocity_ = static_cast<int32_t>(v);
       return 0;
     }},
    {cia::kSupportedDriveModes, cia::kSupportedDriveModes, 0, 0, 4, ro, none,
     [](const D& d, uint16_t, uint8_t) -> uint32_t { return d.params_.supported_modes; },
     nullptr},
};

const DriveObjects::Entry* DriveObjects::find(uint16_t index, uint8_t sub, uint32_t& abort)
{
  bool object = false;
  for (const Entry& e : kEntries)
  {
    if (index < e.first_index || index > e.last_index)
    {
      continue;
    }
    object = true;
    if (sub >= e.first_sub && sub <= e.last_sub)
    {
      abort = 0;
      return &e;
    }
  }
  abort = object ? kAbortNoSubIndex : kAbortNoObject;
  return nullptr;
}

uint32_t SimulatedDrive::readObject(uint16_t index, uint8_t sub, uint32_t& value,
                                    uint8_t& size) const
{
  uint32_t abort = 0;
  const DriveObjects::Entry* e = DriveObjects::find(index, sub, abort);
  if (e == nullptr)
  {
    return abort;
  }
  value = e->read(*this, index, sub);
  size = e->size;
  return 0;
}

uint32_t SimulatedDrive::writeObject(uint16_t index, uint8_t sub, uint32_t value, uint8_t size,
                                     double now_s, const FrameSink& sink)
{
  uint32_t abort = 0;
  const DriveObjects::Entry* e = DriveObjects::find(index, sub, abort);
  if (e == nullptr)
  {
    return abort;
  }
  if (e->access == Access::kReadOnly || e->write == nullptr)
  {
    return kAbortReadOnly;
  }
  // Length against the object's data type (size 0: not indicated by the client, accepted).
  if (size != 0 && size > e->size)
  {
    return kAbortTypeLengthHigh;
  }
  if (size != 0 && size < e->size)
  {
    return kAbortTypeLengthLow;
  }
  return e->write(*this, index, sub, value, now_s, sink);
}

bool SimulatedDrive::mappable(bool receive, uint32_t entry)
{
  const PdoEntry m = PdoEntry::decode(entry);
  uint32_t abort = 0;
  const DriveObjects::Entry* e = DriveObjects::find(m.index, m.subindex, abort);
  return e != nullptr && e->mapping == (receive ? Mapping::kRpdo : Mapping::kTpdo) &&
         m.bits == 8 * e->size;
}

uint32_t SimulatedDrive::writePdoParameter(bool receive, int number, uint8_t sub, uint32_t value)
{
  Pdo& p = receive ? rpdo_[number] : tpdo_[number];
  if (sub == 1)
  {
    const bool new_valid = (value & 0x80000000u) == 0;
    if ((value & 0x20000000u) != 0)
    {
      return kAbortInvalidValue;  // 29-bit COB-IDs not supported
    }
    if (p.valid() && new_valid && (value & 0x7FF) != (p.cob_id & 0x7FF))
    {
      return kAbortInvalidValue;  // CiA 301: invalidate before changing the COB-ID
    }
    if (new_valid && restrictedCobId(value & 0x7FF))
    {
      return kAbortInvalidValue;
    }
    p.cob_id = value & 0xC00007FFu;
    p.sync_count = 0;
    p.rx_pending = false;
    return 0;
  }
  // Sub-index 2: transmission type.
  const bool ok =
      receive ? (value <= 240 || value == 254 || value == 255) : (value >= 1 && value <= 240);
  if (value > 0xFF || !ok)
  {
    return kAbortInvalidValue;
  }
  p.transmission_type = static_cast<uint8_t>(value);
  return 0;
}

uint32_t SimulatedDrive::writePdoMapping(bool receive, int number, uint8_t sub, uint32_t value)
{
  Pdo& p = receive ? rpdo_[number] : tpdo_[number];
  if (p.valid())
  {
    return kAbortDeviceState;  // mapping changes need an invalid PDO (CiA 301 7.5.2.36)
  }
  if (sub == 0)
  {
    if (value > 8)
    {
      return kAbortValueHigh;
    }
    int bits = 0;
    for (uint32_t i = 0; i < value; ++i)
    {
      if (!mappable(receive, p.mapping[i]))
      {
        return kAbortNotMappable;
      }
      bits += PdoEntry::decode(p.mapping[i]).bits;
    }
    if (bits > 64)
    {
      return kAbortPdoLength;
    }
    p.count = static_cast<uint8_t>(value);
    return 0;
  }
  if (p.count != 0)
  {
    return kAbortDeviceState;  // sub 0 must be 0 while entries change
  }
  if (!mappable(receive, value))
  {
    return kAbortNotMappable;
  }
  p.mapping[sub - 1] = value;
  return 0;
}

}  // namespace sim
}  // namespace cdpr_printer
