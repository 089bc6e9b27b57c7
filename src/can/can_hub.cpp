// The hub's relay: peer connections, the check of every frame they send, the faults imitated
// on the way (drop, corrupt, delay, bus-off) and the delay queue.
#include "cdpr_printer/can/can_hub.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/error_frame.h"

namespace cdpr_printer
{
namespace can
{
namespace
{
int listenOn(const std::string& path)
{
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path.size() >= sizeof(addr.sun_path))
  {
    throw BusError("hub: socket path too long: " + path);
  }
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0)
  {
    throw BusError("hub: socket(AF_UNIX, SOCK_SEQPACKET): " + std::string(std::strerror(errno)));
  }
  ::unlink(path.c_str());  // a stale socket file of a previous run
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0 || ::listen(fd, 16) < 0)
  {
    const int err = errno;
    ::close(fd);
    throw BusError("hub: cannot listen on " + path + ": " + std::strerror(err));
  }
  return fd;
}

/// Why `n` bytes received from a peer are not one well-formed classic CAN frame; nullptr
/// when they are. `detail` receives the offending value.
const char* malformed(const struct can_frame& raw, ssize_t n, char* detail, std::size_t size)
{
  if (n != static_cast<ssize_t>(sizeof(raw)))
  {
    std::snprintf(detail, size, "%zd bytes", n);
    return "a datagram that is not one 16-byte can_frame";
  }
  if ((raw.can_id & CAN_ERR_FLAG) != 0)
  {
    std::snprintf(detail, size, "class 0x%X", raw.can_id & CAN_ERR_MASK);
    return "an error frame from a peer (only the hub's busoff command makes them)";
  }
  if (raw.can_dlc > CAN_MAX_DLEN)
  {
    std::snprintf(detail, size, "DLC %u", raw.can_dlc);
    return "a DLC above 8";
  }
  if ((raw.can_id & CAN_EFF_FLAG) == 0 && (raw.can_id & CAN_EFF_MASK) > CAN_SFF_MASK)
  {
    std::snprintf(detail, size, "ID 0x%X", raw.can_id & CAN_EFF_MASK);
    return "an 11-bit frame with a wider identifier";
  }
  const uint8_t* bytes = reinterpret_cast<const uint8_t*>(&raw);
  if (bytes[5] != 0 || bytes[6] != 0 || bytes[7] != 0)
  {
    std::snprintf(detail, size, "%02X %02X %02X", bytes[5], bytes[6], bytes[7]);
    return "non-zero reserved bytes";
  }
  return nullptr;
}
}  // namespace

CanHub::CanHub(const std::string& socket_path, const HubFaults& faults, unsigned random_seed)
  : path_(socket_path)
  , log_([](const std::string& line) { std::fprintf(stderr, "cdpr_can_hub: %s\n", line.c_str()); })
  , faults_(faults)
  , rng_(random_seed)
{
  listen_fd_ = listenOn(path_);
  try
  {
    control_fd_ = listenOn(controlPath(path_));
  }
  catch (...)
  {
    ::close(listen_fd_);
    ::unlink(path_.c_str());
    throw;
  }
  if (::pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) < 0)
  {
    throw BusError("hub: pipe: " + std::string(std::strerror(errno)));
  }
}

CanHub::~CanHub()
{
  for (int fd : peers_)
  {
    ::close(fd);
  }
  for (int fd : control_peers_)
  {
    ::close(fd);
  }
  ::close(listen_fd_);
  ::close(control_fd_);
  ::close(wake_pipe_[0]);
  ::close(wake_pipe_[1]);
  ::unlink(path_.c_str());
  ::unlink(controlPath(path_).c_str());
}

void CanHub::stop()
{
  running_ = false;
  const char c = 'x';
  // write() is async-signal-safe: stop() may be called from a signal handler.
  [[maybe_unused]] ssize_t n = ::write(wake_pipe_[1], &c, 1);
}

void CanHub::run()
{
  running_ = true;
  std::vector<pollfd> fds;
  while (running_)
  {
    fds.clear();
    fds.push_back({wake_pipe_[0], POLLIN, 0});
    fds.push_back({listen_fd_, POLLIN, 0});
    fds.push_back({control_fd_, POLLIN, 0});
    for (int fd : peers_)
    {
      fds.push_back({fd, POLLIN, 0});
    }
    const std::size_t first_control = fds.size();
    for (int fd : control_peers_)
    {
      fds.push_back({fd, POLLIN, 0});
    }
    int timeout_ms = 100;
    const int64_t now = detail::monotonicNowNs();
    {
      std::lock_guard<std::mutex> lock(mutex_);
      int64_t next_due = INT64_MAX;
      if (!pending_.empty())
      {
        next_due = pending_.front().due_ns;
      }
      if (busoff_active_)
      {
        next_due = std::min(next_due, busoff_until_ns_);
      }
      if (pending_busoff_ || pending_error_passive_)
      {
        next_due = now;
      }
      if (next_due != INT64_MAX)
      {
        timeout_ms = static_cast<int>(std::max<int64_t>(0, (next_due - now + 999999) / 1000000));
        timeout_ms = std::min(timeout_ms, 100);
      }
    }
    const int rc = ::poll(fds.data(), fds.size(), timeout_ms);
    if (rc < 0 && errno != EINTR)
    {
      break;
    }
    if (!running_)
    {
      break;
    }
    if (rc > 0)
    {
      if (fds[0].revents & POLLIN)
      {
        char buf[16];
        while (::read(wake_pipe_[0], buf, sizeof(buf)) > 0)
        {
        }
      }
      if (fds[1].revents & POLLIN)
      {
        acceptPeer(listen_fd_, false);
      }
      if (fds[2].revents & POLLIN)
      {
        acceptPeer(control_fd_, true);
      }
      for (std::size_t i = 3; i < first_control; ++i)
      {
        if (fds[i].revents & (POLLIN | POLLHUP | POLLERR))
        {
          handlePeer(fds[i].fd);
        }
      }
      for (std::size_t i = first_control; i < fds.size(); ++i)
      {
        if (fds[i].revents & (POLLIN | POLLHUP | POLLERR))
        {
          handleControl(fds[i].fd);
        }
      }
    }
    flushDue(detail::monotonicNowNs());
  }
}

void CanHub::acceptPeer(int listen_fd, bool control)
{
  const int fd = ::accept4(listen_fd, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
  if (fd < 0)
  {
    return;
  }
  if (control)
  {
    control_peers_.push_back(fd);
    return;
  }
  // A bigger send buffer per peer absorbs bursts (a SYNC answered by 8 TPDOs at once).
  const int size = 256 * 1024;
  ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &size, sizeof(size));
  peers_.push_back(fd);
  std::lock_guard<std::mutex> lock(mutex_);
  stats_.peers = peers_.size();
}

void CanHub::handlePeer(int fd)
{
  for (int i = 0; i < 64; ++i)
  {
    struct can_frame raw
    {
    };
    // MSG_TRUNC: recv returns the datagram's real length, an oversize one is not cut to 16.
    const ssize_t n = ::recv(fd, &raw, sizeof(raw), MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0 && (errno == EAGAIN || errno == EINTR))
    {
      return;
    }
    if (n < 0)
    {
      dropPeer(fd, std::string("receive failed: ") + std::strerror(errno));
      return;
    }
    if (n == 0)
    {
      // End of stream, or an empty datagram from a live peer.
      pollfd pfd{fd, POLLRDHUP, 0};
      if (::poll(&pfd, 1, 0) > 0 && (pfd.revents & (POLLRDHUP | POLLHUP | POLLERR)) != 0)
      {
        dropPeer(fd, "the peer closed the connection");
        return;
      }
      reject(fd, "an empty datagram");
      continue;
    }
    char detail[32] = "";
    const char* why = malformed(raw, n, detail, sizeof(detail));
    if (why != nullptr)
    {
      reject(fd, (std::string(why) + " (" + detail + ")").c_str());
      continue;
    }
    relay(fd, raw, detail::monotonicNowNs());
  }
}

void CanHub::reject(int fd, const char* why)
{
  uint64_t count;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    count = ++stats_.rejected;
  }
  // Say what was wrong, without letting a flooding peer flood the log.
  if (count <= 20 || count % 1000 == 0)
  {
    log_("rejected from peer " + std::to_string(fd) + ": " + why + "; " + std::to_string(count) +
         " rejected so far");
  }
}

void CanHub::dropPeer(int fd, const std::string& why)
{
  ::close(fd);
  peers_.erase(std::remove(peers_.begin(), peers_.end(), fd), peers_.end());
  std::size_t peers;
  {
    // Delayed frames from this peer still go out (they were on the wire already).
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& p : pending_)
    {
      if (p.source_fd == fd)
      {
        p.source_fd = -1;
      }
    }
    stats_.peers = peers_.size();
    stats_.peers_dropped++;
    peers = peers_.size();
  }
  log_("peer " + std::to_string(fd) + " left: " + why + " (" + std::to_string(peers) +
       " peers remain)");
}

HubStats CanHub::stats() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  HubStats s = stats_;
  s.queued = pending_.size();
  return s;
}

void CanHub::relay(int source_fd, const struct can_frame& raw_in, int64_t now_ns)
{
  struct can_frame raw = raw_in;
  int64_t delay_ns = 0;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stats_.relayed++;
    const uint32_t id = raw.can_id & CAN_EFF_MASK;
    if (busoff_active_ || pending_busoff_)
    {
      stats_.dropped++;
      return;
    }
    if (drop_next_ > 0 && (drop_id_ < 0 || drop_id_ == id))
    {
      drop_next_--;
      stats_.dropped++;
      return;
    }
    if (faults_.drop_rate > 0.0 &&
        std::uniform_real_distribution<double>(0.0, 1.0)(rng_) < faults_.drop_rate)
    {
      stats_.dropped++;
      return;
    }
    if (corrupt_next_ > 0 && (corrupt_id_ < 0 || corrupt_id_ == id))
    {
      corrupt_next_--;
      stats_.corrupted++;
      for (int i = 0; i < 8; ++i)
      {
        raw.data[i] = static_cast<uint8_t>(~raw.data[i]);
      }
    }
    delay_ns = faults_.delay_ns;
    if (delay_ns > 0 || !pending_.empty())
    {
      // Keep the bus order: once something is queued, everything queues behind it.
      if (pending_.size() >= faults_.max_delayed_frames)
      {
        stats_.queue_overflows++;
        stats_.dropped++;
        return;
      }
      stats_.delayed++;
      pending_.push_back({now_ns + delay_ns, source_fd, raw});
      return;
    }
  }
  deliver(source_fd, raw);
}

void CanHub::deliver(int source_fd, const struct can_frame& raw)
{
  for (int fd : peers_)
  {
    if (fd == source_fd)
    {
      continue;
    }
    const ssize_t n = ::send(fd, &raw, sizeof(raw), MSG_DONTWAIT | MSG_NOSIGNAL);
    std::lock_guard<std::mutex> lock(mutex_);
    if (n == static_cast<ssize_t>(sizeof(raw)))
    {
      stats_.delivered++;
    }
    else
    {
      stats_.peer_overflows++;
    }
  }
}

void CanHub::broadcast(const struct can_frame& raw)
{
  deliver(-1, raw);
}

void CanHub::flushDue(int64_t now_ns)
{
  bool send_busoff = false;
  bool send_restarted = false;
  bool send_passive = false;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (pending_busoff_)
    {
      pending_busoff_ = false;
      busoff_active_ = true;
      send_busoff = true;
      pending_.clear();  // frames in flight are lost when the controller goes bus-off
    }
    else if (busoff_active_ && now_ns >= busoff_until_ns_)
    {
      busoff_active_ = false;
      send_restarted = true;
    }
    if (pending_error_passive_)
    {
      pending_error_passive_ = false;
      send_passive = true;
    }
  }
  if (send_busoff)
  {
    broadcast(toKernelFrame(makeBusOffErrorFrame()));
  }
  if (send_restarted)
  {
    broadcast(toKernelFrame(makeRestartedErrorFrame()));
  }
  if (send_passive)
  {
    broadcast(toKernelFrame(makeErrorPassiveFrame(128, 0)));
  }
  while (true)
  {
    Pending p;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (pending_.empty() || pending_.front().due_ns > now_ns)
      {
        return;
      }
      p = pending_.front();
      pending_.pop_front();
    }
    deliver(p.source_fd, p.raw);
  }
}

}  // namespace can
}  // namespace cdpr_printer
