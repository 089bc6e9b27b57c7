// The device side of CiA 402: the power state machine of a drive, driven by controlwords
// (used by the simulated drives).
#ifndef CDPR_PRINTER_CAN_CIA402_STATE_MACHINE_H
#define CDPR_PRINTER_CAN_CIA402_STATE_MACHINE_H

#include <cstdint>

#include "cdpr_printer/can/cia402.h"

namespace cdpr_printer
{
namespace can
{
namespace cia402
{
/// Device side: the power state machine of a drive (CiA 402 figure 7).
class StateMachine
{
public:
  State state() const { return state_; }
  /// Transition 0+1: power-on initialisation done.
  void powerOn() { state_ = State::kSwitchOnDisabled; }
  /// Applies a controlword (transitions 2..12, 15, 16). Returns true if the state changed.
  bool applyControlword(uint16_t controlword);
  /// Transition 13: a fault occurred (any state).
  void fault() { state_ = State::kFaultReactionActive; }
  /// Transition 14: the fault reaction finished (motor stopped).
  void faultReactionDone()
  {
    if (state_ == State::kFaultReactionActive)
    {
      state_ = State::kFault;
    }
  }
  /// Called at reset/boot.
  void reset()
  {
    state_ = State::kNotReadyToSwitchOn;
    last_controlword_ = 0;
  }
  bool powerStageOn() const
  {
    return state_ == State::kOperationEnabled || state_ == State::kQuickStopActive ||
           state_ == State::kFaultReactionActive;
  }

private:
  State state_ = State::kNotReadyToSwitchOn;
  uint16_t last_controlword_ = 0;
};

}  // namespace cia402
}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_CIA402_STATE_MACHINE_H
