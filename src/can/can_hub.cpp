#include "cdpr_printer/can/can_hub.h"

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <sstream>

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

bool parseId(const std::string& word, int64_t& id)
{
  char* end = nullptr;
  const long v = std::strtol(word.c_str(), &end, 0);
  if (end == word.c_str() || *end != '\0' || v < 0 || v > 0x1FFFFFFF)
  {
    return false;
  }
  id = v;
  return true;
}
}  // namespace

CanHub::CanHub(const std::string& socket_path, const HubFaults& faults, unsigned random_seed)
  : path_(socket_path), faults_(faults), rng_(random_seed)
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
    struct can_frame raw;
    const ssize_t n = ::recv(fd, &raw, sizeof(raw), MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(sizeof(raw)))
    {
      relay(fd, raw, detail::monotonicNowNs());
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR))
    {
      return;
    }
    if (n > 0)
    {
      continue;  // wrong size: not a can_frame, ignore it
    }
    // Peer closed (n == 0) or failed.
    ::close(fd);
    peers_.erase(std::remove(peers_.begin(), peers_.end(), fd), peers_.end());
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
    return;
  }
}

void CanHub::handleControl(int fd)
{
  char buffer[256];
  const ssize_t n = ::recv(fd, buffer, sizeof(buffer) - 1, MSG_DONTWAIT);
  if (n < 0 && (errno == EAGAIN || errno == EINTR))
  {
    return;
  }
  if (n <= 0)
  {
    ::close(fd);
    control_peers_.erase(std::remove(control_peers_.begin(), control_peers_.end(), fd),
                         control_peers_.end());
    return;
  }
  buffer[n] = '\0';
  const std::string reply = command(buffer);
  [[maybe_unused]] ssize_t sent =
      ::send(fd, reply.data(), reply.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
}

std::string CanHub::command(const std::string& text)
{
  std::istringstream in(text);
  std::string verb;
  in >> verb;
  std::vector<std::string> args;
  for (std::string w; in >> w;)
  {
    args.push_back(w);
  }
  std::lock_guard<std::mutex> lock(mutex_);
  auto count_arg = [&](std::size_t i, int& out)
  {
    if (i >= args.size())
    {
      return false;
    }
    char* end = nullptr;
    const long v = std::strtol(args[i].c_str(), &end, 10);
    if (*end != '\0' || v < 0 || v > 1000000)
    {
      return false;
    }
    out = static_cast<int>(v);
    return true;
  };
  if (verb == "drop" || verb == "corrupt")
  {
    int n = 0;
    int64_t id = -1;
    if (!count_arg(0, n) || (args.size() > 1 && !parseId(args[1], id)) || args.size() > 2)
    {
      return "error usage: " + verb + " N [COB-ID]";
    }
    (verb == "drop" ? drop_next_ : corrupt_next_) = n;
    (verb == "drop" ? drop_id_ : corrupt_id_) = id;
    return "ok " + verb + " " + std::to_string(n);
  }
  if (verb == "drop_rate")
  {
    double p = -1.0;
    if (args.size() == 1)
    {
      p = std::strtod(args[0].c_str(), nullptr);
    }
    if (!(p >= 0.0 && p <= 1.0))
    {
      return "error usage: drop_rate P with 0 <= P <= 1";
    }
    faults_.drop_rate = p;
    return "ok drop_rate";
  }
  if (verb == "delay")
  {
    int ms = 0;
    if (!count_arg(0, ms) || ms > 10000)
    {
      return "error usage: delay MS (0..10000)";
    }
    faults_.delay_ns = static_cast<int64_t>(ms) * 1000000;
    return "ok delay";
  }
  if (verb == "busoff")
  {
    int ms = 0;
    if (!count_arg(0, ms) || ms > 60000)
    {
      return "error usage: busoff MS (0..60000)";
    }
    pending_busoff_ = true;
    busoff_until_ns_ = detail::monotonicNowNs() + static_cast<int64_t>(ms) * 1000000;
    const char c = 'b';
    [[maybe_unused]] ssize_t w = ::write(wake_pipe_[1], &c, 1);
    return "ok busoff";
  }
  if (verb == "error_passive")
  {
    pending_error_passive_ = true;
    const char c = 'e';
    [[maybe_unused]] ssize_t w = ::write(wake_pipe_[1], &c, 1);
    return "ok error_passive";
  }
  if (verb == "clear")
  {
    faults_ = HubFaults();
    drop_next_ = corrupt_next_ = 0;
    drop_id_ = corrupt_id_ = -1;
    return "ok clear";
  }
  if (verb == "stats")
  {
    std::ostringstream out;
    out << "ok peers=" << stats_.peers << " relayed=" << stats_.relayed
        << " delivered=" << stats_.delivered << " dropped=" << stats_.dropped
        << " corrupted=" << stats_.corrupted << " delayed=" << stats_.delayed
        << " overflows=" << stats_.peer_overflows;
    return out.str();
  }
  return "error unknown command '" + verb +
         "' (drop, drop_rate, corrupt, delay, busoff, error_passive, clear, stats)";
}

HubStats CanHub::stats() const
{
  std::lock_guard<std::mutex> lock(mutex_);
  return stats_;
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

std::string hubControl(const std::string& socket_path, const std::string& command, double timeout_s)
{
  const std::string path = CanHub::controlPath(socket_path);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path.c_str(), sizeof(addr.sun_path) - 1);
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
  if (fd < 0 || ::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0)
  {
    const int err = errno;
    if (fd >= 0)
    {
      ::close(fd);
    }
    throw BusError("hub control " + path + ": " + std::strerror(err));
  }
  if (::send(fd, command.data(), command.size(), MSG_NOSIGNAL) < 0)
  {
    const int err = errno;
    ::close(fd);
    throw BusError("hub control " + path + ": send: " + std::strerror(err));
  }
  pollfd pfd{fd, POLLIN, 0};
  char buffer[512];
  if (::poll(&pfd, 1, static_cast<int>(timeout_s * 1000)) <= 0)
  {
    ::close(fd);
    throw BusError("hub control " + path + ": no answer to '" + command + "'");
  }
  const ssize_t n = ::recv(fd, buffer, sizeof(buffer) - 1, 0);
  ::close(fd);
  if (n <= 0)
  {
    throw BusError("hub control " + path + ": connection closed");
  }
  return std::string(buffer, n);
}

}  // namespace can
}  // namespace cdpr_printer
