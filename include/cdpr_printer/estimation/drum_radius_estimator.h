// Mean winch drum radius of each cable from the lidar state fixes (DESIGN.md, point 5):
//   r_k = |dPayout_k / (2 pi dTheta_k)|, theta in drum turns = motor turns x reduction,
// the pay-outs from the IK at the fixes. Taken in the least-squares sense over the last
// `window` fixes (the slope of pay-out against drum angle), so that the 2-3 mm noise of each
// fix averages out instead of entering one pair at a time, and used only once those fixes
// span enough pay-out to be well conditioned. The window forgets: the coiling is irregular
// and the radius changes as layers build. ROS-free, allocation-free.
#ifndef CDPR_PRINTER_ESTIMATION_DRUM_RADIUS_ESTIMATOR_H
#define CDPR_PRINTER_ESTIMATION_DRUM_RADIUS_ESTIMATOR_H

#include "cdpr_printer/core/kinematics.h"

#include <array>

namespace cdpr_printer
{
namespace estimation
{
constexpr int kMaxRadiusWindow = 64;

struct DrumRadiusConfig
{
  double initial_radius_m = 0.065;
  /// 1-sigma of the initial radius, relative (until the first estimate).
  double initial_relative_sigma = 0.05;
  /// Plausible radii (bare core .. full drum); an estimate outside is rejected.
  double min_radius_m = 0.02;
  double max_radius_m = 0.15;
  /// The fixes of the window must span at least this much pay-out (m).
  double min_payout_change_m = 0.1;
  /// Fixes in the least-squares window (<= kMaxRadiusWindow), and the fewest it needs.
  int window = 30;
  int min_fixes = 8;
  /// Largest change of the radius per fix, relative: the coil does not change by percents
  /// in a second, a fit over a few noisy or mis-anchored fixes can.
  double max_relative_step = 0.01;
  /// 1-sigma of a fix's pay-out (lidar noise projected on the cable) (m), for the sigma.
  double payout_sigma_m = 0.003;
};

enum class RadiusUpdate
{
  kAnchored,  // first fix of the window: nothing to compare with yet
  kTooSmall,  // the fixes do not span enough pay-out yet
  kUpdated,
  kRejected,  // implausible slope (sign or range): the previous radius is kept
  kNoPayout   // this fix gave no pay-out for the cable
};
const char* toString(RadiusUpdate update);

class DrumRadiusEstimator
{
public:
  explicit DrumRadiusEstimator(const DrumRadiusConfig& config = DrumRadiusConfig());

  /// Restarts every cable at the given radius (empty windows).
  void reset(double radius_m);
  /// Forgets the fixes (after a jump of the state: old and new fixes do not agree).
  void dropAnchors();

  /// A fix: the drum angle of each winch (turns, signed: positive pays out) and the pay-out
  /// from the IK at the fixed pose; `known[k]` false skips cable k (e.g. a barely loaded
  /// cable whose length is not determined at the fix).
  std::array<RadiusUpdate, core::kNumCables> addFix(
      const core::CableArray& drum_turns, const core::CableArray& payout_m,
      const std::array<bool, core::kNumCables>& known);

  double radius(int cable) const { return radius_m_[cable]; }
  const core::CableArray& radii() const { return radius_m_; }
  /// 1-sigma of each radius (m).
  double sigma(int cable) const { return sigma_m_[cable]; }
  long updates(int cable) const { return updates_[cable]; }
  long rejections(int cable) const { return rejections_[cable]; }
  /// The last least-squares radius, accepted or not (m).
  double lastMeasurement(int cable) const { return last_measurement_m_[cable]; }
  const DrumRadiusConfig& config() const { return config_; }

private:
  struct Window
  {
    std::array<double, kMaxRadiusWindow> turns{};
    std::array<double, kMaxRadiusWindow> payout{};
    int head = 0;
    int size = 0;
  };

  DrumRadiusConfig config_;
  int window_;
  core::CableArray radius_m_{};
  core::CableArray sigma_m_{};
  std::array<Window, core::kNumCables> fixes_;
  std::array<long, core::kNumCables> updates_{};
  std::array<long, core::kNumCables> rejections_{};
  core::CableArray last_measurement_m_{};
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_DRUM_RADIUS_ESTIMATOR_H
