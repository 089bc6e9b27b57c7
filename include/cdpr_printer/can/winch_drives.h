// What the rest of the controller sees of the winch drives, independent of the
// protocol (CANopen CiA 402 today: CanopenWinchMaster). Fixed-size types only: a
// CycleState is produced every SYNC period without allocation.
#ifndef CDPR_PRINTER_CAN_WINCH_DRIVES_H
#define CDPR_PRINTER_CAN_WINCH_DRIVES_H

#include <array>
#include <cstdint>
#include <functional>
#include <string>

#include "cdpr_printer/can/canopen.h"
#include "cdpr_printer/can/cia402.h"
#include "cdpr_printer/can/period_stats_accumulator.h"

namespace cdpr_printer
{
namespace can
{
constexpr int kMaxDrives = 8;

/// Where the master is with one drive.
enum class DriveLink : uint8_t
{
  kWaitingBootUp = 0,  ///< NMT reset communication sent, no boot-up yet
  kConfiguring = 1,    ///< SDO configuration in progress
  kStarting = 2,       ///< NMT start sent, waiting for operational
  kOperational = 3,    ///< PDOs running
  kFailed = 4,         ///< configuration failed or the drive was lost; needs recover
};
const char* toString(DriveLink link);

enum class SafetyState : uint8_t
{
  kStarting = 0,  ///< drives booting / configuring
  kReady = 1,     ///< all drives operational, motion not enabled
  kEnabled = 2,   ///< all drives in operation enabled, commands are applied
  kStopped = 3,   ///< a fault stopped every drive; motion only after recover()
};
const char* toString(SafetyState state);

struct DriveStatus
{
  uint8_t node_id = 0;
  DriveLink link = DriveLink::kWaitingBootUp;
  canopen::NmtState nmt = canopen::NmtState::kUnknown;
  cia402::State state = cia402::State::kUnknown;
  uint16_t statusword = 0;
  /// 0x6064 as received (INTEGER32, wraps).
  int32_t encoder_count = 0;
  /// Unwrapped motor angle: accumulated count increments * 2 pi / counts per turn.
  double motor_angle_rad = 0.0;
  /// 0x606C converted to rad/s.
  double velocity_rad_s = 0.0;
  /// Last target velocity sent (0x60FF) in rad/s.
  double commanded_rad_s = 0.0;
  /// The TPDOs of this SYNC arrived (else the values are the last known ones).
  bool fresh = false;
  bool fault = false;
  uint16_t emcy_code = 0;
  uint32_t missed_syncs = 0;
  uint64_t rx_frames = 0;
  uint64_t rejected_samples = 0;  ///< implausible PDO values (corrupted frames)
  /// Latched stop: the drive reported standstill (or power off) since the stop began.
  bool stop_confirmed = false;
  std::array<char, 128> fault_text{};
};

struct CycleState
{
  uint64_t sync_sequence = 0;
  /// Time of the SYNC, ns: CLOCK_REALTIME, or the clock set by setStampClock.
  int64_t sync_stamp_ns = 0;
  /// Every drive is operational and answered this SYNC.
  bool complete = false;
  /// SYNC to the last reply (or to the timeout), s.
  double reply_delay_s = 0.0;
  SafetyState safety = SafetyState::kStarting;
  bool enable_requested = false;
  bool command_timeout = true;
  bool bus_off = false;
  bool bus_error_passive = false;
  std::array<char, 192> stop_reason{};  ///< why kStopped (latched)
  std::array<char, 128> bus_text{};     ///< last bus error frame, decoded
  PeriodStatistics sync_jitter;
  uint64_t tx_frames = 0, rx_frames = 0, rx_error_frames = 0, tx_failures = 0;
  uint64_t rx_malformed = 0;
  uint64_t cycle_overruns = 0;
  /// The master produces its heartbeat (false while a stopped drive cannot be reached).
  bool master_heartbeat = true;
  uint64_t rejected_commands = 0;
  std::array<char, 128> last_rejection{};  ///< why the last command was rejected
  int drive_count = 0;
  std::array<DriveStatus, kMaxDrives> drives{};
};

enum class CommandResult : uint8_t
{
  kAccepted = 0,
  kWrongCount,      ///< not one velocity per drive
  kNonFinite,       ///< NaN or infinite velocity
  kBeyondLimit,     ///< |velocity| above the motor's limit plus the configured margin
  kStampInFuture,   ///< stamped further in the future than the clock tolerance
  kStale,           ///< older than the command timeout
};
const char* toString(CommandResult result);

struct ServiceResult
{
  bool success = false;
  std::string message;
};

class WinchDrives
{
public:
  using CycleCallback = std::function<void(const CycleState&)>;
  virtual ~WinchDrives() = default;
  /// Starts the bus threads (boot and configuration happen in the background).
  virtual void start() = 0;
  virtual void stop() = 0;
  /// Motor velocities in rad/s (count = number of drives), the motion flag and the age of
  /// the command (machine s since its stamp; negative: stamped in the future; 0: unstamped).
  /// A command that is not kAccepted is rejected whole, counted, and the drives hold zero
  /// until a valid one arrives.
  virtual CommandResult setCommand(const double* velocities_rad_s, int count, bool enable,
                                   double age_s = 0.0) = 0;
  virtual ServiceResult enable() = 0;
  virtual ServiceResult disable() = 0;
  virtual ServiceResult recover() = 0;
  /// Called once per SYNC, right after the replies are in (or the reply timeout), from the
  /// receive thread. Set it before start().
  virtual void setCycleCallback(CycleCallback callback) = 0;
  /// The clock a SYNC is stamped with when it goes out (ns), instead of CLOCK_REALTIME: a
  /// simulator's clock, whose time at the SYNC is the time the drives read their encoders.
  /// Called from the SYNC thread; it must not block. Set it before start().
  virtual void setStampClock(std::function<int64_t()> clock) = 0;
  virtual CycleState latest() const = 0;
  virtual std::string realtimeStatus() const = 0;
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_WINCH_DRIVES_H
