#include "cdpr_printer/estimation/state_estimator.h"

#include "state_estimator_detail.h"

#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/estimation/slack_detector.h"

#include <Eigen/LU>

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

bool StateEstimator::anchorPayouts(const Eigen::Vector3d& b, const SlackInput* slack,
                                   bool initial, AnchorPayouts* out) const
{
  const core::IkResult ik = core::solveIkAnywhere(model_, b, mass_kg_);
  const TautCableModel taut = tautCableModel(model_, b, mass_kg_);
  if (ik.count == 0 || !taut.ok)
  {
    return false;
  }
  // Which cable is slack: the detector's, else the least loaded of the last state.
  int slack_cable = -1;
  if (slack && slack->slack_cable >= 0 && slack->slack_cable < core::kNumCables)
  {
    slack_cable = slack->slack_cable;
  }
  else if (anchored_)
  {
    slack_cable = leastLoaded(fk_state_);
  }
  // The triplet without it; else the one whose weakest cable is strongest.
  int chosen = -1;
  double best_margin = -1.0;
  for (int s = 0; s < ik.count; ++s)
  {
    const core::TripletIkSolution& sol = ik.solutions[s];
    const bool has_slack = slack_cable >= 0 && (sol.taut[0] == slack_cable ||
                                                sol.taut[1] == slack_cable ||
                                                sol.taut[2] == slack_cable);
    if (slack_cable >= 0 && !has_slack)
    {
      chosen = s;
      break;
    }
    double margin = sol.cables[0].tension_b_n;
    for (int j = 1; j < 3; ++j)
    {
      margin = std::min(margin, sol.cables[j].tension_b_n);
    }
    if (margin > best_margin)
    {
      best_margin = margin;
      chosen = s;
    }
  }
  const core::TripletIkSolution& sol = ik.solutions[chosen];
  out->slack_cable = 0 + 1 + 2 + 3 - sol.taut[0] - sol.taut[1] - sol.taut[2];
  out->consistent = slack_cable < 0 || out->slack_cable == slack_cable;
  out->forces.b_m = b;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    out->known[k] = false;
    out->payout_m[k] = 0.0;
    int j = -1;
    for (int i = 0; i < 3; ++i)
    {
      j = sol.taut[i] == k ? i : j;
    }
    const bool measured = slack && slack->sensor_ok[k] && taut.known[k] &&
                          std::isfinite(slack->gamma_m_rad[k]);
    const double error = measured ? taut.gamma_t_rad[k] - slack->gamma_m_rad[k] : 0.0;
    // A barely loaded cable of the triplet (B near the line of two axes, where the slack
    // cable changes) sags by ~w^2 L^3 / (24 T^2), hypersensitive to B: its IK length is only
    // used when it is well loaded and its accelerometer agrees that it is taut.
    if (j >= 0 && sol.cables[j].tension_b_n >= config_.min_anchor_tension_n &&
        error <= config_.taut_gamma_tolerance_rad)
    {
      out->payout_m[k] = sol.cables[j].payout_m;
      out->known[k] = true;
      out->forces.fx_n[k] = sol.cables[j].fx_n;
      out->forces.fz_n[k] = sol.cables[j].fz_n;
      continue;
    }
    // Otherwise its length from its measured angle (the slack-cable catenary inverted), or,
    // on the very first anchor without any measurement, a little slack: the three others then
    // hold B where the fix says, whichever the slack cable really is.
    double extra = config_.provisional_extra_length_m;
    if (measured)
    {
      extra = slackExtraLength(model_, b, k, taut.l0_taut_m[k], slack->gamma_m_rad[k],
                               config_.max_extra_length_m);
    }
    else if (!initial || !taut.known[k])
    {
      continue;
    }
    if (!std::isfinite(extra))
    {
      continue;
    }
    const double l0 = taut.l0_taut_m[k] + extra;
    const core::CablePlane plane = core::cablePlane(model_.axis_points[k], b);
    const core::CatenarySolution cs =
        core::solvePulleyCable(plane, l0, model_.pulley_radius_m, model_.cable);
    if (!cs.ok())
    {
      continue;
    }
    out->payout_m[k] = core::cableStateFromForces(model_, k, cs.fx_n, cs.fz_n, l0).payout_m;
    out->known[k] = measured;
    out->forces.fx_n[k] = cs.fx_n;
    out->forces.fz_n[k] = cs.fz_n;
    if (initial)
    {
      out->known[k] = true;
    }
  }
  return true;
}

bool StateEstimator::anchorAt(const HistoryEntry& at, const Eigen::Vector3d& b, bool initial,
                              const char** why)
{
  AnchorPayouts a;
  const SlackInput* slack = slackAt(at.t);
  if (!anchorPayouts(b, slack, initial, &a))
  {
    *why = "no feasible triplet at the fixed pose";
    return false;
  }
  if (initial)
  {
    for (int k = 0; k < core::kNumCables; ++k)
    {
      if (!a.known[k])
      {
        *why = "a cable's length cannot be set at the fixed pose";
        return false;
      }
    }
  }
  if (!a.consistent)
  {
    ++counters_.slack_inconsistent;
  }
  // Without the accelerometers' angles the first anchor had to assume every cable just taut.
  provisional_ = initial ? slack == nullptr : provisional_ && slack == nullptr;
  // B moves by at most this from the state (the fix's innovation), and a cable's length by that
  // plus the slack a cable can take up: farther is a wrong IK branch, never taken.
  const double max_change_m =
      (b - at.b).norm() + config_.max_extra_length_m + config_.max_innovation_m;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    // Cables without a trustworthy length at the fix keep their encoder length.
    const double payout = a.payout_m[k] + kTwoPi * radius_.radius(k) * (turns_[k] - at.turns[k]);
    if (a.known[k] && !initial && !(std::abs(payout - payout_m_[k]) <= max_change_m))
    {
      ++counters_.anchor_refused;
      continue;
    }
    if (a.known[k])
    {
      payout_m_[k] = payout;
    }
  }
  if (initial)
  {
    fk_state_ = a.forces;
    accepted_t_ = at.t;
    for (int k = 0; k < core::kNumCables; ++k)
    {
      // Forces of the anchor seed the first conversion pay-out -> L0.
      cable_[k] = core::cableStateFromForces(model_, k, a.forces.fx_n[k], a.forces.fz_n[k], 1.0);
    }
  }
  *why = "ok";
  return true;
}

bool StateEstimator::shiftAnchor(const HistoryEntry& at, const Eigen::Vector3d& correction,
                                 const char** why)
{
  // Every cable's pay-out moves along its tangent at B (the state's J^-1): B moves by the
  // correction and the tensions stay shared as they are, whichever cables carry the load.
  // Re-solving the triplet instead assumes the fourth cable carries nothing, which is wrong
  // while it takes load at a hand-over, and pulls B off the fix.
  const Eigen::Matrix<double, core::kNumCables, 3>& jinv = state_.inverse_jacobian;
  for (int k = 0; k < core::kNumCables; ++k)
  {
    payout_m_[k] += jinv.row(k).dot(correction);
  }
  // A cable that really hangs slack takes its length from its measured angle (its extra
  // length is what the accelerometer sees), as on a full anchor.
  const SlackInput* slack = slackAt(at.t);
  if (slack && slack->slack_cable >= 0 && slack->slack_cable < core::kNumCables &&
      state_.tension_n[slack->slack_cable] < config_.min_anchor_tension_n)
  {
    const int k = slack->slack_cable;
    AnchorPayouts a;
    if (anchorPayouts(at.b + correction, slack, false, &a) && a.known[k] && a.slack_cable == k)
    {
      const double payout = a.payout_m[k] + kTwoPi * radius_.radius(k) * (turns_[k] - at.turns[k]);
      if (std::abs(payout - payout_m_[k]) <= config_.max_extra_length_m + config_.max_innovation_m)
      {
        payout_m_[k] = payout;
      }
      else
      {
        ++counters_.anchor_refused;  // a wrong branch of the slack cable's catenary
      }
    }
  }
  *why = "ok";
  return true;
}

void StateEstimator::tryFirstAnchor(FixResult* result)
{
  if (!(pending_pose_ && pending_height_ && have_turns_))
  {
    result->outcome = FixOutcome::kStored;
    result->message = pending_pose_ ? "waiting for a height fix" : "waiting for an x-y fix";
    return;
  }
  const double t = std::max(first_pose_.stamp_s, first_height_.stamp_s);
  HistoryEntry h;
  if (!historyAt(t, &h))
  {
    result->outcome = FixOutcome::kTooOld;
    result->message = "first fix older than the state history";
    pending_pose_ = pending_height_ = false;
    return;
  }
  const Eigen::Vector3d b(first_pose_.x_m, first_pose_.y_m, first_height_.z_m);
  const char* why = "";
  if (!anchorAt(h, b, true, &why))
  {
    result->outcome = FixOutcome::kInvalid;
    result->message = why;
    return;
  }
  anchored_ = true;
  const double floor = config_.min_fix_sigma_m * config_.min_fix_sigma_m;
  fix_variance_m2_ = Eigen::Vector3d(std::max(floor, first_pose_.var_x_m2),
                                     std::max(floor, first_pose_.var_y_m2),
                                     std::max(floor, first_height_.var_m2));
  // The older half may have moved since its stamp: as uncertain as the speed bound allows.
  const double stale =
      config_.speed_bound_m_s * std::abs(first_pose_.stamp_s - first_height_.stamp_s);
  if (first_pose_.stamp_s < first_height_.stamp_s)
  {
    fix_variance_m2_.head<2>().array() += stale * stale;
  }
  else
  {
    fix_variance_m2_[2] += stale * stale;
  }
  pose_fix_t_ = first_pose_.stamp_s;
  height_fix_t_ = first_height_.stamp_s;
  have_pose_fix_ = have_height_fix_ = true;
  state_.yaw_rad = first_pose_.yaw_rad;
  drift_xy_m_.fill(0.0);
  drift_z_m_.fill(0.0);
  state_.robot = fk_state_;
  // The history before the anchor had no B: from here on it has.
  for (std::size_t i = 0; i < history_.size(); ++i)
  {
    HistoryEntry& e = history_.newest(i);
    e.has_b = false;
  }
  if (config_.estimate_radius)
  {
    AnchorPayouts a;
    if (anchorPayouts(b, slackAt(h.t), false, &a))
    {
      result->radius = radius_.addFix(h.turns, a.payout_m, a.known);
    }
  }
  result->outcome = FixOutcome::kAnchored;
  result->message = "first anchor";
  ++counters_.reanchors;
}

}  // namespace estimation
}  // namespace cdpr_printer
