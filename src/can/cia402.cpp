#include "cdpr_printer/can/cia402.h"

namespace cdpr_printer
{
namespace can
{
namespace cia402
{
const char* toString(State state)
{
  switch (state)
  {
    case State::kUnknown:
      return "unknown";
    case State::kNotReadyToSwitchOn:
      return "not ready to switch on";
    case State::kSwitchOnDisabled:
      return "switch on disabled";
    case State::kReadyToSwitchOn:
      return "ready to switch on";
    case State::kSwitchedOn:
      return "switched on";
    case State::kOperationEnabled:
      return "operation enabled";
    case State::kQuickStopActive:
      return "quick stop active";
    case State::kFaultReactionActive:
      return "fault reaction active";
    case State::kFault:
      return "fault";
  }
  return "invalid";
}

State decodeStatusword(uint16_t sw)
{
  if ((sw & 0x4F) == 0x00)
    return State::kNotReadyToSwitchOn;
  if ((sw & 0x4F) == 0x40)
    return State::kSwitchOnDisabled;
  if ((sw & 0x6F) == 0x21)
    return State::kReadyToSwitchOn;
  if ((sw & 0x6F) == 0x23)
    return State::kSwitchedOn;
  if ((sw & 0x6F) == 0x27)
    return State::kOperationEnabled;
  if ((sw & 0x6F) == 0x07)
    return State::kQuickStopActive;
  if ((sw & 0x4F) == 0x0F)
    return State::kFaultReactionActive;
  if ((sw & 0x4F) == 0x08)
    return State::kFault;
  return State::kUnknown;
}

uint16_t statusBits(State state)
{
  switch (state)
  {
    case State::kNotReadyToSwitchOn:
      return 0x0000;
    case State::kSwitchOnDisabled:
      return 0x0040;
    case State::kReadyToSwitchOn:
      return 0x0021;
    case State::kSwitchedOn:
      return 0x0023;
    case State::kOperationEnabled:
      return 0x0027;
    case State::kQuickStopActive:
      return 0x0007;
    case State::kFaultReactionActive:
      return 0x000F;
    case State::kFault:
      return 0x0008;
    case State::kUnknown:
      break;
  }
  return 0x0000;
}

Command decodeControlword(uint16_t cw, uint16_t previous)
{
  // Fault reset acts on the rising edge of bit 7 and has priority.
  if ((cw & kCwFaultReset) && !(previous & kCwFaultReset))
    return Command::kFaultReset;
  if ((cw & 0x82) == 0x00)
    return Command::kDisableVoltage;
  if ((cw & 0x86) == 0x02)
    return Command::kQuickStop;
  if ((cw & 0x87) == 0x06)
    return Command::kShutdown;
  if ((cw & 0x8F) == 0x07)
    return Command::kSwitchOn;  // also "disable operation"
  if ((cw & 0x8F) == 0x0F)
    return Command::kSwitchOnEnableOperation;
  return Command::kNone;
}

uint16_t nextControlword(State state, bool enable, bool fault_reset)
{
  switch (state)
  {
    case State::kFault:
      return fault_reset ? kCmdFaultReset : kCmdDisableVoltage;
    case State::kFaultReactionActive:
    case State::kNotReadyToSwitchOn:
    case State::kUnknown:
      return kCmdDisableVoltage;
    case State::kSwitchOnDisabled:
      return kCmdShutdown;
    case State::kReadyToSwitchOn:
      return enable ? kCmdSwitchOn : kCmdShutdown;
    case State::kSwitchedOn:
      return enable ? kCmdEnableOperation : kCmdShutdown;
    case State::kOperationEnabled:
      return enable ? kCmdEnableOperation : kCmdShutdown;
    case State::kQuickStopActive:
      return kCmdDisableVoltage;
  }
  return kCmdDisableVoltage;
}

}  // namespace cia402
}  // namespace can
}  // namespace cdpr_printer
