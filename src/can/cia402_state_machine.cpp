#include "cdpr_printer/can/cia402_state_machine.h"

namespace cdpr_printer
{
namespace can
{
namespace cia402
{
bool StateMachine::applyControlword(uint16_t controlword)
{
  const Command c = decodeControlword(controlword, last_controlword_);
  last_controlword_ = controlword;
  const State before = state_;
  switch (state_)
  {
    case State::kSwitchOnDisabled:
      if (c == Command::kShutdown)
        state_ = State::kReadyToSwitchOn;  // 2
      break;
    case State::kReadyToSwitchOn:
      if (c == Command::kSwitchOn)
        state_ = State::kSwitchedOn;  // 3
      else if (c == Command::kSwitchOnEnableOperation)
        state_ = State::kOperationEnabled;  // 3+4
      else if (c == Command::kDisableVoltage || c == Command::kQuickStop)
        state_ = State::kSwitchOnDisabled;  // 7
      break;
    case State::kSwitchedOn:
      if (c == Command::kSwitchOnEnableOperation)
        state_ = State::kOperationEnabled;  // 4
      else if (c == Command::kShutdown)
        state_ = State::kReadyToSwitchOn;  // 6
      else if (c == Command::kDisableVoltage || c == Command::kQuickStop)
        state_ = State::kSwitchOnDisabled;  // 10
      break;
    case State::kOperationEnabled:
      if (c == Command::kSwitchOn)
        state_ = State::kSwitchedOn;  // 5 (disable operation)
      else if (c == Command::kShutdown)
        state_ = State::kReadyToSwitchOn;  // 8
      else if (c == Command::kDisableVoltage)
        state_ = State::kSwitchOnDisabled;  // 9
      else if (c == Command::kQuickStop)
        state_ = State::kQuickStopActive;  // 11
      break;
    case State::kQuickStopActive:
      if (c == Command::kDisableVoltage)
        state_ = State::kSwitchOnDisabled;  // 12
      else if (c == Command::kSwitchOnEnableOperation)
        state_ = State::kOperationEnabled;  // 16
      break;
    case State::kFault:
      if (c == Command::kFaultReset)
        state_ = State::kSwitchOnDisabled;  // 15
      break;
    case State::kNotReadyToSwitchOn:
    case State::kFaultReactionActive:
    case State::kUnknown:
      break;
  }
  return state_ != before;
}

}  // namespace cia402
}  // namespace can
}  // namespace cdpr_printer
