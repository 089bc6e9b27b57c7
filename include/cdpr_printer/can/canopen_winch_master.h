// CANopen master for the winch drives: boot-up, SDO configuration, NMT, CiA 402
// profile velocity, SYNC producer, heartbeat monitoring and the safety latch.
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
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/winch_driver_config.h"
#include "cdpr_printer/can/winch_drives.h"

namespace cdpr_printer
{
namespace can
{
/// One step of the SDO configuration of a drive.
struct SdoStep
{
  bool write;
  uint16_t index;
  uint8_t subindex;
  uint32_t value;  ///< written value, or the expected value of a read (under `mask`)
  uint8_t size;
  uint32_t mask;
};
/// The configuration sequence of a drive (see doc/can_protocol.md).
std::vector<SdoStep> makeConfigurationSteps(uint8_t node_id, const WinchDriverConfig& config);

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
  CycleState latest() const override;
  std::string realtimeStatus() const override;
  const WinchDriverConfig& config() const { return config_; }
  /// Age (machine s) beyond which a command no longer counts: command_timeout, kept at least
  /// its real-time wall length when time-scaled (like the loss detection, see lossScale()).
  double commandTimeoutS() const;

private:
  struct Drive
  {
    uint8_t node_id = 0;
    DriveLink link = DriveLink::kWaitingBootUp;
    int64_t link_since_ns = 0;
    std::vector<SdoStep> steps;  // sized at construction
    std::size_t step = 0;
    bool sdo_pending = false;
    int64_t sdo_sent_ns = 0;
    int sdo_attempts = 0;
    canopen::NmtState nmt = canopen::NmtState::kUnknown;
    int64_t last_heartbeat_ns = 0;  // 0: never heard
    bool heartbeat_seen = false;      // since the last (re)boot
    int64_t last_rx_ns = 0;           // any frame
    // Latched stop: 1 halt, 2 quick stop, 3 disable voltage (escalated while unconfirmed).
    int stop_step = 0;
    int64_t stop_step_ns = 0;
    bool stop_confirmed = false;
    uint16_t statusword = 0;
    cia402::State state = cia402::State::kUnknown;
    bool have_position = false;
    int32_t last_count = 0;
    int64_t last_count_ns = 0;
    int64_t total_counts = 0;
    double velocity_rad_s = 0.0;
    double commanded_rad_s = 0.0;
    bool got_tpdo1 = false, got_tpdo2 = false;
    uint32_t missed_syncs = 0;
    uint64_t rx_frames = 0;
    uint64_t rejected = 0;
    uint16_t emcy_code = 0;
    int reset_phase = 0;          // fault reset: 1 = send 0, 2 = send 0x80, then normal
    bool reset_on_start = false;  // restarted by recover(): fault-reset it once operational
    int64_t reset_deadline_ns = 0;
    std::array<char, 128> fault_text{};
  };
  struct OutFrames
  {
    std::array<Frame, 3 * kMaxDrives + 4> frames;
    int count = 0;
    void push(const Frame& f)
    {
      if (count < static_cast<int>(frames.size()))
        frames[count++] = f;
    }
  };

  void syncLoop();
  void receiveLoop();
  /// Machine time (ns): the monotonic clock, run time_scale times faster from construction.
  int64_t nowNs() const;
  /// Factor on the heartbeat timeout and the missed-SYNC limit (>= 1, see time_scale).
  double lossScale() const;
  /// Monotonic (wall) time at which the machine clock reads machine_ns.
  int64_t wallNs(int64_t machine_ns) const;
  void handleFrame(const Frame& frame, int64_t now_ns, OutFrames& out);
  void handleSdoReply(Drive& d, const Frame& frame, int64_t now_ns, OutFrames& out);
  void runTimers(int64_t now_ns, OutFrames& out);
  void sendNextSdo(Drive& d, int64_t now_ns, OutFrames& out);
  void restartBoot(Drive& d, int64_t now_ns, OutFrames& out);
  void latch(const char* format, ...) __attribute__((format(printf, 2, 3)));
  void setDriveFault(Drive& d, const char* format, ...) __attribute__((format(printf, 3, 4)));
  void buildRpdos(int64_t now_ns, OutFrames& out, bool from_sync);
  uint16_t stopControlword(const Drive& d) const;
  bool standstill(const Drive& d) const;
  void superviseStop(int64_t now_ns);
  bool heartbeatAllowed(int64_t now_ns) const;
  void reject(CommandResult result, const char* format, ...) __attribute__((format(printf, 3, 4)));
  /// Closes the open cycle into `out` when all replies are in or its reply time is over
  /// (`force`: now). Returns true if it closed one.
  bool closeCycleIfDue(int64_t now_ns, bool force, CycleState& out);
  void publish(const CycleState& s);
  void fillState(CycleState& s, int64_t now_ns) const;
  void sendAll(const OutFrames& out);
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
  int64_t recovered_ns_ = 0;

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
  std::thread sync_thread_;
  int64_t clock_epoch_ns_ = 0;
  std::thread receive_thread_;
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_CANOPEN_WINCH_MASTER_H
