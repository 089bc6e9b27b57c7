// CAN frame as the rest of the code sees it, and its conversion to the
// kernel's 16-byte `struct can_frame` (the wire format of both transports).
#ifndef CDPR_PRINTER_CAN_FRAME_H
#define CDPR_PRINTER_CAN_FRAME_H

#include <linux/can.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>

namespace cdpr_printer
{
namespace can
{
struct Frame
{
  /// 11-bit (or 29-bit if extended) identifier, without flag bits.
  uint32_t id = 0;
  uint8_t dlc = 0;
  std::array<uint8_t, 8> data{};
  bool extended = false;
  bool rtr = false;
  /// Error frame (SocketCAN error class in `id`, details in data, see error_frame.h).
  bool error = false;
  /// Receive time, CLOCK_REALTIME ns (kernel timestamp when available); 0 for sent frames.
  int64_t stamp_ns = 0;
  bool kernel_stamp = false;

  static Frame make(uint32_t id, std::initializer_list<uint8_t> bytes);
};

bool operator==(const Frame& a, const Frame& b);
inline bool operator!=(const Frame& a, const Frame& b)
{
  return !(a == b);
}

/// Where frames produced by a model go (a bus, or a test's vector).
using FrameSink = std::function<void(const Frame&)>;

/// Kernel representation. Identifiers are masked to 11/29 bits, dlc clamped to 8.
struct can_frame toKernelFrame(const Frame& frame);
/// From the kernel representation (flags decoded, dlc > 8 clamped to 8).
Frame fromKernelFrame(const struct can_frame& raw);

/// "0x181 [6] 27 06 10 00 00 00" into `buffer` (no allocation). Returns buffer.
const char* formatFrame(const Frame& frame, char* buffer, std::size_t size);

static_assert(sizeof(struct can_frame) == 16, "the virtual bus carries 16-byte can_frames");

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_FRAME_H
