#include "cdpr_printer/can/error_frame.h"

#include <cstdio>

namespace cdpr_printer
{
namespace can
{
namespace
{
void append(std::string& text, const char* part)
{
  if (!text.empty())
  {
    text += "; ";
  }
  text += part;
}

const char* protocolType(uint8_t type)
{
  if (type & CAN_ERR_PROT_BIT)
    return "single bit error";
  if (type & CAN_ERR_PROT_FORM)
    return "frame format error";
  if (type & CAN_ERR_PROT_STUFF)
    return "bit stuffing error";
  if (type & CAN_ERR_PROT_BIT0)
    return "unable to send dominant bit";
  if (type & CAN_ERR_PROT_BIT1)
    return "unable to send recessive bit";
  if (type & CAN_ERR_PROT_OVERLOAD)
    return "bus overload";
  if (type & CAN_ERR_PROT_ACTIVE)
    return "active error announcement";
  if (type & CAN_ERR_PROT_TX)
    return "error while transmitting";
  return "unspecified";
}

/// The controller status byte (data[1]) of a CAN_ERR_CRTL frame.
void decodeControllerStatus(uint8_t s, BusErrorInfo& info)
{
  if (s & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW))
  {
    info.controller_overflow = true;
    append(info.text, (s & CAN_ERR_CRTL_RX_OVERFLOW) ? "controller: RX buffer overflow"
                                                     : "controller: TX buffer overflow");
  }
  if (s & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING))
  {
    info.error_warning = true;
    append(info.text, (s & CAN_ERR_CRTL_TX_WARNING) ? "controller: TX error warning"
                                                    : "controller: RX error warning");
  }
  if (s & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE))
  {
    info.error_passive = true;
    append(info.text, (s & CAN_ERR_CRTL_TX_PASSIVE) ? "controller: TX error passive"
                                                    : "controller: RX error passive");
  }
  if (s & CAN_ERR_CRTL_ACTIVE)
  {
    info.back_to_active = true;
    append(info.text, "controller: back to error active");
  }
  if (s == CAN_ERR_CRTL_UNSPEC)
  {
    append(info.text, "controller problem (unspecified)");
  }
}
}  // namespace

BusErrorInfo decodeErrorFrame(const Frame& frame)
{
  BusErrorInfo info;
  if (!frame.error)
  {
    info.text = "not an error frame";
    return info;
  }
  info.classes = frame.id & CAN_ERR_MASK;
  const auto& d = frame.data;
  const uint32_t c = info.classes;
  if (c & CAN_ERR_BUSOFF)
  {
    info.bus_off = true;
    append(info.text, "bus-off");
  }
  if (c & CAN_ERR_TX_TIMEOUT)
  {
    info.tx_timeout = true;
    append(info.text, "TX timeout");
  }
  if (c & CAN_ERR_LOSTARB)
  {
    info.lost_arbitration = true;
    char part[48];
    std::snprintf(part, sizeof(part), "lost arbitration at bit %u", d[0]);
    append(info.text, part);
  }
  if (c & CAN_ERR_CRTL)
  {
    decodeControllerStatus(d[1], info);
  }
  if (c & CAN_ERR_PROT)
  {
    info.protocol_violation = true;
    char part[80];
    std::snprintf(part, sizeof(part), "protocol violation: %s (location 0x%02X)",
                  protocolType(d[2]), d[3]);
    append(info.text, part);
  }
  if (c & CAN_ERR_TRX)
  {
    info.transceiver = true;
    char part[48];
    std::snprintf(part, sizeof(part), "transceiver status 0x%02X", d[4]);
    append(info.text, part);
  }
  if (c & CAN_ERR_ACK)
  {
    info.no_ack = true;
    append(info.text, "no ACK on transmission (no other node on the bus?)");
  }
  if (c & CAN_ERR_BUSERROR)
  {
    append(info.text, "bus error");
  }
  if (c & CAN_ERR_RESTARTED)
  {
    info.restarted = true;
    append(info.text, "controller restarted");
  }
  info.tx_error_count = d[6];
  info.rx_error_count = d[7];
  if (frame.dlc >= 8 && (d[6] != 0 || d[7] != 0))
  {
    char part[40];
    std::snprintf(part, sizeof(part), "tx_err=%u rx_err=%u", d[6], d[7]);
    append(info.text, part);
  }
  if (info.text.empty())
  {
    append(info.text, "error frame without known class");
  }
  return info;
}

can_err_mask_t masterErrorMask()
{
  return CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK |
         CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
}

Frame makeBusOffErrorFrame()
{
  Frame f;
  f.error = true;
  f.id = CAN_ERR_BUSOFF;
  f.dlc = 8;
  return f;
}

Frame makeRestartedErrorFrame()
{
  Frame f;
  f.error = true;
  f.id = CAN_ERR_RESTARTED;
  f.dlc = 8;
  return f;
}

Frame makeErrorPassiveFrame(uint8_t tx_errors, uint8_t rx_errors)
{
  Frame f;
  f.error = true;
  f.id = CAN_ERR_CRTL;
  f.dlc = 8;
  f.data[1] = tx_errors >= 128 ? CAN_ERR_CRTL_TX_PASSIVE : CAN_ERR_CRTL_RX_PASSIVE;
  f.data[6] = tx_errors;
  f.data[7] = rx_errors;
  return f;
}

}  // namespace can
}  // namespace cdpr_printer
