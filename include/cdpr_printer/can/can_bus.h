// Transport-independent CAN bus. Implementations: SocketCanBus (PF_CAN raw
// socket, real hardware) and UnixCanBus (virtual bus through cdpr_can_hub), both on
// FdCanBus (fd_can_bus.h): one socket carrying the same struct can_frame, so the CANopen
// code above is identical; and MemoryCanBus, in process, for lockstep runs.
#ifndef CDPR_PRINTER_CAN_CAN_BUS_H
#define CDPR_PRINTER_CAN_CAN_BUS_H

#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "cdpr_printer/can/frame.h"

namespace cdpr_printer
{
namespace can
{
/// Opening or configuring a bus failed (message says what and why).
class BusError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

enum class BusStatus
{
  kOk,
  kTimeout,     ///< receive: nothing within the timeout
  kBufferFull,  ///< send: ENOBUFS/EAGAIN persisted through the bounded retries
  kClosed,      ///< peer or hub went away
  kError,       ///< other errno (see BusResult::error_number)
  kMalformed    ///< receive: a datagram that is not one classic CAN frame was dropped
};

struct BusResult
{
  BusStatus status = BusStatus::kOk;
  int error_number = 0;
  bool ok() const { return status == BusStatus::kOk; }
};

const char* toString(BusStatus status);

struct BusCounters
{
  std::atomic<uint64_t> tx_frames{0};
  std::atomic<uint64_t> rx_frames{0};
  std::atomic<uint64_t> rx_error_frames{0};
  std::atomic<uint64_t> tx_retries{0};
  std::atomic<uint64_t> tx_failures{0};
  /// Datagrams dropped on receive: not exactly one can_frame, or DLC > 8.
  std::atomic<uint64_t> rx_malformed{0};
};

struct SendOptions
{
  /// Retries when the socket buffer is full, with `retry_sleep_ns` between them.
  int max_retries = 20;
  int64_t retry_sleep_ns = 50000;
};

class CanBus
{
public:
  virtual ~CanBus() = default;
  /// Non-blocking send; retries ENOBUFS/EAGAIN at most SendOptions::max_retries times.
  /// Thread-safe with respect to receive() and other send() calls.
  virtual BusResult send(const Frame& frame) = 0;
  /// Waits at most timeout_ns (< 0: forever, 0: poll) for one frame.
  virtual BusResult receive(Frame& frame, int64_t timeout_ns) = 0;
  /// Closes and opens again (after a bus-off restart or a lost hub). Throws BusError.
  virtual void reopen() = 0;
  /// URL-like description, e.g. "socketcan://can0".
  virtual std::string describe() const = 0;

  const BusCounters& counters() const { return counters_; }

protected:
  BusCounters counters_;
};

/// Opens a bus from a URL: "socketcan://can0" or "unix:///path/to/hub.sock".
/// `master_of_nodes`: on SocketCAN, receive only what a master needs from these drives
/// (CAN_RAW_FILTER, see makeMasterFilters); empty: everything. Throws BusError with a
/// clear message (unknown scheme, no AF_CAN, no hub...).
std::unique_ptr<CanBus> openBus(const std::string& url,
                                const std::vector<uint8_t>& master_of_nodes = {});

struct BusUrl
{
  enum class Scheme
  {
    kSocketCan,
    kUnix
  } scheme;
  /// Interface name (socketcan) or socket path (unix).
  std::string target;
};
/// Parses and checks a bus URL (throws BusError).
BusUrl parseBusUrl(const std::string& url);

// The clocks of the CAN layer (ns).
namespace detail
{
int64_t realtimeNowNs();
int64_t monotonicNowNs();
}  // namespace detail

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_CAN_BUS_H
