// The winch drives' process data as a table (which objects travel in which PDO, how often),
// and the SDO configuration the master writes at every start to set it up.
#ifndef CDPR_PRINTER_CAN_PDO_MAPPING_H
#define CDPR_PRINTER_CAN_PDO_MAPPING_H

#include <array>
#include <cstdint>
#include <vector>

#include "cdpr_printer/can/canopen.h"
#include "cdpr_printer/can/frame.h"
#include "cdpr_printer/can/winch_driver_config.h"

namespace cdpr_printer
{
namespace can
{
struct PdoMap
{
  bool transmit;  ///< TPDO (drive -> master) or RPDO (master -> drive)
  int number;     ///< 0..3: PDO1..PDO4
  /// 1: every SYNC (TPDO); 255: applied on reception (RPDO, event-driven).
  uint8_t transmission_type;
  int count;
  std::array<canopen::PdoEntry, 4> entries;

  uint32_t cobId(uint8_t node_id) const
  {
    return (transmit ? canopen::kCobTpdoBase[number] : canopen::kCobRpdoBase[number]) + node_id;
  }
  /// Data bytes of the PDO.
  int bytes() const;
};

/// RPDO1 = controlword + target velocity; TPDO1 = statusword + position actual; TPDO2 =
/// velocity actual. Every other PDO of the drive is invalidated.
extern const std::array<PdoMap, 3> kWinchPdos;
constexpr int kRpdoCommand = 0;   ///< index in kWinchPdos
constexpr int kTpdoStatus = 1;    ///< statusword + position
constexpr int kTpdoVelocity = 2;  ///< velocity actual

/// One step of the SDO configuration of a drive.
struct SdoStep
{
  bool write;
  uint16_t index;
  uint8_t subindex;
  uint32_t value;  ///< written value, or the expected value of a read (under `mask`)
  uint8_t size;
  uint32_t mask;
};
/// The configuration sequence of a winch drive (see doc/can_protocol.md): device type
/// check, heartbeat producer, consumer of the master's heartbeat, target velocity 0,
/// profile velocity mode, the PDOs of kWinchPdos, mode check.
std::vector<SdoStep> makeConfigurationSteps(uint8_t node_id, const WinchDriverConfig& config);

/// The command RPDO of a drive: controlword and target velocity (0.01 rpm).
Frame makeCommandRpdo(uint8_t node_id, uint16_t controlword, int32_t target_centi_rpm);

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_PDO_MAPPING_H
