#include "cdpr_printer/estimation/drum_radius_estimator.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace estimation
{
const char* toString(RadiusUpdate update)
{
  switch (update)
  {
    case RadiusUpdate::kAnchored:
      return "anchored";
    case RadiusUpdate::kTooSmall:
      return "fixes span too little pay-out";
    case RadiusUpdate::kUpdated:
      return "updated";
    case RadiusUpdate::kRejected:
      return "rejected";
    case RadiusUpdate::kNoPayout:
      return "no pay-out";
  }
  return "unknown";
}

DrumRadiusEstimator::DrumRadiusEstimator(const DrumRadiusConfig& config)
  : config_(config), window_(std::max(2, std::min(config.window, kMaxRadiusWindow)))
{
  reset(config.initial_radius_m);
}

void DrumRadiusEstimator::reset(double radius_m)
{
  for (int k = 0; k < core::kNumCables; ++k)
  {
    radius_m_[k] = radius_m;
    sigma_m_[k] = config_.initial_relative_sigma * radius_m;
    fixes_[k] = Window();
    updates_[k] = rejections_[k] = 0;
    last_measurement_m_[k] = 0.0;
  }
}

void DrumRadiusEstimator::dropAnchors()
{
  for (Window& w : fixes_)
  {
    w = Window();
  }
}

std::array<RadiusUpdate, core::kNumCables> DrumRadiusEstimator::addFix(
    const core::CableArray& drum_turns, const core::CableArray& payout_m,
    const std::array<bool, core::kNumCables>& known)
{
  std::array<RadiusUpdate, core::kNumCables> out;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    if (!known[k] || !std::isfinite(payout_m[k]) || !std::isfinite(drum_turns[k]))
    {
      out[k] = RadiusUpdate::kNoPayout;
      continue;
    }
    Window& w = fixes_[k];
    w.turns[w.head] = drum_turns[k];
    w.payout[w.head] = payout_m[k];
    w.head = (w.head + 1) % window_;
    w.size = std::min(w.size + 1, window_);
    if (w.size < 2)
    {
      out[k] = RadiusUpdate::kAnchored;
      continue;
    }
    double mean_t = 0.0, mean_p = 0.0, lo = w.turns[0], hi = w.turns[0];
    for (int i = 0; i < w.size; ++i)
    {
      mean_t += w.turns[i] / w.size;
      mean_p += w.payout[i] / w.size;
      lo = std::min(lo, w.turns[i]);
      hi = std::max(hi, w.turns[i]);
    }
    if (w.size < config_.min_fixes ||
        2.0 * M_PI * (hi - lo) * radius_m_[k] < config_.min_payout_change_m)
    {
      out[k] = RadiusUpdate::kTooSmall;
      continue;
    }
    double s_tt = 0.0, s_tp = 0.0;
    for (int i = 0; i < w.size; ++i)
    {
      const double dt = w.turns[i] - mean_t;
      s_tt += dt * dt;
      s_tp += dt * (w.payout[i] - mean_p);
    }
    // Pay-out per drum turn is 2 pi r; a positive motor turn pays out, so the slope is > 0.
    const double slope = s_tp / s_tt;
    const double measured = slope / (2.0 * M_PI);
    last_measurement_m_[k] = measured;
    if (!(measured >= config_.min_radius_m && measured <= config_.max_radius_m))
    {
      ++rejections_[k];
      out[k] = RadiusUpdate::kRejected;
      continue;
    }
    const double step = config_.max_relative_step * radius_m_[k];
    radius_m_[k] += std::max(-step, std::min(step, measured - radius_m_[k]));
    sigma_m_[k] = config_.payout_sigma_m / (2.0 * M_PI * std::sqrt(s_tt));
    ++updates_[k];
    out[k] = RadiusUpdate::kUpdated;
  }
  return out;
}

}  // namespace estimation
}  // namespace cdpr_printer
