// cdpr_simulate's machine-readable summary (--json-summary FILE): one JSON object with the
// run's result, the main job's numbers, the stops by reason, memory and one entry per layer,
// written when the run ends, however it ends (finished, time limit, failure, signal).
#ifndef CDPR_PRINTER_TOOLS_SIMULATE_SUMMARY_H
#define CDPR_PRINTER_TOOLS_SIMULATE_SUMMARY_H

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "cdpr_printer/closed_loop/closed_loop.h"

namespace cdpr_printer
{
namespace tools
{
/// What the program knows beside the loop.
struct SimulateRunFacts
{
  double wall_s = 0.0;   // the lockstep run's wall time
  double setup_s = 0.0;  // loading and building everything before it
  double rss_after_setup_mb = 0.0, rss_end_mb = 0.0, rss_peak_mb = 0.0;
  /// RSS when each layer had ended (index: layer - 1); later layers take rss_end_mb.
  std::vector<double> layer_rss_mb;
  /// Why the run did not go to its end: an error's text, or the signal that stopped it.
  std::string error;
  std::string stopped_by;
};

/// The summary of a run (`loop` null: the set-up failed; every measurement is null).
nlohmann::json simulateSummaryJson(const closed_loop::ClosedLoop* loop,
                                   const closed_loop::ClosedLoopOptions& options,
                                   const SimulateRunFacts& facts);

/// Writes `value` to `path` through a temporary file beside it and a rename: a reader sees
/// the old file or the whole new one. False with the reason.
bool writeJsonFile(const std::string& path, const nlohmann::json& value, std::string* error);

}  // namespace tools
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TOOLS_SIMULATE_SUMMARY_H
