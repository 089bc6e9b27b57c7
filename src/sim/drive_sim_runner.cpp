#include "cdpr_printer/sim/drive_sim_runner.h"

#include <time.h>

namespace cdpr_printer
{
namespace sim
{
DriveSimRunner::DriveSimRunner(std::unique_ptr<can::CanBus> bus, const std::vector<uint8_t>& node_ids,
                               const DriveModelParams& params, double max_step_s, Clock clock)
  : bus_(std::move(bus))
  , simulator_(node_ids, params)
  , max_step_s_(max_step_s)
  , epoch_ns_(can::detail::monotonicNowNs())
  , clock_(std::move(clock))
{
  sink_ = [this](const Frame& f) { bus_->send(f); };
}

DriveSimRunner::~DriveSimRunner()
{
  stop();
}

double DriveSimRunner::nowS() const
{
  return clock_ ? clock_() : (can::detail::monotonicNowNs() - epoch_ns_) * 1e-9;
}

void DriveSimRunner::start()
{
  if (running_.exchange(true))
  {
    return;
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    simulator_.powerOn(nowS(), sink_);
  }
  thread_ = std::thread([this] { loop(); });
}

void DriveSimRunner::stop()
{
  running_ = false;
  if (thread_.joinable())
  {
    thread_.join();
  }
}

void DriveSimRunner::withSimulator(
    const std::function<void(DriveSimulator&, double, const FrameSink&)>& f)
{
  std::lock_guard<std::mutex> lock(mutex_);
  f(simulator_, nowS(), sink_);
}

void DriveSimRunner::loop()
{
  const int64_t step_ns = static_cast<int64_t>(max_step_s_ * 1e9);
  while (running_)
  {
    Frame frame;
    const can::BusResult r = bus_->receive(frame, step_ns);
    std::lock_guard<std::mutex> lock(mutex_);
    const double now = nowS();
    if (r.ok())
    {
      simulator_.handleFrame(frame, now, sink_);
    }
    else
    {
      simulator_.advanceTo(now, sink_);
      if (r.status == can::BusStatus::kClosed)
      {
        // The hub went away: try to rejoin, the drives keep running meanwhile.
        try
        {
          bus_->reopen();
        }
        catch (const can::BusError&)
        {
          struct timespec ts
          {
            0, 100000000
          };
          nanosleep(&ts, nullptr);
        }
      }
    }
  }
}

}  // namespace sim
}  // namespace cdpr_printer
