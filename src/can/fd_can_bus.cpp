#include "cdpr_printer/can/fd_can_bus.h"

#include <poll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace cdpr_printer
{
namespace can
{
FdCanBus::~FdCanBus()
{
  closeSocket();
}

void FdCanBus::openNow()
{
  fd_ = openSocket();
}

void FdCanBus::closeSocket()
{
  const int fd = fd_.exchange(-1);
  if (fd >= 0)
  {
    ::close(fd);
  }
}

void FdCanBus::reopen()
{
  std::lock_guard<std::mutex> lock(reopen_mutex_);
  closeSocket();
  fd_ = openSocket();
}

BusResult FdCanBus::send(const Frame& frame)
{
  static const SendOptions options;
  return detail::sendRaw(fd_, toKernelFrame(frame), options, counters_);
}

BusResult FdCanBus::receive(Frame& frame, int64_t timeout_ns)
{
  return detail::receiveRaw(fd_, frame, timeout_ns, counters_);
}

namespace detail
{
BusResult sendRaw(int fd, const struct can_frame& raw, const SendOptions& options,
                  BusCounters& counters)
{
  if (fd < 0)
  {
    counters.tx_failures++;
    return {BusStatus::kClosed, EBADF};
  }
  for (int attempt = 0;; ++attempt)
  {
    const ssize_t n = ::send(fd, &raw, sizeof(raw), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(sizeof(raw)))
    {
      counters.tx_frames++;
      return {};
    }
    const int err = n < 0 ? errno : EMSGSIZE;
    if (err == EINTR)
    {
      continue;
    }
    if ((err == ENOBUFS || err == EAGAIN) && attempt < options.max_retries)
    {
      // The controller's queue drains at bus speed (~130 us per frame at 1 Mbit/s).
      counters.tx_retries++;
      timespec ts{0, options.retry_sleep_ns};
      nanosleep(&ts, nullptr);
      continue;
    }
    counters.tx_failures++;
    if (err == ENOBUFS || err == EAGAIN)
    {
      return {BusStatus::kBufferFull, err};
    }
    if (err == EPIPE || err == ECONNRESET || err == ENOTCONN)
    {
      return {BusStatus::kClosed, err};
    }
    return {BusStatus::kError, err};
  }
}

BusResult receiveRaw(int fd, Frame& frame, int64_t timeout_ns, BusCounters& counters)
{
  if (fd < 0)
  {
    return {BusStatus::kClosed, EBADF};
  }
  pollfd pfd{fd, POLLIN | POLLRDHUP, 0};
  timespec ts{};
  timespec* tsp = nullptr;
  if (timeout_ns >= 0)
  {
    ts.tv_sec = timeout_ns / 1000000000LL;
    ts.tv_nsec = timeout_ns % 1000000000LL;
    tsp = &ts;
  }
  int rc = ppoll(&pfd, 1, tsp, nullptr);
  if (rc < 0)
  {
    return errno == EINTR ? BusResult{BusStatus::kTimeout, EINTR}
                          : BusResult{BusStatus::kError, errno};
  }
  if (rc == 0)
  {
    return {BusStatus::kTimeout, 0};
  }
  struct can_frame raw
  {
  };
  iovec iov{&raw, sizeof(raw)};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) * 2];
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof(control);
  // MSG_TRUNC: the datagram's real length, so that an oversize one is not taken for a frame.
  const ssize_t n = ::recvmsg(fd, &msg, MSG_DONTWAIT | MSG_TRUNC);
  if (n == 0)
  {
    if ((pfd.revents & (POLLHUP | POLLRDHUP)) != 0)
    {
      return {BusStatus::kClosed, 0};
    }
    counters.rx_malformed++;  // an empty datagram
    return {BusStatus::kMalformed, EBADMSG};
  }
  if (n < 0)
  {
    if (errno == EAGAIN || errno == EINTR)
    {
      return {BusStatus::kTimeout, errno};
    }
    return {(errno == ECONNRESET) ? BusStatus::kClosed : BusStatus::kError, errno};
  }
  if (n != static_cast<ssize_t>(sizeof(raw)) || (msg.msg_flags & MSG_TRUNC) != 0 ||
      raw.can_dlc > CAN_MAX_DLEN)
  {
    // CAN FD frames (72 bytes), a DLC of 9..15 or garbage: not a classic frame.
    counters.rx_malformed++;
    return {BusStatus::kMalformed, EBADMSG};
  }
  frame = fromKernelFrame(raw);
  frame.kernel_stamp = false;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c))
  {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS)
    {
      timespec stamp;
      std::memcpy(&stamp, CMSG_DATA(c), sizeof(stamp));
      frame.stamp_ns = static_cast<int64_t>(stamp.tv_sec) * 1000000000LL + stamp.tv_nsec;
      frame.kernel_stamp = true;
    }
  }
  if (!frame.kernel_stamp)
  {
    frame.stamp_ns = realtimeNowNs();
  }
  counters.rx_frames++;
  if (frame.error)
  {
    counters.rx_error_frames++;
  }
  return {};
}

}  // namespace detail
}  // namespace can
}  // namespace cdpr_printer
