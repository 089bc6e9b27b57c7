#include "cdpr_printer/can/socketcan_bus.h"

#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "cdpr_printer/can/error_frame.h"

namespace cdpr_printer
{
namespace can
{
namespace
{
// Function codes (upper 4 bits of the 11-bit COB-ID) a master receives from a drive.
constexpr uint32_t kMasterReceiveFunctions[] = {0x080, 0x180, 0x280, 0x380, 0x480, 0x580, 0x700};
}  // namespace

std::vector<struct can_filter> makeMasterFilters(const std::vector<uint8_t>& node_ids)
{
  std::vector<struct can_filter> filters;
  filters.reserve(node_ids.size() * (sizeof(kMasterReceiveFunctions) / sizeof(uint32_t)));
  for (uint8_t node : node_ids)
  {
    for (uint32_t function : kMasterReceiveFunctions)
    {
      struct can_filter f;
      f.can_id = function + node;
      // Compare all 11 identifier bits and require standard, non-RTR frames.
      f.can_mask = CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG;
      filters.push_back(f);
    }
  }
  return filters;
}

bool filterAccepts(const std::vector<struct can_filter>& filters, const struct can_frame& raw)
{
  if (filters.empty())
  {
    return true;
  }
  for (const auto& f : filters)
  {
    const bool inverted = (f.can_id & CAN_INV_FILTER) != 0;
    const canid_t id = f.can_id & ~CAN_INV_FILTER;
    const bool match = (raw.can_id & f.can_mask) == (id & f.can_mask);
    if (match != inverted)
    {
      return true;
    }
  }
  return false;
}

SocketCanBus::SocketCanBus(const std::string& interface, std::vector<uint8_t> node_ids)
  : interface_(interface), node_ids_(std::move(node_ids))
{
  openNow();
}

int SocketCanBus::openSocket()
{
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0)
  {
    const int err = errno;
    if (err == EAFNOSUPPORT || err == EPROTONOSUPPORT)
    {
      throw BusError("socketcan://" + interface_ +
                     ": this kernel has no SocketCAN support "
                     "(socket(PF_CAN, SOCK_RAW, CAN_RAW): " +
                     std::strerror(err) +
                     "). Load the can and can_raw modules, or use the virtual bus "
                     "unix:///PATH with cdpr_can_hub.");
    }
    throw BusError("socketcan://" + interface_ + ": socket(PF_CAN) failed: " + std::strerror(err));
  }
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, interface_.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0)
  {
    const int err = errno;
    ::close(fd);
    throw BusError("socketcan://" + interface_ + ": no such CAN interface (" + std::strerror(err) +
                   "); is it configured and up (ip link set " + interface_ +
                   " up type can bitrate 1000000 restart-ms 100)?");
  }
  auto check = [&](int rc, const char* what)
  {
    if (rc < 0)
    {
      const int err = errno;
      ::close(fd);
      throw BusError("socketcan://" + interface_ + ": " + what + ": " + std::strerror(err));
    }
  };
  if (!node_ids_.empty())
  {
    const auto filters = makeMasterFilters(node_ids_);
    check(::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, filters.data(),
                       filters.size() * sizeof(struct can_filter)),
          "setsockopt(CAN_RAW_FILTER)");
  }
  const can_err_mask_t mask = masterErrorMask();
  check(::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof(mask)),
        "setsockopt(CAN_RAW_ERR_FILTER)");
  const int on = 1;
  check(::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof(on)),
        "setsockopt(SO_TIMESTAMPNS)");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  check(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), "bind");
  return fd;
}

}  // namespace can
}  // namespace cdpr_printer
