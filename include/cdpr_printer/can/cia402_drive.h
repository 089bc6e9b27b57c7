// The CiA 402 profile layer of one winch drive (profile velocity): decodes its TPDOs
// (statusword, unwrapped and plausibility-checked position, velocity), runs the fault-reset
// handshake and chooses each controlword, including the escalating stop of a latched
// stop. No threads, no allocation; the winch master runs it under its lock.
#ifndef CDPR_PRINTER_CAN_CIA402_DRIVE_H
#define CDPR_PRINTER_CAN_CIA402_DRIVE_H

#include <cstdint>

#include "cdpr_printer/can/cia402.h"
#include "cdpr_printer/can/frame.h"

namespace cdpr_printer
{
namespace can
{
/// Escalation of a latched stop while the drive does not report standstill.
enum class StopStep : uint8_t
{
  kNone = 0,
  kHalt = 1,            ///< halt bit, zero target: the winch holds the load
  kQuickStop = 2,       ///< CiA 402 quick stop
  kDisableVoltage = 3,  ///< power stage off
};

class Cia402Drive
{
public:
  Cia402Drive(double max_speed_rpm, int encoder_counts_per_turn);

  enum class Sample : uint8_t
  {
    kAccepted,
    kRejected,  ///< wrong length or implausible value (counted)
    kFault,     ///< accepted, and the drive is in fault without a reset under way
  };
  /// TPDO1 (statusword + position) and TPDO2 (velocity), by the layout of kWinchPdos.
  Sample onStatusPosition(const Frame& frame, int64_t now_ns);
  Sample onVelocity(const Frame& frame);

  cia402::State state() const { return state_; }
  uint16_t statusword() const { return statusword_; }
  bool faulted() const
  {
    return state_ == cia402::State::kFault || state_ == cia402::State::kFaultReactionActive;
  }
  int32_t lastCount() const { return last_count_; }
  int64_t totalCounts() const { return total_counts_; }
  double velocityRadS() const { return velocity_rad_s_; }
  uint64_t rejected() const { return rejected_; }

  /// After a reboot the next position restarts the unwrapping.
  void forgetPosition() { have_position_ = false; }
  /// recover(): fault reset now (0 then 0x80, the reset acts on the rising edge) ...
  void requestFaultReset(int64_t now_ns);
  /// ... or once the rebooted drive reports a fault (it may have faulted while it was gone).
  void resetWhenFaulted() { reset_on_start_ = true; }
  /// True when a fault reset timed out with the drive still in fault.
  bool faultResetFailed(int64_t now_ns);

  /// The controlword in normal operation: the fault-reset handshake, else towards operation
  /// enabled (`enable`) or ready to switch on. `from_sync` advances the handshake.
  uint16_t controlword(bool enable, bool from_sync);
  /// The controlword of a latched stop at `step`.
  uint16_t stopControlword(StopStep step) const;
  /// A statusword received at or after `since_ns` shows the motor at rest (speed-zero bit)
  /// or the power stage off.
  bool standstillSince(int64_t since_ns) const;

private:
  double max_speed_rpm_;
  int counts_per_turn_;
  cia402::State state_ = cia402::State::kUnknown;
  uint16_t statusword_ = 0;
  bool have_position_ = false;
  int32_t last_count_ = 0;
  int64_t last_count_ns_ = 0;
  int64_t total_counts_ = 0;
  double velocity_rad_s_ = 0.0;
  uint64_t rejected_ = 0;
  int reset_phase_ = 0;  // 1: send 0, 2: send 0x80, 3: wait for the fault to clear
  bool reset_on_start_ = false;
  int64_t reset_deadline_ns_ = 0;
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_CIA402_DRIVE_H
