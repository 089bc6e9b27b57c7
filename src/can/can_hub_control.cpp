// The hub's control socket: one text command per packet, one line answered (see can_hub.h),
// and the client side that sends one.
#include "cdpr_printer/can/can_hub.h"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <sstream>

#include "cdpr_printer/can/can_bus.h"

namespace cdpr_printer
{
namespace can
{
namespace
{
/// A whole-word finite number (strtod stops silently at the first bad character).
bool parseNumber(const std::string& word, double& value)
{
  char* end = nullptr;
  value = std::strtod(word.c_str(), &end);
  return !word.empty() && end == word.c_str() + word.size() && std::isfinite(value);
}

/// Argument i as a whole count 0..1000000.
bool parseCount(const std::vector<std::string>& args, std::size_t i, int& out)
{
  if (i >= args.size())
  {
    return false;
  }
  char* end = nullptr;
  const long v = std::strtol(args[i].c_str(), &end, 10);
  if (end == args[i].c_str() || *end != '\0' || v < 0 || v > 1000000)
  {
    return false;
  }
  out = static_cast<int>(v);
  return true;
}

bool parseId(const std::string& word, int64_t& id)
{
  char* end = nullptr;
  const long v = std::strtol(word.c_str(), &end, 0);
  if (word.empty() || end == word.c_str() || *end != '\0' || v < 0 || v > 0x1FFFFFFF)
  {
    return false;
  }
  id = v;
  return true;
}
}  // namespace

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
  if (verb == "drop" || verb == "corrupt")
  {
    return countFaultCommand(verb, args);
  }
  if (verb == "drop_rate" || verb == "delay" || verb == "busoff")
  {
    return valueFaultCommand(verb, args);
  }
  // Every command takes exactly its arguments.
  if ((verb == "error_passive" || verb == "clear" || verb == "stats") && !args.empty())
  {
    return "error usage: " + verb + " takes no argument";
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
    stats_.dropped += pending_.size();
    pending_.clear();
    return "ok clear";
  }
  if (verb == "stats")
  {
    return statsLine();
  }
  return "error unknown command '" + verb +
         "' (drop, drop_rate, corrupt, delay, busoff, error_passive, clear, stats)";
}

std::string CanHub::countFaultCommand(const std::string& verb, const std::vector<std::string>& args)
{
  int n = 0;
  int64_t id = -1;
  if (!parseCount(args, 0, n) || (args.size() > 1 && !parseId(args[1], id)) || args.size() > 2)
  {
    return "error usage: " + verb + " N [COB-ID]";
  }
  (verb == "drop" ? drop_next_ : corrupt_next_) = n;
  (verb == "drop" ? drop_id_ : corrupt_id_) = id;
  return "ok " + verb + " " + std::to_string(n);
}

std::string CanHub::valueFaultCommand(const std::string& verb, const std::vector<std::string>& args)
{
  const bool one = args.size() == 1;
  if (verb == "drop_rate")
  {
    double p = -1.0;
    if (!one || !parseNumber(args[0], p) || !(p >= 0.0 && p <= 1.0))
    {
      return "error usage: drop_rate P with 0 <= P <= 1";
    }
    faults_.drop_rate = p;
    return "ok drop_rate";
  }
  int ms = 0;
  if (verb == "delay")
  {
    if (!one || !parseCount(args, 0, ms) || ms > 10000)
    {
      return "error usage: delay MS (0..10000)";
    }
    faults_.delay_ns = static_cast<int64_t>(ms) * 1000000;
    return "ok delay";
  }
  if (!one || !parseCount(args, 0, ms) || ms > 60000)
  {
    return "error usage: busoff MS (0..60000)";
  }
  pending_busoff_ = true;
  busoff_until_ns_ = detail::monotonicNowNs() + static_cast<int64_t>(ms) * 1000000;
  const char c = 'b';
  [[maybe_unused]] ssize_t w = ::write(wake_pipe_[1], &c, 1);
  return "ok busoff";
}

std::string CanHub::statsLine() const
{
  std::ostringstream out;
  out << "ok peers=" << stats_.peers << " relayed=" << stats_.relayed
      << " delivered=" << stats_.delivered << " dropped=" << stats_.dropped
      << " corrupted=" << stats_.corrupted << " delayed=" << stats_.delayed
      << " queued=" << pending_.size() << " queue_overflows=" << stats_.queue_overflows
      << " rejected=" << stats_.rejected << " overflows=" << stats_.peer_overflows
      << " peers_dropped=" << stats_.peers_dropped;
  return out.str();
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
