#include "cdpr_printer/sim/winch_drum.h"

#include "cdpr_printer/sim/split_mix64.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cdpr_printer
{
namespace sim
{
namespace
{
/// The segment [k, k + 1] of the increasing knots that holds x (the first or the last one
/// beyond the ends).
std::size_t segmentOf(const std::vector<double>& knots, double x)
{
  auto it = std::upper_bound(knots.begin(), knots.end(), x);
  return std::min<std::size_t>(std::max<std::ptrdiff_t>(it - knots.begin(), 1) - 1,
                               knots.size() - 2);
}
}  // namespace

WinchDrum::WinchDrum(const core::WinchConfig& winch, double cable_diameter_m,
                     const CoilingConfig& coiling, std::uint64_t seed)
  : cable_length_m_(coiling.cable_length_m), reduction_(winch.reduction)
{
  if (!(cable_diameter_m > 0.0) || !(winch.drum_width_m > cable_diameter_m) ||
      !(winch.drum_core_radius_m > 0.0) || !(coiling.cable_length_m > 0.0) ||
      !(winch.reduction > 0.0))
  {
    throw std::invalid_argument("WinchDrum: invalid drum or cable dimensions");
  }
  SplitMix64 rng(seed);
  const double nominal_turns = winch.drum_width_m / cable_diameter_m;
  const double two_pi = 2.0 * M_PI;

  // Layer by layer: a flat part (with a random bulge: the cable riding on itself), then a
  // climb of climb_turns to the next layer. Knots in wound angle; the first cable centre is
  // half a diameter above the core.
  double psi = 0.0;
  double base = winch.drum_core_radius_m + 0.5 * cable_diameter_m;
  knot_psi_rad_.push_back(0.0);
  knot_radius_m_.push_back(base);
  knot_coiled_m_.push_back(0.0);
  auto add_knot = [this](double psi_rad, double radius_m)
  {
    const double dpsi = psi_rad - knot_psi_rad_.back();
    knot_coiled_m_.push_back(knot_coiled_m_.back() +
                             0.5 * dpsi * (radius_m + knot_radius_m_.back()));
    knot_psi_rad_.push_back(psi_rad);
    knot_radius_m_.push_back(radius_m);
  };
  // Wind 5% more than the cable length so that the full length is inside the profile.
  while (knot_coiled_m_.back() < 1.05 * cable_length_m_)
  {
    const double turns = std::max(
        coiling.climb_turns + 1.0,
        nominal_turns * coiling.layer_fill * (1.0 + coiling.layer_turns_spread * rng.symmetric()));
    const double bulge = coiling.layer_bulge_max * cable_diameter_m * rng.uniform();
    const double rise = cable_diameter_m * coiling.layer_pitch_factor *
                        (1.0 + coiling.layer_pitch_spread * rng.symmetric());
    // Where in the flat part the bulge peaks.
    const double peak = 0.2 + 0.6 * rng.uniform();
    const double flat_turns = turns - coiling.climb_turns;
    add_knot(psi + two_pi * flat_turns * peak, base + bulge);
    add_knot(psi + two_pi * flat_turns, base + 0.5 * bulge);
    psi += two_pi * turns;
    base += std::max(rise, 0.5 * bulge + 0.1 * cable_diameter_m);
    add_knot(psi, base);
  }
  max_psi_rad_ = knot_psi_rad_.back();
  // Default reference: motor angle 0 with half the cable paid out.
  reference_psi_rad_ = woundAngleForCoiledLength(0.5 * cable_length_m_);
}

double WinchDrum::radiusAtWoundAngle(double psi_rad) const
{
  const double psi = std::min(std::max(psi_rad, 0.0), max_psi_rad_);
  const std::size_t k = segmentOf(knot_psi_rad_, psi);
  const double t = (psi - knot_psi_rad_[k]) / (knot_psi_rad_[k + 1] - knot_psi_rad_[k]);
  return knot_radius_m_[k] + t * (knot_radius_m_[k + 1] - knot_radius_m_[k]);
}

double WinchDrum::coiledLength(double psi_rad) const
{
  const double psi = std::min(std::max(psi_rad, 0.0), max_psi_rad_);
  const std::size_t k = segmentOf(knot_psi_rad_, psi);
  const double dpsi = psi - knot_psi_rad_[k];
  const double slope =
      (knot_radius_m_[k + 1] - knot_radius_m_[k]) / (knot_psi_rad_[k + 1] - knot_psi_rad_[k]);
  return knot_coiled_m_[k] + dpsi * (knot_radius_m_[k] + 0.5 * slope * dpsi);
}

double WinchDrum::woundAngleForCoiledLength(double coiled_m) const
{
  const double c = std::min(std::max(coiled_m, 0.0), knot_coiled_m_.back());
  const std::size_t k = segmentOf(knot_coiled_m_, c);
  // Solve r0 x + slope x^2 / 2 = c - c_k for x in [0, dpsi_k], in the cancellation-free form.
  const double r0 = knot_radius_m_[k];
  const double slope =
      (knot_radius_m_[k + 1] - knot_radius_m_[k]) / (knot_psi_rad_[k + 1] - knot_psi_rad_[k]);
  const double rest = c - knot_coiled_m_[k];
  const double x = 2.0 * rest / (r0 + std::sqrt(std::max(r0 * r0 + 2.0 * slope * rest, 0.0)));
  return knot_psi_rad_[k] + x;
}

double WinchDrum::woundAngle(double motor_angle_rad) const
{
  return reference_psi_rad_ - reduction_ * (motor_angle_rad - reference_motor_rad_);
}

bool WinchDrum::setReference(double motor_angle_rad, double payout_m)
{
  if (!std::isfinite(motor_angle_rad) || !(payout_m >= 0.0) || !(payout_m < cable_length_m_))
  {
    return false;
  }
  reference_motor_rad_ = motor_angle_rad;
  reference_psi_rad_ = woundAngleForCoiledLength(cable_length_m_ - payout_m);
  return true;
}

double WinchDrum::payout(double motor_angle_rad, bool* clamped) const
{
  const double psi = woundAngle(motor_angle_rad);
  const double p = cable_length_m_ - coiledLength(psi);
  // Beyond the ends: the drum is empty (psi < 0) or holds more than the whole cable.
  const bool out = !(psi >= 0.0) || !(p >= 0.0);
  if (clamped != nullptr)
  {
    *clamped = out;
  }
  return std::min(std::max(p, 0.0), cable_length_m_);
}

double WinchDrum::motorAngleForPayout(double payout_m) const
{
  const double psi = woundAngleForCoiledLength(cable_length_m_ - payout_m);
  return reference_motor_rad_ + (reference_psi_rad_ - psi) / reduction_;
}

double WinchDrum::effectiveRadius(double motor_angle_rad) const
{
  return radiusAtWoundAngle(woundAngle(motor_angle_rad));
}

}  // namespace sim
}  // namespace cdpr_printer
