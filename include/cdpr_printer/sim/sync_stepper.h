// How a simulator on the CAN bus is stepped, ROS-free: two threads share a MachineSimulator.
// The bus thread hands every frame to the drives at once (a SYNC is answered immediately)
// and, on each SYNC, advances the drives by one step and queues their motor angles; the
// stepping thread takes the samples in order and steps the plant and sensors, so that a
// slow step or a slow subscriber never delays the bus. Without a SYNC for free_run_after
// (wall s) the stepping thread advances the drives itself, at its own pace.
#ifndef CDPR_PRINTER_SIM_SYNC_STEPPER_H
#define CDPR_PRINTER_SIM_SYNC_STEPPER_H

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <mutex>

#include "cdpr_printer/can/frame.h"
#include "cdpr_printer/sim/machine_simulator.h"

namespace cdpr_printer
{
namespace sim
{
class SyncStepper
{
public:
  /// `step_on_sync` false: the machine always steps on its own (free run).
  SyncStepper(MachineSimulator& machine, bool step_on_sync, double free_run_after_s);

  /// Bus thread: one received frame. Returns true if it was a SYNC that queued a sample.
  bool onFrame(const can::Frame& frame, const can::FrameSink& sink);

  /// Stepping thread: SYNCs came within free_run_after (the master sets the pace).
  bool synced() const;
  /// Stepping thread, synced: waits at most timeout_s for samples and moves them to `out`
  /// (oldest first). Returns how many.
  std::size_t takeSamples(std::deque<DriveSample>& out, double timeout_s);
  /// Stepping thread, free run: advances the drives by one step itself.
  DriveSample freeRunSample(const can::FrameSink& sink);
  /// Wakes a waiting takeSamples (shutdown).
  void wake();

  /// Whoever touches the drives besides the two threads (start, fault injection) holds it;
  /// take it before any lock of the plant side.
  std::mutex& drivesMutex() { return drives_mutex_; }
  uint64_t syncSteps() const { return sync_steps_; }

  /// True for a SYNC (COB-ID 0x080, no data or the counter byte).
  static bool isSync(const can::Frame& frame);

private:
  static double wallNowS();

  MachineSimulator& machine_;
  const bool step_on_sync_;
  const double free_run_after_s_;
  std::mutex drives_mutex_;
  std::mutex samples_mutex_;
  std::condition_variable samples_cv_;
  std::deque<DriveSample> samples_;
  bool woken_ = false;
  std::atomic<double> last_sync_wall_s_{-1e9};
  std::atomic<uint64_t> sync_steps_{0};
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_SYNC_STEPPER_H
