#include "cdpr_printer/sim/drive_simulator.h"

namespace cdpr_printer
{
namespace sim
{
DriveSimulator::DriveSimulator(const std::vector<uint8_t>& node_ids, const DriveModelParams& params)
{
  drives_.reserve(node_ids.size());
  for (uint8_t id : node_ids)
  {
    drives_.emplace_back(id, params);
  }
}

void DriveSimulator::powerOn(double now_s, const FrameSink& sink)
{
  for (auto& d : drives_)
  {
    d.powerOn(now_s, sink);
  }
}

void DriveSimulator::handleFrame(const Frame& frame, double now_s, const FrameSink& sink)
{
  for (auto& d : drives_)
  {
    d.handleFrame(frame, now_s, sink);
  }
}

void DriveSimulator::advanceTo(double now_s, const FrameSink& sink)
{
  for (auto& d : drives_)
  {
    d.advanceTo(now_s, sink);
  }
}

void DriveSimulator::step(double dt_s, const FrameSink& sink)
{
  for (auto& d : drives_)
  {
    d.step(dt_s, sink);
  }
}

SimulatedDrive* DriveSimulator::find(uint8_t node_id)
{
  for (auto& d : drives_)
  {
    if (d.nodeId() == node_id)
    {
      return &d;
    }
  }
  return nullptr;
}

}  // namespace sim
}  // namespace cdpr_printer
