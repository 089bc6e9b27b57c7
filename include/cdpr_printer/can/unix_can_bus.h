// Virtual CAN bus: a Unix SOCK_SEQPACKET connection to cdpr_can_hub carrying one
// 16-byte struct can_frame per packet (the same bytes SocketCAN would carry).
#ifndef CDPR_PRINTER_CAN_UNIX_CAN_BUS_H
#define CDPR_PRINTER_CAN_UNIX_CAN_BUS_H

#include <string>

#include "cdpr_printer/can/fd_can_bus.h"

namespace cdpr_printer
{
namespace can
{
class UnixCanBus : public FdCanBus
{
public:
  /// Connects to the hub at `socket_path`; waits up to connect_timeout_s for it to appear
  /// (the hub may be started at the same time by roslaunch). Throws BusError. reopen()
  /// tries once, without waiting.
  explicit UnixCanBus(const std::string& socket_path, double connect_timeout_s = 5.0);

  std::string describe() const override { return "unix://" + path_; }

protected:
  int openSocket() override;

private:
  std::string path_;
  double connect_timeout_s_;
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_UNIX_CAN_BUS_H
