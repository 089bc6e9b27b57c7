// N simulated CiA 402 drives (simulated_drive.h) on one bus connection, ROS-free: what
// cdpr_drive_sim and the simulated machine run.
#ifndef CDPR_PRINTER_SIM_DRIVE_SIMULATOR_H
#define CDPR_PRINTER_SIM_DRIVE_SIMULATOR_H

#include <cstdint>
#include <vector>

#include "cdpr_printer/sim/simulated_drive.h"

namespace cdpr_printer
{
namespace sim
{
/// N drives on one bus connection (what cdpr_drive_sim runs).
class DriveSimulator
{
public:
  DriveSimulator(const std::vector<uint8_t>& node_ids,
                 const DriveModelParams& params = DriveModelParams());
  void powerOn(double now_s, const FrameSink& sink);
  void handleFrame(const Frame& frame, double now_s, const FrameSink& sink);
  void advanceTo(double now_s, const FrameSink& sink);
  void step(double dt_s, const FrameSink& sink);
  std::size_t size() const { return drives_.size(); }
  SimulatedDrive& at(std::size_t i) { return drives_.at(i); }
  /// nullptr when no drive has this node ID.
  SimulatedDrive* find(uint8_t node_id);

private:
  std::vector<SimulatedDrive> drives_;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_DRIVE_SIMULATOR_H
