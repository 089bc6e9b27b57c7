// A simulated CiA 402 drive (PBLCB60 controller + PBL60 motor + encoder), ROS-free. Not part
// of the production CAN library: the simulator, the drive simulator tool and tests use it.
//
// The model has no clock of its own: every call takes the current time `now_s`
// (any monotonic time base: wall clock in cdpr_drive_sim, simulated time in the
// plant simulator), so the same drives run in real time or stepped by sim time.
// Frames the drives send go to a caller-supplied sink (the bus, or a test vector).
#ifndef CDPR_PRINTER_SIM_SIMULATED_DRIVE_H
#define CDPR_PRINTER_SIM_SIMULATED_DRIVE_H

#include <array>
#include <cstdint>

#include "cdpr_printer/can/canopen.h"
#include "cdpr_printer/can/frame.h"
#include "cdpr_printer/can/cia402.h"
#include "cdpr_printer/can/cia402_state_machine.h"

namespace cdpr_printer
{
namespace core
{
struct Geometry;
}
namespace sim
{
using can::Frame;
using can::FrameSink;

struct DriveModelParams
{
  /// Motor speed limit (PBL60-118: 4000 rpm), from motor.max_speed_rpm.
  double max_speed_rpm = 4000.0;
  /// First-order velocity loop: d(omega)/dt = (omega_target - omega) / tau.
  double velocity_time_constant_s = 0.02;
  /// Deceleration time constant of quick stop, halt and fault reaction.
  double stop_time_constant_s = 0.01;
  /// Encoder resolution (winch.encoder_counts_per_motor_turn).
  int encoder_counts_per_turn = 4096;
  /// 0x1017 after reset (the drive's own heartbeat period, ms).
  uint16_t default_heartbeat_ms = 100;
  /// 0x6502 bit mask (bit 2 = profile velocity). Without bit 2, writing 0x6060 = 3 aborts.
  uint32_t supported_modes = 1u << 2;
};
/// Speed limit and encoder resolution from the machine configuration.
DriveModelParams driveModelFromGeometry(const core::Geometry& geometry);

enum class InjectedFault : uint8_t
{
  kNone = 0,
  kDriveFault = 1,     ///< over-current: EMCY 0x2310, fault reaction, Fault state
  kSilence = 2,        ///< the drive neither sends nor receives (unplugged CAN cable)
  kHeartbeatLoss = 3,  ///< everything works but the heartbeat is not produced
  kTransmitLoss = 4,   ///< the drive hears and acts but sends nothing (broken transmitter)
};

/// Manufacturer-specific objects of the simulated drive, so that any SDO client
/// (a test, the plant simulator) can inject faults over the bus:
/// 0x2000:00 (UNSIGNED8, rw) InjectedFault to inject now; 0x2001:00 (UNSIGNED32, rw)
/// duration in ms of silence / heartbeat loss / transmit loss (0: until cleared or reset).
constexpr uint16_t kSimFaultObject = 0x2000;
constexpr uint16_t kSimFaultDurationObject = 0x2001;

class SimulatedDrive
{
public:
  SimulatedDrive(uint8_t node_id, const DriveModelParams& params = DriveModelParams());

  uint8_t nodeId() const { return node_id_; }

  /// Power-on at `now_s`: initialisation, boot-up message, NMT pre-operational,
  /// CiA 402 switch on disabled.
  void powerOn(double now_s, const FrameSink& sink);
  /// One received frame (advances the model to now_s first).
  void handleFrame(const Frame& frame, double now_s, const FrameSink& sink);
  /// Integrates the motor to now_s and runs the timers (heartbeat, consumer heartbeat,
  /// fault durations, fault reaction). Calling it with a time <= the last is a no-op.
  void advanceTo(double now_s, const FrameSink& sink);
  /// Same as advanceTo(timeS() + dt_s).
  void step(double dt_s, const FrameSink& sink) { advanceTo(time_s_ + dt_s, sink); }
  /// Time of the model state (the last now_s it was advanced to).
  double timeS() const { return time_s_; }

  // Motor and encoder (what the plant simulator couples to the winch drum).
  double motorAngleRad() const { return angle_rad_; }
  double motorVelocityRadS() const { return omega_rad_s_; }
  /// The velocity the loop currently tracks (0 unless operation enabled), rad/s.
  double loopTargetRadS() const;
  /// 0x6064: counts, wraps as INTEGER32.
  int32_t encoderCount() const;
  /// 0x606C: 0.01 rpm.
  int32_t velocityActualCentiRpm() const;
  int32_t targetVelocityCentiRpm() const { return target_velocity_; }

  can::cia402::State state() const { return machine_.state(); }
  can::canopen::NmtState nmtState() const { return nmt_; }
  uint16_t statusword() const;
  uint16_t errorCode() const { return error_code_; }
  int8_t modeOfOperation() const { return mode_; }
  InjectedFault activeFault() const { return fault_; }

  /// Fault injection. Silence, heartbeat and transmit loss last `duration_s` (<= 0: until
  /// cleared).
  void injectFault(InjectedFault fault, double duration_s, double now_s, const FrameSink& sink);
  /// Ends silence / heartbeat / transmit loss (a drive fault is cleared by a fault reset).
  void clearInjectedFault();

  /// Object dictionary access as an SDO server performs it. Return 0 or an SDO abort code.
  uint32_t readObject(uint16_t index, uint8_t subindex, uint32_t& value, uint8_t& size) const;
  uint32_t writeObject(uint16_t index, uint8_t subindex, uint32_t value, uint8_t size, double now_s,
                       const FrameSink& sink);

private:
  struct Pdo
  {
    uint32_t cob_id = 0x80000000u;
    uint8_t transmission_type = 1;
    uint8_t count = 0;
    std::array<uint32_t, 8> mapping{};
    uint8_t sync_count = 0;
    bool rx_pending = false;
    Frame rx_frame;
    bool valid() const { return (cob_id & 0x80000000u) == 0; }
  };
  void resetCommunication();
  void resetApplication();
  void handleSdo(const can::canopen::SdoMessage& request, double now_s, const FrameSink& sink);
  void handleSync(const FrameSink& sink);
  void applyRpdo(const Pdo& pdo, const Frame& frame, double now_s, const FrameSink& sink);
  void applyControlword(uint16_t controlword);
  void raiseFault(uint16_t error_code, uint8_t error_register, const FrameSink& sink);
  void emit(const Frame& frame, const FrameSink& sink);
  // The object dictionary (drive_object_dictionary.cpp) is a table of these objects.
  friend struct DriveObjects;
  uint32_t writePdoParameter(bool receive, int number, uint8_t subindex, uint32_t value);
  uint32_t writePdoMapping(bool receive, int number, uint8_t subindex, uint32_t value);
  static bool mappable(bool receive, uint32_t entry);
  bool silenced() const { return fault_ == InjectedFault::kSilence; }
  bool mute() const { return silenced() || fault_ == InjectedFault::kTransmitLoss; }

  uint8_t node_id_;
  DriveModelParams params_;
  can::cia402::StateMachine machine_;
  can::canopen::NmtState nmt_ = can::canopen::NmtState::kBootUp;
  bool powered_ = false;
  double time_s_ = 0.0;

  // Objects.
  uint16_t controlword_ = 0;
  int32_t target_velocity_ = 0;  // 0.01 rpm
  int8_t mode_ = 0;              // no mode until the master sets one
  uint16_t error_code_ = 0;
  uint8_t error_register_ = 0;
  uint16_t heartbeat_ms_ = 0;
  uint32_t consumer_heartbeat_ = 0;  // 0x1016:01
  std::array<Pdo, 4> rpdo_{};
  std::array<Pdo, 4> tpdo_{};

  // Motor.
  double angle_rad_ = 0.0;
  double omega_rad_s_ = 0.0;
  bool speed_limited_ = false;

  // Timers.
  double next_heartbeat_s_ = 0.0;
  double consumer_last_s_ = -1.0;  // < 0: not monitoring yet
  InjectedFault fault_ = InjectedFault::kNone;
  double fault_until_s_ = 0.0;
  uint32_t fault_duration_ms_ = 0;
  bool reset_emcy_pending_ = false;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_SIMULATED_DRIVE_H
