// The socket half shared by the two transports (SocketCanBus, UnixCanBus): one file
// descriptor carrying struct can_frame, the same send, receive and counters for both.
#ifndef CDPR_PRINTER_CAN_FD_CAN_BUS_H
#define CDPR_PRINTER_CAN_FD_CAN_BUS_H

#include <linux/can.h>

#include <atomic>
#include <cstdint>
#include <mutex>

#include "cdpr_printer/can/can_bus.h"

namespace cdpr_printer
{
namespace can
{
/// A bus on one socket file descriptor: send, receive and the counters are the same for
/// every transport; a transport only says how its socket is opened.
class FdCanBus : public CanBus
{
public:
  ~FdCanBus() override;
  BusResult send(const Frame& frame) override;
  BusResult receive(Frame& frame, int64_t timeout_ns) override;
  /// Closes and makes one attempt to open again (never waits for a peer). Throws BusError.
  void reopen() override;

protected:
  /// Opens and configures the socket; returns its descriptor. Throws BusError.
  virtual int openSocket() = 0;
  /// For constructors of derived classes (openSocket is virtual).
  void openNow();

private:
  void closeSocket();
  std::mutex reopen_mutex_;
  std::atomic<int> fd_{-1};
};

// Fd-level socket helpers of FdCanBus (exposed for tests).
namespace detail
{
BusResult sendRaw(int fd, const struct can_frame& raw, const SendOptions& options,
                  BusCounters& counters);
/// poll + recvmsg with SO_TIMESTAMPNS control message when present. A datagram that is
/// not exactly one can_frame, or has a DLC above 8, gives kMalformed (counted).
BusResult receiveRaw(int fd, Frame& frame, int64_t timeout_ns, BusCounters& counters);
}  // namespace detail

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_FD_CAN_BUS_H
