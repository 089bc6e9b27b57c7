// The winch application on CANopen, layered as ros_canopen is: the bus (CanBus) -> the
// CANopen master (SYNC and heartbeat producer here; per drive a RemoteNode: NMT, heartbeat
// consumer, SDO boot configurator, EMCY) -> the CiA 402 profile (Cia402Drive: process data
// of the PdoMap table, controlwords) -> this class: cycles, commands and the safety latch.
//
// Threads: a SYNC thread (absolute deadlines, optional SCHED_FIFO) sends SYNC then
// the RPDOs; a receive thread handles every frame, runs the per-drive boot and SDO
// sequence, checks timeouts and calls the cycle callback. Commands also go out
// immediately (event-driven RPDOs, transmission type 255) to cut latency. A cycle the
// receive thread has not closed by the next SYNC is closed and published by the SYNC
// thread, so that the state keeps its rate whatever happens to the bus.
//
// Safety latch: any stop brings every drive that hears the bus to zero (halt, then quick
// stop, then disable voltage while it does not confirm standstill) and clears the enable
// request; while a stopped drive cannot be reached, the master's heartbeat stops so that
// the drive's own consumer watchdog (0x1016) stops it.
#ifndef CDPR_PRINTER_CAN_CANOPEN_WINCH_MASTER_H
#define CDPR_PRINTER_CAN_CANOPEN_WINCH_MASTER_H

#include <atomic>
#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/remote_node.h"
#include "cdpr_printer/can/cia402_drive.h"
#include "cdpr_printer/can/pdo_mapping.h"
#include "cdpr_printer/can/sync_pacer.h"
#include "cdpr_printer/can/winch_driver_config.h"
#include "cdpr_printer/can/winch_drives.h"

namespace cdpr_printer
{
namespace can
{
class CanopenWinchMaster : public WinchDrives
{
public:
  /// Takes the bus; validates the config (core::ConfigError).
  CanopenWinchMaster(const WinchDriverConfig& config, std::unique_ptr<CanBus> bus);
  ~CanopenWinchMaster() override;

  void start() override;
  void stop() override;
  CommandResult setCommand(const double* velocities_rad_s, int count, bool enable,
                           double age_s = 0.0) override;
  ServiceResult enable() override;
  ServiceResult disable() override;
  ServiceResult recover() override;
  void setCycleCallback(CycleCallback callback) override;
  void setStampClock(std::function<int64_t()> clock) override { stamp_clock_ = std::move(clock); }
  CycleState latest() const override;
  std::string realtimeStatus() const override;

  /// Lockstep use (a simulator in the same process steps the master): instead of start(),
  /// no thread is started and `clock_ns` is the machine clock (ns). The caller then runs
  /// the cycle itself: syncNow() at each SYNC time, pollNow() whenever frames may be in.
  void startStepped(std::function<int64_t()> clock_ns);
  /// One SYNC at the clock's now: what the SYNC thread does at its deadline.
  void syncNow();
  /// Handles every frame waiting on the bus, runs the timers and closes the cycle when due
  /// (its state goes to the cycle callback): what the receive thread does. Returns the
  /// frames handled.
  int pollNow();
  /// Age (machine s) beyond which a command no longer counts: command_timeout, kept at least
  /// its real-time wall length when time-scaled (like the loss detection, see lossScale()).
  double commandTimeoutS() const;

  /// Paced (config.paced): the pacer, for the caller to add its consumers (the clock, the
  /// state) and report them; nullptr otherwise. The master itself reports the drives (all
  /// operational drives answered a SYNC) and the commands (a motion command received).
  SyncPacer* pacer() { return pacer_.get(); }
  PaceStatistics paceStatistics() const;
  /// The newest SYNC sent (its sequence; 0 before the first).
  uint64_t syncSequence() const;

private:
  struct Drive
  {
    Drive(uint8_t id, std::vector<SdoStep> steps, const NodeTiming& timing,
          const WinchDriverConfig& config)
      : node(id, std::move(steps), timing)
      , profile(config.max_speed_rpm, config.encoder_counts_per_turn)
    {
    }
    RemoteNode node;      // CANopen layer
    Cia402Drive profile;  // CiA 402 layer
    double commanded_rad_s = 0.0;
    bool got_tpdo1 = false, got_tpdo2 = false;
    uint32_t missed_syncs = 0;
    StopStep stop_step = StopStep::kNone;
    int64_t stop_step_ns = 0;
    bool stop_confirmed = false;
  };

  void syncLoop();
  /// Paced: a SYNC when the pacer says so; the machine clock is the SYNC count.
  void syncLoopPaced();
  void receiveLoop();
  /// One SYNC cycle at machine time `wake` (deadline: when it was due): what the SYNC thread
  /// does at each deadline, called directly in stepped mode.
  void syncCycle(int64_t wake, int64_t deadline);
  /// One receive of at most timeout_ns and what follows it (timers, the cycle's close): the
  /// receive thread's loop body, called directly in stepped mode; false on a timeout.
  bool receiveOnce(int64_t timeout_ns);
  /// Seconds to nanoseconds, rounded.
  static int64_t toNs(double s) { return static_cast<int64_t>(std::llround(s * 1e9)); }
  /// Machine time (ns): the monotonic clock, run time_scale times faster from construction.
  int64_t nowNs() const;
  /// The motors' speed limit (rad/s): motor.max_speed_rpm.
  double maxSpeedRadS() const;
  /// Factor on the heartbeat timeout and the missed-SYNC limit (>= 1, see time_scale).
  double lossScale() const;
  /// Monotonic (wall) time at which the machine clock reads machine_ns.
  int64_t wallNs(int64_t machine_ns) const;
  void handleFrame(const Frame& frame, int64_t now_ns, FrameBatch& out);
  /// A controller's error frame: bus-off latches, a restart asks for a reopen.
  void handleErrorFrame(const Frame& frame);
  /// NMT error control, SDO and EMCY of drive d; false when the frame is none of these.
  bool handleNodeService(Drive& d, const Frame& frame, int64_t now_ns, FrameBatch& out);
  /// The drive's TPDOs (status and position, velocity): samples and the cycle's replies.
  void handleProcessData(Drive& d, const Frame& frame, int64_t now_ns);
  void runTimers(int64_t now_ns, FrameBatch& out);
  void restartBoot(Drive& d, int64_t now_ns, FrameBatch& out);
  /// Every drive from its boot-up (start, startStepped).
  void bootAll(FrameBatch& out);
  void latch(const char* format, ...) __attribute__((format(printf, 2, 3)));
  void buildRpdos(int64_t now_ns, FrameBatch& out, bool from_sync);
  void superviseStop(int64_t now_ns);
  bool heartbeatAllowed(int64_t now_ns) const;
  /// Paced: a motion command is the controller keeping up; a rest command withdraws it.
  void reportCommand(const double* velocities_rad_s, int count, bool enable);
  void reject(CommandResult result, const char* format, ...) __attribute__((format(printf, 3, 4)));
  /// Closes the open cycle into `out` when all replies are in or its reply time is over
  /// (`force`: now). Returns true if it closed one.
  bool closeCycleIfDue(int64_t now_ns, bool force, CycleState& out);
  void publish(const CycleState& s);
  void fillState(CycleState& s) const;
  void sendAll(const FrameBatch& out);
  Drive* findDrive(uint8_t node_id);

  WinchDriverConfig config_;
  std::unique_ptr<CanBus> bus_;
  mutable std::mutex mutex_;
  std::vector<Drive> drives_;

  // Command.
  std::array<double, kMaxDrives> command_rad_s_{};
  bool command_enable_ = false;
  int64_t command_ns_ = 0;
  bool have_command_ = false;
  bool enable_requested_ = false;
  /// Commands older than this are not obeyed (set at a recover and at an enable).
  int64_t commands_valid_from_ns_ = 0;

  uint64_t rejected_commands_ = 0;
  std::array<char, 128> last_rejection_{};

  // Safety latch.
  bool latched_ = false;
  int64_t latched_ns_ = 0;
  bool master_heartbeat_ = true;
  std::array<char, 192> stop_reason_{};
  bool bus_off_ = false;
  bool bus_error_passive_ = false;
  std::array<char, 128> bus_text_{};
  int64_t bus_closed_since_ns_ = 0;
  bool reopen_requested_ = false;

  // Cycle.
  bool cycle_open_ = false;
  uint64_t sync_sequence_ = 0;
  int64_t sync_mono_ns_ = 0;
  int64_t sync_real_ns_ = 0;
  std::function<int64_t()> stamp_clock_;
  bool rpdo_command_valid_ = false;  // the last RPDOs carried a valid command
  int64_t last_reply_ns_ = 0;
  uint64_t cycle_overruns_ = 0;
  PeriodStatsAccumulator jitter_;
  CycleState latest_;
  CycleState publish_rx_;    // filled by the receive thread
  CycleState publish_sync_;  // filled by the SYNC thread when the receive thread is late
  std::mutex callback_mutex_;
  CycleCallback callback_;
  std::string realtime_status_;

  std::atomic<bool> running_{false};
  std::function<int64_t()> stepped_clock_;
  // SYNC cycle bookkeeping (the SYNC thread, or syncNow()).
  int64_t next_heartbeat_ns_ = -1;
  int64_t previous_sync_ns_ = 0;
  int64_t last_reopen_try_ns_ = 0;
  std::thread sync_thread_;
  int64_t clock_epoch_ns_ = 0;
  std::thread receive_thread_;
  // Paced mode.
  std::unique_ptr<SyncPacer> pacer_;
  int drives_consumer_ = -1;
  int command_consumer_ = -1;
  std::atomic<uint64_t> paced_syncs_{0};
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_CANOPEN_WINCH_MASTER_H
