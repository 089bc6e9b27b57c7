#include "cdpr_printer/can/can_bus.h"

#include <time.h>

#include "cdpr_printer/can/socketcan_bus.h"
#include "cdpr_printer/can/unix_can_bus.h"

namespace cdpr_printer
{
namespace can
{
const char* toString(BusStatus status)
{
  switch (status)
  {
    case BusStatus::kOk:
      return "ok";
    case BusStatus::kTimeout:
      return "timeout";
    case BusStatus::kBufferFull:
      return "send buffer full";
    case BusStatus::kClosed:
      return "closed";
    case BusStatus::kError:
      return "error";
    case BusStatus::kMalformed:
      return "malformed frame dropped";
  }
  return "?";
}

BusUrl parseBusUrl(const std::string& url)
{
  const std::string socketcan = "socketcan://";
  const std::string unix_scheme = "unix://";
  BusUrl parsed;
  if (url.compare(0, socketcan.size(), socketcan) == 0)
  {
    parsed.scheme = BusUrl::Scheme::kSocketCan;
    parsed.target = url.substr(socketcan.size());
    if (parsed.target.empty() || parsed.target.size() >= 16 ||
        parsed.target.find('/') != std::string::npos)
    {
      throw BusError("bus URL '" + url +
                     "': socketcan:// needs an interface name of 1 to 15 "
                     "characters without '/', e.g. socketcan://can0");
    }
    return parsed;
  }
  if (url.compare(0, unix_scheme.size(), unix_scheme) == 0)
  {
    parsed.scheme = BusUrl::Scheme::kUnix;
    parsed.target = url.substr(unix_scheme.size());
    if (parsed.target.empty() || parsed.target[0] != '/')
    {
      throw BusError("bus URL '" + url +
                     "': unix:// needs an absolute socket path, e.g. "
                     "unix:///tmp/cdpr_can.sock");
    }
    // sun_path is 108 bytes, and the hub adds ".ctl" for its control socket.
    if (parsed.target.size() + 5 > 107)
    {
      throw BusError("bus URL '" + url + "': socket path too long for a Unix socket");
    }
    return parsed;
  }
  throw BusError("bus URL '" + url + "': unknown scheme (use socketcan://IFACE or unix:///PATH)");
}

std::unique_ptr<CanBus> openBus(const std::string& url, const std::vector<uint8_t>& master_of_nodes)
{
  const BusUrl parsed = parseBusUrl(url);
  if (parsed.scheme == BusUrl::Scheme::kSocketCan)
  {
    return std::make_unique<SocketCanBus>(parsed.target, master_of_nodes);
  }
  return std::make_unique<UnixCanBus>(parsed.target);
}

namespace detail
{
int64_t realtimeNowNs()
{
  timespec ts;
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

int64_t monotonicNowNs()
{
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}
}  // namespace detail
}  // namespace can
}  // namespace cdpr_printer
