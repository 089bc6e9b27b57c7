// The virtual bus itself: relays every frame to every other connected peer, like a
// real bus, and imitates bus faults on request (drop, delay, corrupt, bus-off).
// Only well-formed classic frames go through: a datagram of another size, a DLC above 8,
// an 11-bit frame with more identifier bits, non-zero reserved bytes or an error frame
// from a peer is rejected (counted, logged). Error frames come only from the hub itself.
//
// Control: a second SEQPACKET socket "<path>.ctl" takes one text command per
// packet and answers one line ("ok ..." or "error ..."):
//   drop N [ID]        drop the next N frames (only those with COB-ID ID if given)
//   drop_rate P        drop each frame with probability P (0..1)
//   corrupt N [ID]     invert the data bytes of the next N frames (of COB-ID ID)
//   delay MS           deliver every frame MS milliseconds late (0: off; at most
//                      HubFaults::max_delayed_frames wait, the others are dropped)
//   busoff MS          send a bus-off error frame to every peer, carry nothing for MS,
//                      then send a "restarted" error frame (a controller's bus-off cycle)
//   error_passive      send an error-passive controller error frame to every peer
//   clear              cancel all of the above and drop the frames still delayed
//   stats              "ok peers=.. relayed=.. delivered=.. dropped=.. corrupted=..
//                      delayed=.. queued=.. queue_overflows=.. rejected=.. overflows=..
//                      peers_dropped=.."
#ifndef CDPR_PRINTER_CAN_CAN_HUB_H
#define CDPR_PRINTER_CAN_CAN_HUB_H

#include <atomic>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "cdpr_printer/can/frame.h"

namespace cdpr_printer
{
namespace can
{
struct HubFaults
{
  double drop_rate = 0.0;
  int64_t delay_ns = 0;
  /// Frames waiting in the delay queue at most; beyond, frames are dropped and counted.
  std::size_t max_delayed_frames = 4096;
};

struct HubStats
{
  uint64_t peers = 0;
  uint64_t relayed = 0;  ///< frames received from peers
  uint64_t delivered = 0;
  uint64_t dropped = 0;
  uint64_t corrupted = 0;
  uint64_t delayed = 0;
  uint64_t queued = 0;           ///< frames in the delay queue now
  uint64_t queue_overflows = 0;  ///< dropped because the delay queue was full
  uint64_t rejected = 0;         ///< datagrams from peers that are not one classic frame
  uint64_t peer_overflows = 0;   ///< a peer's receive buffer was full
  uint64_t peers_dropped = 0;    ///< connections closed by the hub or by their peer
};

class CanHub
{
public:
  /// Creates the listening sockets (removes a stale socket file first). Throws BusError.
  CanHub(const std::string& socket_path, const HubFaults& faults = HubFaults(),
         unsigned random_seed = 1);
  ~CanHub();
  CanHub(const CanHub&) = delete;
  CanHub& operator=(const CanHub&) = delete;

  /// Serves until stop() (from another thread or a signal handler: async-signal-safe).
  void run();
  void stop();

  using Log = std::function<void(const std::string&)>;
  /// Where the hub says what it rejects and why it drops a peer (default: stderr). Set it
  /// before run().
  void setLog(Log log) { log_ = std::move(log); }

  /// Executes a control command (the same text as on the control socket).
  std::string command(const std::string& text);
  HubStats stats() const;
  static std::string controlPath(const std::string& socket_path) { return socket_path + ".ctl"; }

private:
  struct Pending
  {
    int64_t due_ns;
    int source_fd;
    struct can_frame raw;
  };
  void acceptPeer(int listen_fd, bool control);
  void handlePeer(int fd);
  void dropPeer(int fd, const std::string& why);
  void reject(int fd, const char* why);
  void handleControl(int fd);
  // The commands' parts (mutex_ held): drop / corrupt N [ID]; drop_rate, delay, busoff with
  // their one value; the stats line.
  std::string countFaultCommand(const std::string& verb, const std::vector<std::string>& args);
  std::string valueFaultCommand(const std::string& verb, const std::vector<std::string>& args);
  std::string statsLine() const;
  void relay(int source_fd, const struct can_frame& raw, int64_t now_ns);
  void deliver(int source_fd, const struct can_frame& raw);
  void broadcast(const struct can_frame& raw);
  void flushDue(int64_t now_ns);

  std::string path_;
  int listen_fd_ = -1;
  int control_fd_ = -1;
  int wake_pipe_[2] = {-1, -1};
  std::atomic<bool> running_{false};
  std::vector<int> peers_;
  std::vector<int> control_peers_;
  std::deque<Pending> pending_;
  Log log_;

  mutable std::mutex mutex_;  // faults and stats (command() may come from other threads)
  HubFaults faults_;
  int drop_next_ = 0;
  int64_t drop_id_ = -1;
  int corrupt_next_ = 0;
  int64_t corrupt_id_ = -1;
  int64_t busoff_until_ns_ = 0;
  bool busoff_active_ = false;
  bool pending_error_passive_ = false;
  bool pending_busoff_ = false;
  HubStats stats_;
  std::mt19937 rng_;
};

/// Sends one control command to a running hub and returns its answer. Throws BusError.
std::string hubControl(const std::string& socket_path, const std::string& command,
                       double timeout_s = 1.0);

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_CAN_HUB_H
