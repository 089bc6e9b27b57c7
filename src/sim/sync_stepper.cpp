#include "cdpr_printer/sim/sync_stepper.h"

#include <chrono>

#include "cdpr_printer/can/canopen.h"

namespace cdpr_printer
{
namespace sim
{
SyncStepper::SyncStepper(MachineSimulator& machine, bool step_on_sync, double free_run_after_s)
  : machine_(machine), step_on_sync_(step_on_sync), free_run_after_s_(free_run_after_s)
{
}

double SyncStepper::wallNowS()
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

bool SyncStepper::isSync(const can::Frame& frame)
{
  return frame.id == can::canopen::kCobSync && !frame.rtr && !frame.error && !frame.extended &&
         frame.dlc <= 1;
}

bool SyncStepper::onFrame(const can::Frame& frame, const can::FrameSink& sink)
{
  const bool step = step_on_sync_ && isSync(frame);
  DriveSample sample;
  {
    std::lock_guard<std::mutex> lock(drives_mutex_);
    // A SYNC samples the drives at the current time (their TPDOs go out now), then the
    // drives move on by one step.
    machine_.handleFrame(frame, sink);
    if (step)
    {
      sample = machine_.advanceDrives(sink);
    }
  }
  if (!step)
  {
    return false;
  }
  last_sync_wall_s_ = wallNowS();
  {
    std::lock_guard<std::mutex> lock(samples_mutex_);
    samples_.push_back(sample);
  }
  samples_cv_.notify_one();
  sync_steps_++;
  return true;
}

bool SyncStepper::synced() const
{
  return step_on_sync_ && wallNowS() - last_sync_wall_s_ < free_run_after_s_;
}

std::size_t SyncStepper::takeSamples(std::deque<DriveSample>& out, double timeout_s)
{
  std::unique_lock<std::mutex> lock(samples_mutex_);
  samples_cv_.wait_for(lock, std::chrono::duration<double>(timeout_s),
                       [this] { return !samples_.empty() || woken_; });
  woken_ = false;
  const std::size_t n = samples_.size();
  for (DriveSample& s : samples_)
  {
    out.push_back(s);
  }
  samples_.clear();
  return n;
}

DriveSample SyncStepper::freeRunSample(const can::FrameSink& sink)
{
  std::lock_guard<std::mutex> lock(drives_mutex_);
  return machine_.advanceDrives(sink);
}

void SyncStepper::wake()
{
  {
    std::lock_guard<std::mutex> lock(samples_mutex_);
    woken_ = true;
  }
  samples_cv_.notify_all();
}

}  // namespace sim
}  // namespace cdpr_printer
