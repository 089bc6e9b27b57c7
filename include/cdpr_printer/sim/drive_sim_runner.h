// A thread that runs simulated drives on a bus connection (what cdpr_drive_sim runs, and
// what the master's tests put on the virtual bus).
#ifndef CDPR_PRINTER_SIM_DRIVE_SIM_RUNNER_H
#define CDPR_PRINTER_SIM_DRIVE_SIM_RUNNER_H

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/sim/drive_simulator.h"

namespace cdpr_printer
{
namespace sim
{
/// Runner: a thread receiving from the bus and advancing the drives (at least every
/// `max_step_s` of wall time when the bus is quiet) to the time given by `clock`
/// (default: the monotonic clock since construction; a simulator may pass its sim time).
class DriveSimRunner
{
public:
  using Clock = std::function<double()>;
  DriveSimRunner(std::unique_ptr<can::CanBus> bus, const std::vector<uint8_t>& node_ids,
                 const DriveModelParams& params = DriveModelParams(), double max_step_s = 0.001,
                 Clock clock = nullptr);
  ~DriveSimRunner();
  void start();
  void stop();
  /// Runs f(simulator, now_s, sink) under the runner's lock (inspection, fault injection).
  void withSimulator(const std::function<void(DriveSimulator&, double, const FrameSink&)>& f);
  double nowS() const;

private:
  void loop();
  std::unique_ptr<can::CanBus> bus_;
  DriveSimulator simulator_;
  double max_step_s_;
  int64_t epoch_ns_;
  Clock clock_;
  FrameSink sink_;
  std::mutex mutex_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_DRIVE_SIM_RUNNER_H
