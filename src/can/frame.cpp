#include "cdpr_printer/can/frame.h"

#include <algorithm>
#include <cstdio>

namespace cdpr_printer
{
namespace can
{
Frame Frame::make(uint32_t id, std::initializer_list<uint8_t> bytes)
{
  Frame f;
  f.id = id;
  f.dlc = static_cast<uint8_t>(std::min<std::size_t>(bytes.size(), 8));
  std::copy_n(bytes.begin(), f.dlc, f.data.begin());
  return f;
}

bool operator==(const Frame& a, const Frame& b)
{
  if (a.id != b.id || a.dlc != b.dlc || a.extended != b.extended || a.rtr != b.rtr ||
      a.error != b.error)
  {
    return false;
  }
  return std::equal(a.data.begin(), a.data.begin() + std::min<int>(a.dlc, 8), b.data.begin());
}

struct can_frame toKernelFrame(const Frame& frame)
{
  struct can_frame raw
  {
  };
  if (frame.error)
  {
    raw.can_id = (frame.id & CAN_ERR_MASK) | CAN_ERR_FLAG;
  }
  else if (frame.extended)
  {
    raw.can_id = (frame.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  }
  else
  {
    raw.can_id = frame.id & CAN_SFF_MASK;
  }
  if (frame.rtr && !frame.error)
  {
    raw.can_id |= CAN_RTR_FLAG;
  }
  raw.can_dlc = std::min<uint8_t>(frame.dlc, 8);
  // RTR frames carry no data even though their dlc is the requested length.
  if (!frame.rtr)
  {
    std::copy_n(frame.data.begin(), raw.can_dlc, raw.data);
  }
  return raw;
}

Frame fromKernelFrame(const struct can_frame& raw)
{
  Frame f;
  f.error = (raw.can_id & CAN_ERR_FLAG) != 0;
  f.extended = !f.error && (raw.can_id & CAN_EFF_FLAG) != 0;
  f.rtr = !f.error && (raw.can_id & CAN_RTR_FLAG) != 0;
  if (f.error)
  {
    f.id = raw.can_id & CAN_ERR_MASK;
  }
  else
  {
    f.id = raw.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
  }
  f.dlc = std::min<uint8_t>(raw.can_dlc, 8);
  if (!f.rtr)
  {
    std::copy_n(raw.data, f.dlc, f.data.begin());
  }
  return f;
}

const char* formatFrame(const Frame& frame, char* buffer, std::size_t size)
{
  if (size == 0)
  {
    return buffer;
  }
  int n = std::snprintf(buffer, size, frame.extended ? "0x%08X%s [%u]" : "0x%03X%s [%u]", frame.id,
                        frame.error ? " ERR" : (frame.rtr ? " RTR" : ""), frame.dlc);
  for (int i = 0; i < frame.dlc && !frame.rtr && n > 0 && static_cast<std::size_t>(n) < size; ++i)
  {
    n += std::snprintf(buffer + n, size - n, " %02X", frame.data[i]);
  }
  return buffer;
}

}  // namespace can
}  // namespace cdpr_printer
