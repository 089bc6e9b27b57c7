#include "cdpr_printer/can/memory_can_bus.h"

#include <chrono>

namespace cdpr_printer
{
namespace can
{
std::pair<std::unique_ptr<MemoryCanBus>, std::unique_ptr<MemoryCanBus>> MemoryCanBus::makePair(
    std::size_t capacity)
{
  auto a_to_b = std::make_shared<Queue>();
  auto b_to_a = std::make_shared<Queue>();
  a_to_b->capacity = b_to_a->capacity = capacity;
  std::unique_ptr<MemoryCanBus> a(new MemoryCanBus(b_to_a, a_to_b, "a"));
  std::unique_ptr<MemoryCanBus> b(new MemoryCanBus(a_to_b, b_to_a, "b"));
  return {std::move(a), std::move(b)};
}

BusResult MemoryCanBus::send(const Frame& frame)
{
  {
    std::lock_guard<std::mutex> lock(out_->mutex);
    if (out_->frames.size() >= out_->capacity)
    {
      counters_.tx_failures++;
      return {BusStatus::kBufferFull, 0};
    }
    out_->frames.push_back(frame);
  }
  out_->cv.notify_one();
  counters_.tx_frames++;
  return {};
}

BusResult MemoryCanBus::receive(Frame& frame, int64_t timeout_ns)
{
  std::unique_lock<std::mutex> lock(in_->mutex);
  if (in_->frames.empty())
  {
    if (timeout_ns == 0)
    {
      return {BusStatus::kTimeout, 0};
    }
    const auto ready = [this] { return !in_->frames.empty(); };
    if (timeout_ns < 0)
    {
      in_->cv.wait(lock, ready);
    }
    else if (!in_->cv.wait_for(lock, std::chrono::nanoseconds(timeout_ns), ready))
    {
      return {BusStatus::kTimeout, 0};
    }
  }
  frame = in_->frames.front();
  in_->frames.pop_front();
  counters_.rx_frames++;
  if (frame.error)
  {
    counters_.rx_error_frames++;
  }
  return {};
}

}  // namespace can
}  // namespace cdpr_printer
