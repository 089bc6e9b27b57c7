#include "cdpr_printer/estimation/state_estimator.h"

#include "state_estimator_detail.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace estimation
{
using detail::drumTurns;
using detail::freeSpanFromPayout;
using detail::kTwoPi;
using detail::leastLoaded;

FixResult StateEstimator::applyFix(double stamp_s, const Eigen::Vector3d& measured,
                                   const Eigen::Vector3d& variance, bool xy)
{
  FixResult res;
  HistoryEntry h;
  if (!historyAt(stamp_s, &h) || !h.has_b)
  {
    ++counters_.fixes_too_old;
    res.outcome = FixOutcome::kTooOld;
    res.message = "fix older than the state history or the first anchor";
    return res;
  }
  const Eigen::Vector3d mask = xy ? Eigen::Vector3d(1, 1, 0) : Eigen::Vector3d(0, 0, 1);
  const Eigen::Vector3d innovation = (measured - h.b).cwiseProduct(mask);
  res.innovation_m = innovation;
  bool hard = false;
  if (innovation.norm() > config_.max_innovation_m)
  {
    ++counters_.fixes_rejected;
    if (++consecutive_rejections_[xy ? 0 : 1] < config_.reanchor_after_rejections)
    {
      last_fix_rejected_[xy ? 0 : 1] = true;
      res.outcome = FixOutcome::kRejected;
      res.message = "fix too far from the estimate";
      return res;
    }
    // The fixes agree with each other, not with the encoders: believe the lidar.
    hard = true;
  }
  consecutive_rejections_[xy ? 0 : 1] = 0;
  last_fix_rejected_[xy ? 0 : 1] = false;
  const double floor = config_.min_fix_sigma_m * config_.min_fix_sigma_m;
  // How many standard deviations the innovation is, state and fix together.
  double sigmas_sq = 0.0;
  for (int a = 0; a < 3; ++a)
  {
    if (mask[a] != 0.0)
    {
      sigmas_sq += innovation[a] * innovation[a] /
                   (state_.b_covariance_m2(a, a) + std::max(floor, variance[a]));
    }
  }
  const double sigmas = std::sqrt(sigmas_sq);
  const bool outlying = config_.outlier_sigma > 0.0 && sigmas > config_.outlier_sigma;
  // Outlying again and again is the encoders drifting, not bad scans: then no weight.
  int& outlying_run = consecutive_outliers_[xy ? 0 : 1];
  outlying_run = outlying ? outlying_run + 1 : 0;
  const double weight = outlying && outlying_run <= 2 ? config_.outlier_sigma / sigmas : 1.0;
  res.outlier_weight = weight;
  Eigen::Vector3d gain = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a)
  {
    if (mask[a] == 0.0)
    {
      continue;
    }
    const double p = state_.b_covariance_m2(a, a);
    const double r = std::max(floor, variance[a]);
    // The encoders' error between fixes is mostly systematic (a radius error integrates into
    // a ramp), which a random-walk model under-weights: the gain has a floor.
    gain[a] = hard ? 1.0 : weight * std::max(config_.min_fix_gain, p / (p + r));
    fix_variance_m2_[a] = hard ? r : (1.0 - gain[a]) * p + gain[a] * gain[a] * r;
  }
  const Eigen::Vector3d correction = gain.cwiseProduct(innovation);
  res.correction_m = correction;
  const char* why = "";
  // A full anchor while the lengths are provisional or the last FK did not certify (its J^-1
  // is stale); else the shift along the cables' tangents.
  const bool shift = !hard && !provisional_ && state_.fk_certified;
  if (!(shift ? shiftAnchor(h, correction, &why) : anchorAt(h, h.b + correction, false, &why)))
  {
    res.outcome = FixOutcome::kInvalid;
    res.message = why;
    return res;
  }
  shiftHistory(correction);
  fk_state_.b_m += correction;
  anchor_step_pending_ = true;
  if (xy)
  {
    pose_fix_t_ = stamp_s;
    drift_xy_m_.fill(0.0);
  }
  else
  {
    height_fix_t_ = stamp_s;
    drift_z_m_.fill(0.0);
  }
  if (hard)
  {
    ++counters_.reanchors;
    radius_.dropAnchors();
  }
  // Drum radii from the raw fixes (not the fused state, which follows the encoders).
  if (xy && config_.estimate_radius && !hard)
  {
    const Eigen::Vector3d raw(measured.x(), measured.y(), h.b.z() + correction.z());
    AnchorPayouts a;
    if (anchorPayouts(raw, slackAt(h.t), false, &a))
    {
      res.radius = radius_.addFix(h.turns, a.payout_m, a.known);
    }
  }
  res.outcome = hard ? FixOutcome::kAnchored : FixOutcome::kUpdated;
  res.message = hard ? "re-anchored on the lidar after repeated refusals" : "ok";
  return res;
}

FixResult StateEstimator::onPoseFix(const PoseFix& fix)
{
  FixResult res;
  if (!std::isfinite(fix.stamp_s) || !std::isfinite(fix.x_m) || !std::isfinite(fix.y_m) ||
      !std::isfinite(fix.var_x_m2) || !std::isfinite(fix.var_y_m2) || fix.var_x_m2 < 0.0 ||
      fix.var_y_m2 < 0.0)
  {
    res.message = "non-finite x-y fix";
    return res;
  }
  ++counters_.pose_fixes;
  if (!anchored_)
  {
    first_pose_ = fix;
    pending_pose_ = true;
    tryFirstAnchor(&res);
    return res;
  }
  state_.yaw_rad = std::isfinite(fix.yaw_rad) ? fix.yaw_rad : state_.yaw_rad;
  return applyFix(fix.stamp_s, Eigen::Vector3d(fix.x_m, fix.y_m, 0.0),
                  Eigen::Vector3d(fix.var_x_m2, fix.var_y_m2, 0.0), true);
}

FixResult StateEstimator::onHeightFix(const HeightFix& fix)
{
  FixResult res;
  if (!std::isfinite(fix.stamp_s) || !std::isfinite(fix.z_m) || !std::isfinite(fix.var_m2) ||
      fix.var_m2 < 0.0)
  {
    res.message = "non-finite height fix";
    return res;
  }
  ++counters_.height_fixes;
  if (!anchored_)
  {
    first_height_ = fix;
    pending_height_ = true;
    tryFirstAnchor(&res);
    return res;
  }
  return applyFix(fix.stamp_s, Eigen::Vector3d(0.0, 0.0, fix.z_m),
                  Eigen::Vector3d(0.0, 0.0, fix.var_m2), false);
}

}  // namespace estimation
}  // namespace cdpr_printer
