// The referee's side of the lockstep run: the per-layer errors of the estimate (B, the
// clearance above the powder, the structure model) and the summary.
#include "cdpr_printer/closed_loop/closed_loop.h"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <utility>

namespace cdpr_printer
{
namespace closed_loop
{
namespace est = estimation;

std::string ablationName(const Ablations& a)
{
  std::string name;
  for (const auto& [on, switch_name] :
       {std::pair<bool, const char*>{a.constant_radius, "constant-radius"},
        {a.no_slack_regulation, "no-slack-regulation"},
        {a.no_tilt_correction, "no-tilt-correction"},
        {a.ideal_cables, "ideal-cables"}})
  {
    if (on)
    {
      name += (name.empty() ? "" : ", ") + std::string(switch_name);
    }
  }
  return name.empty() ? "none (the method)" : name;
}

void ClosedLoop::noteLayerError(const est::EstimatedState& s)
{
  if (!printing_ || !have_truth_ || !s.valid() || layer_ <= 0)
  {
    return;
  }
  LayerEstimateError& e = layerError(layer_);
  const Eigen::Vector3d error = s.robot.b_m - truth_b_;
  const double d = error.norm();
  ++e.states;
  e.mean_m += (d - e.mean_m) / static_cast<double>(e.states);
  e.mean_error_m += (error - e.mean_error_m) / static_cast<double>(e.states);
  e.max_m = std::max(e.max_m, d);
  if (std::isfinite(fictive_height_m_) && std::isfinite(truth_powder_m_))
  {
    e.clearance_error_m.add((s.robot.b_m.z() - fictive_height_m_) - (truth_b_.z() - truth_powder_m_));
  }
}

LayerEstimateError& ClosedLoop::layerError(int layer)
{
  if (layer_errors_.empty() || layer_errors_.back().layer < layer)
  {
    layer_errors_.push_back(LayerEstimateError());  // once per layer
    layer_errors_.back().layer = layer;
  }
  for (auto it = layer_errors_.rbegin(); it != layer_errors_.rend(); ++it)
  {
    if (it->layer == layer)
    {
      return *it;
    }
  }
  // A layer older than the last one seen without an entry of its own: kept in order.
  auto at = std::find_if(layer_errors_.begin(), layer_errors_.end(),
                         [layer](const LayerEstimateError& x) { return x.layer > layer; });
  at = layer_errors_.insert(at, LayerEstimateError());
  at->layer = layer;
  return *at;
}

void ClosedLoop::scoreEndedLayers()
{
  const sim::HeightMap& powder = machine_->sensors().deposition().map();
  for (const EndedLayer& ended : ended_layers_)
  {
    layerError(ended.layer).structure = scoreStructure(ended.model, powder);
    if (!options_.pcd_directory.empty())
    {
      char name[32];
      std::snprintf(name, sizeof(name), "/truth_%03d.pcd", ended.layer);
      std::string error;
      if (!est::writePcd(options_.pcd_directory + name, powderPoints(powder), &error))
      {
        std::fprintf(stderr, "cdpr_simulate: %s\n", error.c_str());
      }
    }
  }
  ended_layers_.clear();
}

std::string ClosedLoop::summary(double wall_s) const
{
  const double sim_s = first_truth_s_ >= 0.0 ? last_truth_s_ - first_truth_s_ : 0.0;
  std::string text =
      referee::mainJobHeader(trajectory_name_, layers_requested_, trajectory_config_.layers) +
      "ablation                    " + ablationName(options_.ablations) + "\n" +
      scorer_.summary(sim_s, wall_s);
  if (!finished_)
  {
    text += "run                         did not finish (" +
            std::string(control::toString(controller_->supervisor().phase())) + ")\n";
  }
  return text;
}

}  // namespace closed_loop
}  // namespace cdpr_printer
