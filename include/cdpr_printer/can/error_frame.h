// Decoding of SocketCAN error frames (linux/can/error.h) into readable faults.
#ifndef CDPR_PRINTER_CAN_ERROR_FRAME_H
#define CDPR_PRINTER_CAN_ERROR_FRAME_H

#include <linux/can/error.h>

#include <cstdint>
#include <string>

#include "cdpr_printer/can/frame.h"

namespace cdpr_printer
{
namespace can
{
struct BusErrorInfo
{
  /// Error classes (CAN_ERR_* of the identifier).
  uint32_t classes = 0;
  bool bus_off = false;
  bool error_passive = false;  ///< RX or TX error passive
  bool error_warning = false;  ///< RX or TX warning level
  bool no_ack = false;
  bool tx_timeout = false;
  bool lost_arbitration = false;
  bool controller_overflow = false;  ///< RX/TX buffer overflow in the controller
  bool protocol_violation = false;
  bool transceiver = false;
  bool restarted = false;  ///< controller restarted after bus-off
  bool back_to_active = false;
  uint8_t tx_error_count = 0;
  uint8_t rx_error_count = 0;
  /// e.g. "bus-off; controller: TX error passive; tx_err=128 rx_err=0". Allocates (rare path).
  std::string text;
  /// Conditions that stop the winches (bus-off).
  bool fatal() const { return bus_off; }
};

/// Decodes an error frame (frame.error must be true; otherwise returns classes = 0,
/// text "not an error frame").
BusErrorInfo decodeErrorFrame(const Frame& frame);

/// The error-frame mask the master subscribes to (CAN_RAW_ERR_FILTER): everything that
/// matters for safety or diagnosis, without lost-arbitration noise.
can_err_mask_t masterErrorMask();

/// An error frame as a controller would report it (used by the hub to imitate faults).
Frame makeBusOffErrorFrame();
Frame makeRestartedErrorFrame();
Frame makeErrorPassiveFrame(uint8_t tx_errors, uint8_t rx_errors);

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_ERROR_FRAME_H
