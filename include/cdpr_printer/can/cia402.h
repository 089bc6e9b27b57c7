// CiA 402 drive profile: statusword decoding, controlword commands and the master's next
// command (the device's state machine, for the simulated drives: cia402_state_machine.h).
#ifndef CDPR_PRINTER_CAN_CIA402_H
#define CDPR_PRINTER_CAN_CIA402_H

#include <cmath>
#include <cstdint>

namespace cdpr_printer
{
namespace can
{
namespace cia402
{
// Object indices used by this project (CiA 402 part 2).
constexpr uint16_t kErrorCode = 0x603F;
constexpr uint16_t kControlword = 0x6040;
constexpr uint16_t kStatusword = 0x6041;
constexpr uint16_t kModesOfOperation = 0x6060;
constexpr uint16_t kModesOfOperationDisplay = 0x6061;
constexpr uint16_t kPositionActual = 0x6064;
constexpr uint16_t kVelocityActual = 0x606C;
constexpr uint16_t kTargetVelocity = 0x60FF;
constexpr uint16_t kSupportedDriveModes = 0x6502;
constexpr int8_t kModeProfileVelocity = 3;

enum class State : uint8_t
{
  kUnknown = 0,
  kNotReadyToSwitchOn = 1,
  kSwitchOnDisabled = 2,
  kReadyToSwitchOn = 3,
  kSwitchedOn = 4,
  kOperationEnabled = 5,
  kQuickStopActive = 6,
  kFaultReactionActive = 7,
  kFault = 8
};
const char* toString(State state);

/// Statusword bits.
constexpr uint16_t kSwReadyToSwitchOn = 1u << 0;
constexpr uint16_t kSwSwitchedOn = 1u << 1;
constexpr uint16_t kSwOperationEnabled = 1u << 2;
constexpr uint16_t kSwFault = 1u << 3;
constexpr uint16_t kSwVoltageEnabled = 1u << 4;
constexpr uint16_t kSwQuickStop = 1u << 5;
constexpr uint16_t kSwSwitchOnDisabled = 1u << 6;
constexpr uint16_t kSwWarning = 1u << 7;
constexpr uint16_t kSwRemote = 1u << 9;
constexpr uint16_t kSwTargetReached = 1u << 10;
constexpr uint16_t kSwInternalLimit = 1u << 11;
constexpr uint16_t kSwSpeedZero = 1u << 12;  ///< profile velocity mode: speed = 0

/// Device state from a statusword (CiA 402 table 30).
State decodeStatusword(uint16_t statusword);
/// The state bits of a statusword for `state` (other bits zero).
uint16_t statusBits(State state);

/// Controlword bits and commands (CiA 402 table 26).
constexpr uint16_t kCwSwitchOn = 1u << 0;
constexpr uint16_t kCwEnableVoltage = 1u << 1;
constexpr uint16_t kCwQuickStop = 1u << 2;  ///< active low
constexpr uint16_t kCwEnableOperation = 1u << 3;
constexpr uint16_t kCwFaultReset = 1u << 7;
constexpr uint16_t kCwHalt = 1u << 8;
constexpr uint16_t kCmdShutdown = 0x0006;
constexpr uint16_t kCmdSwitchOn = 0x0007;
constexpr uint16_t kCmdDisableVoltage = 0x0000;
constexpr uint16_t kCmdQuickStop = 0x0002;
constexpr uint16_t kCmdDisableOperation = 0x0007;
constexpr uint16_t kCmdEnableOperation = 0x000F;
constexpr uint16_t kCmdFaultReset = 0x0080;

enum class Command : uint8_t
{
  kNone,  ///< no recognised command (keeps the state)
  kShutdown,
  kSwitchOn,
  kSwitchOnEnableOperation,  ///< 0x0F: switch on + enable operation
  kDisableVoltage,
  kQuickStop,
  kDisableOperation,
  kEnableOperation,
  kFaultReset
};
/// Command of a controlword; `previous` detects the fault-reset rising edge.
Command decodeControlword(uint16_t controlword, uint16_t previous);

/// Master side: the controlword that moves a drive in `state` towards operation
/// enabled (`enable` true) or ready-to-switch-on (`enable` false). In Fault it
/// returns 0 unless `fault_reset` (then the reset bit, to be preceded by a 0 for the edge).
uint16_t nextControlword(State state, bool enable, bool fault_reset);

// Unit conversions of the bus values (this project's drive units).
constexpr double kPi = 3.14159265358979323846;
/// rad/s of the motor shaft -> 0.01 rpm (INTEGER32 of 0x60FF/0x606C), rounded.
inline int32_t radPerSecToCentiRpm(double rad_s)
{
  return static_cast<int32_t>(std::lround(rad_s * 60.0 / (2.0 * kPi) * 100.0));
}
inline double centiRpmToRadPerSec(int32_t centi_rpm)
{
  return static_cast<double>(centi_rpm) * 0.01 * 2.0 * kPi / 60.0;
}

}  // namespace cia402
}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_CIA402_H
