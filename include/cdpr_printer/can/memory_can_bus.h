// An in-process CAN bus between two peers: what one end sends, the other receives, in
// order, as the same can::Frame. For a lockstep simulation that runs the real CANopen master
// and the simulated drives in one process without a socket per frame: no wall clock, no
// scheduling, the same frames as the virtual bus carries.
#ifndef CDPR_PRINTER_CAN_MEMORY_CAN_BUS_H
#define CDPR_PRINTER_CAN_MEMORY_CAN_BUS_H

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "cdpr_printer/can/can_bus.h"

namespace cdpr_printer
{
namespace can
{
class MemoryCanBus : public CanBus
{
public:
  /// Two connected ends; each queue holds at most `capacity` frames (send then reports
  /// kBufferFull, like a full socket).
  static std::pair<std::unique_ptr<MemoryCanBus>, std::unique_ptr<MemoryCanBus>> makePair(
      std::size_t capacity = 4096);

  BusResult send(const Frame& frame) override;
  BusResult receive(Frame& frame, int64_t timeout_ns) override;
  /// Nothing to reopen: the ends stay connected.
  void reopen() override {}
  std::string describe() const override { return "memory://" + name_; }

private:
  struct Queue
  {
    std::mutex mutex;
    std::condition_variable cv;
    std::deque<Frame> frames;
    std::size_t capacity = 0;
  };
  MemoryCanBus(std::shared_ptr<Queue> in, std::shared_ptr<Queue> out, std::string name)
    : in_(std::move(in)), out_(std::move(out)), name_(std::move(name))
  {
  }
  std::shared_ptr<Queue> in_, out_;
  std::string name_;
};

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_MEMORY_CAN_BUS_H
