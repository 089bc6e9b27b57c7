// Mean winch drum radius of each cable between two lidar state fixes (DESIGN.md, point 5):
//   r_k = |dPayout_k / (2 pi dTheta_k)|, theta in drum turns = motor turns x reduction,
// the pay-outs from the IK at both fixes. A pair of fixes is used only when the winch turned
// enough for the fixes' noise to matter little; the measurements are filtered by a scalar
// Kalman filter whose process noise per drum turn models the irregular coiling (the radius
// changes as layers build). ROS-free, allocation-free.
#ifndef CDPR_PRINTER_ESTIMATION_DRUM_RADIUS_ESTIMATOR_H
#define CDPR_PRINTER_ESTIMATION_DRUM_RADIUS_ESTIMATOR_H

#include "cdpr_printer/core/kinematics.h"

#include <array>

namespace cdpr_printer
{
namespace estimation
{
struct DrumRadiusConfig
{
  double initial_radius_m = 0.035;
  /// 1-sigma of the initial radius, relative.
  double initial_relative_sigma = 0.05;
  /// Plausible radii (bare core .. full drum); a measurement outside is rejected.
  double min_radius_m = 0.02;
  double max_radius_m = 0.10;
  /// A fix pair is used when the pay-out between the fixes is at least this (m).
  double min_payout_change_m = 0.08;
  /// 1-sigma of a fix's pay-out (lidar noise projected on the cable) (m).
  double payout_sigma_m = 0.003;
  /// Radius random walk per drum turn (m / sqrt(turn)): coiling irregularity.
  double radius_walk_m_per_sqrt_turn = 5e-4;
  /// Innovation gate (sigmas).
  double gate_sigma = 4.0;
};

enum class RadiusUpdate
{
  kAnchored,      // first fix (or re-anchored): nothing to compare with yet
  kTooSmall,      // the winch has not turned enough since the anchor
  kUpdated,
  kRejected,      // implausible measurement (sign, range or gate): anchor moved on
  kNoPayout       // this fix gave no pay-out for the cable
};
const char* toString(RadiusUpdate update);

class DrumRadiusEstimator
{
public:
  explicit DrumRadiusEstimator(const DrumRadiusConfig& config = DrumRadiusConfig());

  /// Restarts every cable at the given radius (no anchors).
  void reset(double radius_m);
  /// Forgets the anchors (the next fix re-anchors): after a gap or a jump of the state.
  void dropAnchors();

  /// A fix: the drum angle of each winch (turns, signed: positive pays out) and the pay-out
  /// from the IK at the fixed pose; `known[k]` false skips cable k (e.g. a slack cable whose
  /// length is not measured).
  std::array<RadiusUpdate, core::kNumCables> addFix(
      const core::CableArray& drum_turns, const core::CableArray& payout_m,
      const std::array<bool, core::kNumCables>& known);

  double radius(int cable) const { return radius_m_[cable]; }
  const core::CableArray& radii() const { return radius_m_; }
  /// 1-sigma of each radius (m).
  double sigma(int cable) const;
  long updates(int cable) const { return updates_[cable]; }
  long rejections(int cable) const { return rejections_[cable]; }
  /// The last accepted or rejected raw measurement (m).
  double lastMeasurement(int cable) const { return last_measurement_m_[cable]; }
  const DrumRadiusConfig& config() const { return config_; }

private:
  DrumRadiusConfig config_;
  core::CableArray radius_m_{};
  core::CableArray variance_m2_{};
  core::CableArray anchor_turns_{};
  core::CableArray anchor_payout_m_{};
  std::array<bool, core::kNumCables> anchored_{};
  std::array<long, core::kNumCables> updates_{};
  std::array<long, core::kNumCables> rejections_{};
  core::CableArray last_measurement_m_{};
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_DRUM_RADIUS_ESTIMATOR_H
