// SocketCAN raw socket (PF_CAN/CAN_RAW) bound to an interface such as can0.
#ifndef CDPR_PRINTER_CAN_SOCKETCAN_BUS_H
#define CDPR_PRINTER_CAN_SOCKETCAN_BUS_H

#include <linux/can.h>

#include <cstdint>
#include <string>
#include <vector>

#include "cdpr_printer/can/fd_can_bus.h"

namespace cdpr_printer
{
namespace can
{
/// CAN_RAW_FILTER entries that let through exactly what a CANopen master needs from the
/// given drives: EMCY (0x80+id), TPDO1..4 (0x180/0x280/0x380/0x480+id), SDO response
/// (0x580+id) and heartbeat (0x700+id), standard frames only, no RTR.
std::vector<struct can_filter> makeMasterFilters(const std::vector<uint8_t>& node_ids);

/// Same filter test as the kernel's (can_id & mask) == (filter.can_id & mask), for tests.
bool filterAccepts(const std::vector<struct can_filter>& filters, const struct can_frame& raw);

class SocketCanBus : public FdCanBus
{
public:
  /// Opens and binds. `node_ids` empty: no receive filter (everything). Throws BusError,
  /// e.g. when the kernel has no AF_CAN ("address family not supported").
  explicit SocketCanBus(const std::string& interface, std::vector<uint8_t> node_ids = {});

  std::string describe() const override { return "socketcan://" + interface_; }

protected:
  int openSocket() override;

private:
  std::string interface_;
  std::vector<uint8_t> node_ids_;
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_SOCKETCAN_BUS_H
