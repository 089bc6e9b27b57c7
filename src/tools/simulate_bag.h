// A recorder of the lockstep closed loop into a rosbag: the topics and message types of
// launch/record.launch plus /sim/truth, made by the same conversions the nodes use, so that
// analyze_bags and replay.launch read it like a bag of the ROS graph.
#ifndef CDPR_PRINTER_TOOLS_SIMULATE_BAG_H
#define CDPR_PRINTER_TOOLS_SIMULATE_BAG_H

#include <memory>
#include <string>

#include "cdpr_printer/closed_loop/closed_loop.h"

namespace cdpr_printer
{
namespace tools
{
/// Opens `path` for writing (throws rosbag::BagException with the reason). The structure
/// cloud is written every `structure_period_s` of machine time (the node publishes it every
/// few seconds, a few MB each: a bag of every one would be gigabytes per layer).
std::unique_ptr<closed_loop::ClosedLoopObserver> makeBagRecorder(const std::string& path,
                                                                 double structure_period_s = 60.0);

}  // namespace tools
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TOOLS_SIMULATE_BAG_H
