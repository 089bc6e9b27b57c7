// Simulated winch drum with irregular coiling: motor angle -> drum angle (x reduction) ->
// pay-out of unstrained cable. The cable is not guided on the drum, so the layers have a
// random number of turns and a random rise; the effective radius (d pay-out / d drum angle)
// therefore changes by several percent over the workspace, which is what the controller's
// radius estimator has to cope with.
#ifndef CDPR_PRINTER_SIM_WINCH_DRUM_H
#define CDPR_PRINTER_SIM_WINCH_DRUM_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/plant_config.h"

#include <cstdint>
#include <vector>

namespace cdpr_printer
{
namespace sim
{
class WinchDrum
{
public:
  /// Builds the coil profile for `coiling.cable_length_m` of cable; `seed` picks the layers.
  WinchDrum(const core::WinchConfig& winch, double cable_diameter_m, const CoilingConfig& coiling,
            std::uint64_t seed);

  /// Sign convention: a positive motor angle increment PAYS OUT cable.
  /// Sets the motor angle at which `payout_m` of cable is off the drum.
  /// Returns false (and changes nothing) when payout_m is outside [0, cable_length).
  bool setReference(double motor_angle_rad, double payout_m);

  /// Unstrained cable off the drum (m) at this motor angle. Clamped to [0, cable_length]
  /// (drum full / empty); `clamped` tells.
  double payout(double motor_angle_rad, bool* clamped = nullptr) const;
  /// Inverse of payout() (exact to ~1e-12 m).
  double motorAngleForPayout(double payout_m) const;
  /// True radius at which the cable leaves the drum: d payout / d drum angle (m).
  double effectiveRadius(double motor_angle_rad) const;

  /// Coil profile, as a function of the wound angle psi (rad of drum rotation from empty).
  double radiusAtWoundAngle(double psi_rad) const;
  double coiledLength(double psi_rad) const;
  double woundAngleForCoiledLength(double coiled_m) const;

  double cableLength() const { return cable_length_m_; }

private:
  double woundAngle(double motor_angle_rad) const;

  // Continuous, piecewise-linear radius r(psi) through these knots; the coiled length is its
  // exact integral (piecewise quadratic), so pay-out is C1, strictly monotonic, invertible.
  std::vector<double> knot_psi_rad_;
  std::vector<double> knot_radius_m_;
  std::vector<double> knot_coiled_m_;
  double cable_length_m_;
  double reduction_;
  double max_psi_rad_;
  // Wound angle at motor angle reference_motor_rad_.
  double reference_motor_rad_ = 0.0;
  double reference_psi_rad_;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_WINCH_DRUM_H
