#include "cdpr_printer/estimation/drum_radius_estimator.h"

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
      return "winch turned too little";
    case RadiusUpdate::kUpdated:
      return "updated";
    case RadiusUpdate::kRejected:
      return "rejected";
    case RadiusUpdate::kNoPayout:
      return "no pay-out";
  }
  return "unknown";
}

DrumRadiusEstimator::DrumRadiusEstimator(const DrumRadiusConfig& config) : config_(config)
{
  reset(config.initial_radius_m);
}

void DrumRadiusEstimator::reset(double radius_m)
{
  const double s = config_.initial_relative_sigma * radius_m;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    radius_m_[k] = radius_m;
    variance_m2_[k] = s * s;
    anchored_[k] = false;
    updates_[k] = rejections_[k] = 0;
    last_measurement_m_[k] = 0.0;
  }
}

void DrumRadiusEstimator::dropAnchors()
{
  anchored_.fill(false);
}

double DrumRadiusEstimator::sigma(int cable) const
{
  return std::sqrt(variance_m2_[cable]);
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
      // The chain of fixes is broken for this cable: the next pair starts afresh.
      anchored_[k] = false;
      out[k] = RadiusUpdate::kNoPayout;
      continue;
    }
    if (!anchored_[k])
    {
      anchored_[k] = true;
      anchor_turns_[k] = drum_turns[k];
      anchor_payout_m_[k] = payout_m[k];
      out[k] = RadiusUpdate::kAnchored;
      continue;
    }
    const double d_turns = drum_turns[k] - anchor_turns_[k];
    const double d_payout = payout_m[k] - anchor_payout_m_[k];
    const double d_angle = 2.0 * M_PI * d_turns;
    if (std::abs(d_angle) * radius_m_[k] < config_.min_payout_change_m)
    {
      out[k] = RadiusUpdate::kTooSmall;
      continue;
    }
    anchor_turns_[k] = drum_turns[k];
    anchor_payout_m_[k] = payout_m[k];
    const double measured = std::abs(d_payout / d_angle);
    last_measurement_m_[k] = measured;
    // Coiling irregularity accumulated over the turns since the last update.
    const double walk = config_.radius_walk_m_per_sqrt_turn;
    variance_m2_[k] += walk * walk * std::abs(d_turns);
    // Two fixes' pay-out noise over the angle turned.
    const double sigma_meas = std::sqrt(2.0) * config_.payout_sigma_m / std::abs(d_angle);
    const double r_meas = sigma_meas * sigma_meas;
    const double innovation = measured - radius_m_[k];
    const bool sign_ok = d_payout * d_turns > 0.0;  // a positive motor turn pays out
    const bool range_ok = measured >= config_.min_radius_m && measured <= config_.max_radius_m;
    const double gate = config_.gate_sigma * config_.gate_sigma * (variance_m2_[k] + r_meas);
    const bool gate_ok = innovation * innovation <= gate;
    if (!sign_ok || !range_ok || !gate_ok)
    {
      ++rejections_[k];
      // Repeated refusals mean the filter is too sure of itself (a layer change): widen it.
      if (sign_ok && range_ok)
      {
        variance_m2_[k] *= 2.0;
      }
      out[k] = RadiusUpdate::kRejected;
      continue;
    }
    const double gain = variance_m2_[k] / (variance_m2_[k] + r_meas);
    radius_m_[k] += gain * innovation;
    variance_m2_[k] *= 1.0 - gain;
    ++updates_[k];
    out[k] = RadiusUpdate::kUpdated;
  }
  return out;
}

}  // namespace estimation
}  // namespace cdpr_printer
