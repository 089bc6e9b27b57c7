#include "simulate_summary.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

namespace cdpr_printer
{
namespace tools
{
namespace
{
using nlohmann::json;

/// A number, or null where it was not measured (NaN, or nothing to measure it on).
json number(double value, bool measured = true)
{
  return measured && std::isfinite(value) ? json(value) : json(nullptr);
}

json mm(double value_m, bool measured = true) { return number(1e3 * value_m, measured); }

std::string variantName(const closed_loop::Ablations& a)
{
  const std::string name = closed_loop::ablationName(a);
  return name.rfind("none", 0) == 0 ? "method" : name;
}

json layersJson(const closed_loop::ClosedLoop& loop, const SimulateRunFacts& facts)
{
  json layers = json::array();
  for (const closed_loop::LayerEstimateError& e : loop.layerErrors())
  {
    const core::RunningStatistics tracking = loop.scorer().layerTracking(e.layer);
    const bool tracked = tracking.count() > 0, estimated = e.states > 0;
    const bool cleared = e.clearance_error_m.count() > 0;
    const std::size_t k = static_cast<std::size_t>(std::max(0, e.layer - 1));
    layers.push_back({
        {"layer", e.layer},
        {"states", e.states},
        {"tracking_mean_mm", mm(tracking.mean(), tracked)},
        {"tracking_max_mm", mm(tracking.maxAbs(), tracked)},
        {"b_estimate_mean_mm", mm(e.mean_m, estimated)},
        {"b_estimate_max_mm", mm(e.max_m, estimated)},
        {"mean_error_mm", estimated ? json::array({1e3 * e.mean_error_m.x(), 1e3 * e.mean_error_m.y(),
                                                   1e3 * e.mean_error_m.z()})
                                    : json(nullptr)},
        {"clearance_error_rms_mm", mm(e.clearance_error_m.rms(), cleared)},
        {"clearance_error_max_mm", mm(e.clearance_error_m.maxAbs(), cleared)},
        {"structure_rms_mm", mm(e.structure.rms_m)},
        {"structure_peak_error_mm", mm(e.structure.peak_error_m)},
        {"structure_coverage", number(e.structure.coverage)},
        {"structure_cells", e.structure.covered_cells},
        {"rss_mb", k < facts.layer_rss_mb.size() ? facts.layer_rss_mb[k] : facts.rss_end_mb},
    });
  }
  return layers;
}

/// The scorer's numbers (RunScorer::values) by name.
std::map<std::string, double> scorerValues(const referee::RunScorer& scorer)
{
  std::map<std::string, double> v;
  for (const auto& kv : scorer.values())
  {
    v[kv.first] = kv.second;
  }
  return v;
}

void addMeasurements(const closed_loop::ClosedLoop& loop, json* out)
{
  json& j = *out;
  const referee::RunScorer& s = loop.scorer();
  std::map<std::string, double> v = scorerValues(s);
  const bool printed = s.tracking().count() > 0, at_speed = s.meanSpeed_m_s() > 0.0;
  const bool estimated = s.estimateError().count() > 0, fk = s.states() > 0;
  j["machine_time_s"] = loop.machineTime();
  j["layers_requested"] = s.layersRequested();
  j["layers_printed"] = s.layersPrinted();
  j["tracking"] = {{"mean_mm", mm(s.tracking().mean(), printed)},
                   {"std_mm", mm(s.tracking().stddev(), printed)},
                   {"max_mm", mm(s.tracking().maxAbs(), printed)},
                   {"max_at_s_m", number(v["tracking_max_at_s_m"], printed)}};
  j["speed"] = {{"mean_cm_s", number(100.0 * s.meanSpeed_m_s(), at_speed)},
                {"error_percent",
                 number(100.0 * (s.meanSpeed_m_s() - s.speedSet_m_s()) / s.speedSet_m_s(), at_speed)}};
  j["b_estimate"] = {{"mean_mm", mm(s.estimateError().mean(), estimated)},
                     {"max_mm", mm(s.estimateError().maxAbs(), estimated)}};
  j["fk"] = {{"certified_fraction", number(double(s.certifiedStates()) / std::max(1L, s.states()), fk)},
             {"p999_us", number(s.fkTimeQuantiles_us().quantile(0.999), fk)},
             {"max_us", number(s.fkTime_us().maxAbs(), fk)},
             {"mean_us", number(s.fkTime_us().mean(), fk)},
             {"cpu_max_us", number(s.fkCpuTime_us().maxAbs(), fk)},
             {"cpu_mean_us", number(s.fkCpuTime_us().mean(), fk)},
             {"states", s.states()}};
  j["stops"] = json::object();
  for (const auto& stop : s.stops())
  {
    j["stops"][stop.first] = stop.second;
  }
  j["light_barrier_crossings"] = loop.lightBarrierCrossings();
  j["refills"] = loop.refills();
  j["powder_laid_kg"] = v["powder_laid_kg"];
  j["lidar_fix"] = {{"rms_mm", mm(v["localisation_rms_m"])}, {"max_mm", mm(v["localisation_max_m"])}};
  j["height_fix"] = {{"max_mm", mm(v["height_error_max_m"])}};
  j["slack_identified_fraction"] = v["slack_identified_fraction"];
  j["drum_radius_error_rms_mm"] = mm(v["drum_radius_error_rms_m"]);
  j["yaw_error_max_deg"] = v["yaw_error_max_rad"] * 180.0 / M_PI;
  j["static_fix_error_mm"] = mm(loop.staticFixError());
  // The tallest powder (the ridges at the crossings grow fastest).
  j["powder_peak_mm"] = mm(loop.machine().sensors().deposition().map().maxHeight());
  j["missed_goals"] = s.missedGoals();
  if (!loop.finished())
  {
    j["missed_goals"].push_back(std::string("not finished (") +
                                control::toString(loop.controller().supervisor().phase()) + ")");
  }
  j["trajectory"]["name"] = loop.trajectoryName();
  j["trajectory"]["length_m"] = loop.controller().trajectory().length_m();
}
}  // namespace

json simulateSummaryJson(const closed_loop::ClosedLoop* loop,
                         const closed_loop::ClosedLoopOptions& options, const SimulateRunFacts& facts)
{
  const bool passed = loop != nullptr && loop->finished() && loop->scorer().passed() &&
                      facts.error.empty() && facts.stopped_by.empty();
  json j = {{"result", passed ? "PASS" : "FAIL"},
            {"finished", loop != nullptr && loop->finished()},
            {"machine_time_s", nullptr},
            {"wall_time_s", facts.wall_s},
            {"setup_wall_s", facts.setup_s},
            {"layers_requested", nullptr},
            {"layers_printed", nullptr},
            {"trajectory", {{"file", options.trajectory_path}, {"name", nullptr}, {"length_m", nullptr}}},
            {"seed", options.seed},
            {"variant", variantName(options.ablations)},
            {"ablation", closed_loop::ablationName(options.ablations)},
            {"duration_s", options.duration_s},
            {"light_barrier_rate_per_hour", options.light_barrier_rate_per_hour},
            {"tracking", {{"mean_mm", nullptr}, {"std_mm", nullptr}, {"max_mm", nullptr}}},
            {"speed", {{"mean_cm_s", nullptr}, {"error_percent", nullptr}}},
            {"b_estimate", {{"mean_mm", nullptr}, {"max_mm", nullptr}}},
            {"fk", {{"certified_fraction", nullptr}, {"p999_us", nullptr}, {"max_us", nullptr}}},
            {"stops", json::object()},
            {"light_barrier_crossings", nullptr},
            {"refills", nullptr},
            {"rss_mb", {{"after_setup", facts.rss_after_setup_mb}, {"end", facts.rss_end_mb},
                        {"peak", facts.rss_peak_mb}}},
            {"missed_goals", json::array()},
            {"error", facts.error.empty() ? json(nullptr) : json(facts.error)},
            {"stopped_by", facts.stopped_by.empty() ? json(nullptr) : json(facts.stopped_by)},
            {"layers", json::array()}};
  if (loop != nullptr)
  {
    addMeasurements(*loop, &j);
    j["layers"] = layersJson(*loop, facts);
  }
  if (!facts.error.empty())
  {
    j["missed_goals"].push_back("error: " + facts.error);
  }
  if (!facts.stopped_by.empty())
  {
    j["missed_goals"].push_back("stopped by " + facts.stopped_by);
  }
  return j;
}

bool writeJsonFile(const std::string& path, const json& value, std::string* error)
{
  const std::string tmp = path + ".tmp" + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::trunc);
    // Invalid UTF-8 in a text (a file name) becomes U+FFFD rather than an exception.
    out << value.dump(1, ' ', false, json::error_handler_t::replace) << '\n';
    out.flush();
    if (!out)
    {
      std::remove(tmp.c_str());
      *error = "cannot write " + tmp;
      return false;
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
  {
    std::remove(tmp.c_str());
    *error = "cannot rename " + tmp + " to " + path;
    return false;
  }
  return true;
}

}  // namespace tools
}  // namespace cdpr_printer
