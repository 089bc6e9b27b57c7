// The CANopen master's side of one remote node (CiA 301): NMT boot-up and start, the SDO
// boot configurator (a list of SdoStep with timeouts and retries), the heartbeat consumer
// and EMCY. No threads, no locks, no allocation after construction: the winch master runs
// it under its own lock and reacts to what it reports (a failure text to latch on).
#ifndef CDPR_PRINTER_CAN_REMOTE_NODE_H
#define CDPR_PRINTER_CAN_REMOTE_NODE_H

#include <array>
#include <cstdint>
#include <vector>

#include "cdpr_printer/can/canopen.h"
#include "cdpr_printer/can/frame.h"
#include "cdpr_printer/can/pdo_mapping.h"
#include "cdpr_printer/can/winch_drives.h"

namespace cdpr_printer
{
namespace can
{
/// Frames to send once the lock is released (fixed capacity: nothing allocates per cycle).
struct FrameBatch
{
  std::array<Frame, 3 * kMaxDrives + 4> frames;
  int count = 0;
  void push(const Frame& f)
  {
    if (count < static_cast<int>(frames.size()))
      frames[count++] = f;
  }
};

struct NodeTiming
{
  int64_t boot_timeout_ns = 1000000000;
  int64_t sdo_timeout_ns = 100000000;
  int sdo_retries = 2;
  /// Heartbeat consumer time (already scaled for an accelerated clock).
  int64_t heartbeat_timeout_ns = 350000000;
};

class RemoteNode
{
public:
  RemoteNode(uint8_t node_id, std::vector<SdoStep> steps, const NodeTiming& timing);

  uint8_t id() const { return id_; }
  DriveLink link() const { return link_; }
  canopen::NmtState nmt() const { return nmt_; }
  int64_t lastHeartbeatNs() const { return last_heartbeat_ns_; }  ///< 0: never heard
  int64_t lastRxNs() const { return last_rx_ns_; }
  uint64_t rxFrames() const { return rx_frames_; }
  uint16_t emcyCode() const { return emcy_code_; }
  const std::array<char, 128>& faultText() const { return fault_text_; }
  /// Why the node failed, for the safety latch ("drive 2 heartbeat lost").
  const char* failure() const { return failure_.data(); }

  /// NMT reset communication; the boot-up that answers it starts the configuration.
  void restartBoot(int64_t now_ns, FrameBatch& out);
  /// Every frame from this node (its counters and last-heard time).
  void noteRx(int64_t now_ns);
  /// Heartbeat / boot-up, SDO answer, EMCY. Each returns true when the node just failed
  /// (failure() says why).
  bool onHeartbeat(const Frame& frame, int64_t now_ns, FrameBatch& out);
  bool onSdo(const Frame& frame, int64_t now_ns, FrameBatch& out);
  bool onEmcy(const Frame& frame);
  /// A PDO arrived: PDOs only flow in NMT operational.
  void onPdo();
  /// Boot-up, SDO and start timeouts, heartbeat consumer. True when the node just failed.
  bool runTimers(int64_t now_ns, FrameBatch& out);
  /// The application declares the node lost (e.g. no PDO answer to its SYNCs).
  void fail(const char* fault_text, const char* failure);
  /// recover(): clears the fault text and EMCY code.
  void clearFault();
  void setFaultText(const char* format, ...) __attribute__((format(printf, 2, 3)));

private:
  void sendNextSdo(int64_t now_ns, FrameBatch& out);
  bool configurationFailed();
  void setFailure(const char* format, ...) __attribute__((format(printf, 2, 3)));

  uint8_t id_;
  std::vector<SdoStep> steps_;
  NodeTiming timing_;
  DriveLink link_ = DriveLink::kWaitingBootUp;
  int64_t link_since_ns_ = 0;
  std::size_t step_ = 0;
  bool sdo_pending_ = false;
  int64_t sdo_sent_ns_ = 0;
  int sdo_attempts_ = 0;
  canopen::NmtState nmt_ = canopen::NmtState::kUnknown;
  int64_t last_heartbeat_ns_ = 0;
  bool heartbeat_seen_ = false;  // since the last (re)boot
  int64_t last_rx_ns_ = 0;
  uint64_t rx_frames_ = 0;
  uint16_t emcy_code_ = 0;
  std::array<char, 128> fault_text_{};
  std::array<char, 192> failure_{};
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_REMOTE_NODE_H
