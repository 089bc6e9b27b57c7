#include "cdpr_printer/can/unix_can_bus.h"

#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace cdpr_printer
{
namespace can
{
UnixCanBus::UnixCanBus(const std::string& socket_path, double connect_timeout_s)
  : path_(socket_path), connect_timeout_s_(connect_timeout_s)
{
  openNow();
  connect_timeout_s_ = 0.0;
}

int UnixCanBus::openSocket()
{
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof(addr.sun_path))
  {
    throw BusError("unix://" + path_ + ": socket path too long");
  }
  std::strncpy(addr.sun_path, path_.c_str(), sizeof(addr.sun_path) - 1);
  const int64_t deadline = detail::monotonicNowNs() + static_cast<int64_t>(connect_timeout_s_ * 1e9);
  int last_error = 0;
  while (true)
  {
    const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    if (fd < 0)
    {
      throw BusError("unix://" + path_ +
                     ": socket(AF_UNIX, SOCK_SEQPACKET): " + std::strerror(errno));
    }
    if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0)
    {
      const int on = 1;
      // Kernel receive timestamps work on Unix sockets too; without them we stamp in user space.
      ::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on));
      return fd;
    }
    last_error = errno;
    ::close(fd);
    if ((last_error != ENOENT && last_error != ECONNREFUSED) ||
        detail::monotonicNowNs() >= deadline)
    {
      break;
    }
    timespec ts{0, 20000000};
    nanosleep(&ts, nullptr);
  }
  throw BusError("unix://" + path_ + ": cannot connect to the CAN hub (" +
                 std::strerror(last_error) + "); is cdpr_can_hub --bus unix://" + path_ +
                 " running?");
}

}  // namespace can
}  // namespace cdpr_printer
