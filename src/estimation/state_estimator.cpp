#include "cdpr_printer/estimation/state_estimator.h"

#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/core/pulley.h"
#include "cdpr_printer/estimation/slack_detector.h"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
namespace
{
constexpr double kTwoPi = 2.0 * M_PI;

double drumTurns(double motor_angle_rad, double reduction)
{
  return motor_angle_rad * reduction / kTwoPi;
}

/// Inverse of the pay-out of core::cableStateFromForces at the forces of `at` (the wrap and
/// the stretched winch-side run depend on the forces, not on L0).
double freeSpanFromPayout(const core::KinematicsModel& model, int cable, double payout_m,
                          const core::CableState& at)
{
  const double w = model.cable.weight_per_length_n_per_m;
  const double run = model.axis_points[cable].z() - model.winch_heights_m[cable];
  const double mean_tension = at.tension_u_n - 0.5 * w * run;
  return payout_m - core::pulleyWrapLength(at.alpha_rad, model.pulley_radius_m) -
         run / (1.0 + mean_tension / model.cable.axial_stiffness_n);
}

int leastLoaded(const core::RobotState& s)
{
  int least = 0;
  double t_least = std::hypot(s.fx_n[0], s.fz_n[0]);
  for (int c = 1; c < core::kNumCables; ++c)
  {
    const double t = std::hypot(s.fx_n[c], s.fz_n[c]);
    if (t < t_least)
    {
      least = c;
      t_least = t;
    }
  }
  return least;
}

/// Appends "; text" (or "text") to a fixed buffer.
void appendText(std::array<char, 200>* buffer, std::size_t* used, const char* text)
{
  if (*used >= buffer->size() - 1)
  {
    return;
  }
  const int n = std::snprintf(buffer->data() + *used, buffer->size() - *used, "%s%s",
                              *used > 0 ? "; " : "", text);
  if (n > 0)
  {
    *used = std::min(buffer->size() - 1, *used + static_cast<std::size_t>(n));
  }
}
}  // namespace

// ---------------------------------------------------------------------------------------
StateEstimatorConfig loadStateEstimatorConfig(const core::YamlReader& root,
                                              const core::Geometry& geometry)
{
  const core::YamlReader r = root.child("kinematics");
  StateEstimatorConfig c;
  c.source = root.file();
  c.reduction = geometry.winch.reduction;
  c.max_motor_speed_rad_s = geometry.motor.max_speed_rpm * 2.0 * M_PI / 60.0;
  const double core_radius = geometry.winch.drum_core_radius_m;
  Eigen::Vector2d range(core_radius, core_radius + 0.12);
  if (r.has("drum_radius_range"))
  {
    range = r.interval("drum_radius_range");
    if (range[0] < 0.5 * core_radius)
    {
      r.fail("drum_radius_range", "must not start below half the drum core radius (" +
                                      core::formatNumber(core_radius) + " m, geometry)");
    }
  }
  c.radius.min_radius_m = range[0];
  c.radius.max_radius_m = range[1];
  c.radius.initial_radius_m = r.inRange("initial_drum_radius", range[0], range[1]);
  c.estimate_radius = r.boolean("estimate_radius", true);
  if (r.has("radius_estimator"))
  {
    const core::YamlReader e = r.child("radius_estimator");
    c.radius.initial_relative_sigma =
        e.inRange("initial_relative_sigma", 1e-4, 1.0, c.radius.initial_relative_sigma);
    c.radius.min_payout_change_m =
        e.inRange("min_payout_change", 0.005, 5.0, c.radius.min_payout_change_m);
    c.radius.payout_sigma_m = e.inRange("payout_sigma", 1e-5, 0.1, c.radius.payout_sigma_m);
    c.radius.window =
        static_cast<int>(e.integer("window", 3, kMaxRadiusWindow, c.radius.window));
    c.radius.min_fixes =
        static_cast<int>(e.integer("min_fixes", 2, c.radius.window, c.radius.min_fixes));
    c.radius.max_relative_step =
        e.inRange("max_relative_step", 1e-4, 1.0, c.radius.max_relative_step);
  }
  c.empty_mass_kg = geometry.platform.empty_mass_kg;
  const double full = geometry.platform.empty_mass_kg + geometry.platform.powder_capacity_kg;
  c.initial_mass_kg = r.inRange("initial_mass", c.empty_mass_kg, full, full);
  c.powder_flow_rate_kg_s = r.inRange("powder_flow_rate", 0.0, 10.0, c.powder_flow_rate_kg_s);
  c.max_uncertified = static_cast<int>(r.integer("max_uncertified", 1, 100000, c.max_uncertified));
  c.fix_degraded_age_s = r.inRange("fix_degraded_age", 0.1, 600.0, c.fix_degraded_age_s);
  c.fix_invalid_age_s = r.inRange("fix_invalid_age", 0.1, 3600.0, c.fix_invalid_age_s);
  if (!(c.fix_invalid_age_s > c.fix_degraded_age_s))
  {
    r.fail("fix_invalid_age", "must be above fix_degraded_age");
  }
  c.height_fix_invalid_age_s =
      r.inRange("height_fix_invalid_age", 0.1, 3600.0, c.height_fix_invalid_age_s);
  if (!(c.height_fix_invalid_age_s > c.fix_degraded_age_s))
  {
    r.fail("height_fix_invalid_age", "must be above fix_degraded_age");
  }
  c.slack_timeout_s = r.inRange("slack_timeout", 0.01, 600.0, c.slack_timeout_s);
  c.max_innovation_m = r.inRange("max_innovation", 0.001, 10.0, c.max_innovation_m);
  c.reanchor_after_rejections = static_cast<int>(
      r.integer("reanchor_after_rejections", 1, 1000, c.reanchor_after_rejections));
  c.process_noise_m2_s = r.inRange("process_noise", 0.0, 1.0, c.process_noise_m2_s);
  c.min_fix_sigma_m = r.inRange("min_fix_sigma", 1e-6, 1.0, c.min_fix_sigma_m);
  c.speed_bound_m_s = r.inRange("speed_bound", 0.0, 10.0, c.speed_bound_m_s);
  c.min_anchor_tension_n = r.inRange("min_anchor_tension", 0.0, 1e4, c.min_anchor_tension_n);
  c.taut_gamma_tolerance_rad =
      r.inRange("taut_gamma_tolerance_deg", 0.01, 45.0, c.taut_gamma_tolerance_rad * 180.0 / M_PI) *
      M_PI / 180.0;
  c.slack_lag_s = r.inRange("slack_lag", 0.0, 5.0, c.slack_lag_s);
  c.max_step_jump_m = r.inRange("max_step_jump", 1e-4, 10.0, c.max_step_jump_m);
  c.min_fix_gain = r.inRange("min_fix_gain", 0.0, 1.0, c.min_fix_gain);
  c.outlier_sigma = r.inRange("outlier_sigma", 0.0, 100.0, c.outlier_sigma);
  c.provisional_extra_length_m =
      r.inRange("provisional_extra_length", 0.0, 0.2, c.provisional_extra_length_m);
  c.max_stale_states =
      static_cast<int>(r.integer("max_stale_states", 0, 100000, c.max_stale_states));
  c.max_extra_length_m = r.inRange("max_extra_length", 0.001, 5.0, c.max_extra_length_m);
  r.rejectUnknownKeys();
  return c;
}

StateEstimatorConfig loadStateEstimatorConfigFile(const std::string& path,
                                                  const core::Geometry& geometry)
{
  return loadStateEstimatorConfig(core::YamlReader::fromFile(path), geometry);
}

const char* toString(StateStatus status)
{
  switch (status)
  {
    case StateStatus::kOk:
      return "ok";
    case StateStatus::kDegraded:
      return "degraded";
    case StateStatus::kInvalid:
      return "invalid";
  }
  return "unknown";
}

const char* toString(FixOutcome outcome)
{
  switch (outcome)
  {
    case FixOutcome::kStored:
      return "stored";
    case FixOutcome::kAnchored:
      return "anchored";
    case FixOutcome::kUpdated:
      return "updated";
    case FixOutcome::kRejected:
      return "rejected";
    case FixOutcome::kTooOld:
      return "too old";
    case FixOutcome::kInvalid:
      return "invalid";
  }
  return "unknown";
}

// ---------------------------------------------------------------------------------------
StateEstimator::StateEstimator(const core::Geometry& geometry, const StateEstimatorConfig& config)
  : model_(core::KinematicsModel::fromGeometry(geometry))
  , config_(config)
  , radius_(config.radius)
  , mass_kg_(config.initial_mass_kg)
{
  state_.load_mass_kg = mass_kg_;
  state_.drum_radius_m = radius_.radii();
  state_.lidar_fix_age_s = state_.height_fix_age_s = std::numeric_limits<double>::infinity();
  updateStatus(0.0);
}

void StateEstimator::setLoadMass(double mass_kg)
{
  if (std::isfinite(mass_kg) && mass_kg > 0.0)
  {
    mass_kg_ = std::max(config_.empty_mass_kg, mass_kg);
  }
}

void StateEstimator::updateMass(double t)
{
  if (have_valve_ && t > valve_t_)
  {
    mass_kg_ = std::max(config_.empty_mass_kg,
                        mass_kg_ - config_.powder_flow_rate_kg_s * valve_opening_ * (t - valve_t_));
    valve_t_ = t;
  }
}

void StateEstimator::onValve(double stamp_s, double opening)
{
  if (!std::isfinite(stamp_s))
  {
    return;
  }
  updateMass(stamp_s);
  valve_opening_ = std::isfinite(opening) ? std::min(1.0, std::max(0.0, opening)) : 0.0;
  if (!have_valve_ || stamp_s > valve_t_)
  {
    valve_t_ = stamp_s;
  }
  have_valve_ = true;
}

void StateEstimator::onSlack(const SlackInput& slack)
{
  if (!std::isfinite(slack.stamp_s))
  {
    return;
  }
  slack_ = slack;
  have_slack_ = true;
  slack_history_.push(slack);
}

// ---------------------------------------------------------------------------------------
bool StateEstimator::historyAt(double t, HistoryEntry* out) const
{
  if (history_.empty() || !std::isfinite(t))
  {
    return false;
  }
  auto at = [this](std::size_t back) -> const HistoryEntry& { return history_.newest(back); };
  if (t >= at(0).t)
  {
    *out = at(0);
    return true;
  }
  for (std::size_t back = 1; back < history_.size(); ++back)
  {
    const HistoryEntry& older = at(back);
    if (older.t <= t)
    {
      const HistoryEntry& newer = at(back - 1);
      const double span = newer.t - older.t;
      const double s = span > 0.0 ? (t - older.t) / span : 1.0;
      out->t = t;
      for (int k = 0; k < core::kNumCables; ++k)
      {
        out->turns[k] = older.turns[k] + s * (newer.turns[k] - older.turns[k]);
      }
      out->has_b = older.has_b && newer.has_b;
      out->b = older.b + s * (newer.b - older.b);
      return true;
    }
  }
  return false;
}

void StateEstimator::shiftHistory(const Eigen::Vector3d& delta)
{
  for (std::size_t i = 0; i < history_.size(); ++i)
  {
    HistoryEntry& e = history_.newest(i);
    if (e.has_b)
    {
      e.b += delta;
    }
  }
}

const SlackInput* StateEstimator::slackAt(double t) const
{
  // The detector's angles are low-passed: its answer describes the cables a lag earlier.
  const double target = t + config_.slack_lag_s;
  const SlackInput* best = nullptr;
  for (std::size_t i = 0; i < slack_history_.size(); ++i)
  {
    const SlackInput& s = slack_history_.newest(i);
    if (!best || std::abs(s.stamp_s - target) < std::abs(best->stamp_s - target))
    {
      best = &s;
    }
  }
  if (!best || !best->confident || std::abs(best->stamp_s - target) > config_.slack_timeout_s)
  {
    return nullptr;
  }
  return best;
}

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

// ---------------------------------------------------------------------------------------
const EstimatedState& StateEstimator::onWinchState(const WinchSample& sample)
{
  const auto start = std::chrono::steady_clock::now();
  ++counters_.winch_states;
  EstimatedState& st = state_;
  bool finite = std::isfinite(sample.stamp_s);
  for (int k = 0; k < core::kNumCables; ++k)
  {
    finite = finite && std::isfinite(sample.motor_angle_rad[k]);
  }
  const bool stale = !sample.fresh || !finite;
  if (finite)
  {
    st.stamp_s = sample.stamp_s;
    st.sequence = sample.sequence;
    core::CableArray turns;
    for (int k = 0; k < core::kNumCables; ++k)
    {
      turns[k] = drumTurns(sample.motor_angle_rad[k], config_.reduction);
    }
    if (!have_turns_)
    {
      turns_ = raw_turns_ = turns;
      last_t_ = fresh_t_ = sample.stamp_s;
      have_turns_ = true;
    }
    core::CableArray d_turns;
    // Twice the top speed over the time since the last fresh reading (a stale one holds the
    // last angle: the motion of those SYNCs comes at once), and at least one SYNC's worth.
    const double max_step_turns = drumTurns(
        2.0 * config_.max_motor_speed_rad_s * std::max(0.01, sample.stamp_s - fresh_t_),
        config_.reduction);
    for (int k = 0; k < core::kNumCables; ++k)
    {
      d_turns[k] = turns[k] - raw_turns_[k];
      if (!(std::abs(d_turns[k]) <= max_step_turns))
      {
        // Not motion: the pay-out keeps its value and the new angle is the new reference.
        d_turns[k] = 0.0;
        ++counters_.encoder_glitches;
        glitch_t_ = sample.stamp_s;
      }
    }
    for (int k = 0; k < core::kNumCables; ++k)
    {
      turns_[k] += d_turns[k];
    }
    raw_turns_ = turns;
    last_t_ = sample.stamp_s;
    if (sample.fresh)
    {
      fresh_t_ = sample.stamp_s;
    }
    updateMass(sample.stamp_s);
    st.load_mass_kg = mass_kg_;

    if (anchored_)
    {
      core::CableArray l0;
      for (int k = 0; k < core::kNumCables; ++k)
      {
        const double r = radius_.radius(k);
        payout_m_[k] += kTwoPi * r * d_turns[k];
        const double sigma_r = config_.estimate_radius
                                   ? radius_.sigma(k)
                                   : config_.radius.initial_relative_sigma * r;
        const double drift = kTwoPi * sigma_r * std::abs(d_turns[k]);
        drift_xy_m_[k] += drift;
        drift_z_m_[k] += drift;
        l0[k] = freeSpanFromPayout(model_, k, payout_m_[k], cable_[k]);
      }
      const auto fk_start = std::chrono::steady_clock::now();
      core::FkResult fk = core::solveFk(model_, l0, mass_kg_, fk_state_);
      auto accepted = [](const core::FkResult& r)
      {
        return r.certificate.certified && (r.status == core::KinematicsStatus::kOk ||
                                           r.status == core::KinematicsStatus::kOutsideWorkspace);
      };
      if (accepted(fk))
      {
        // The wrap and the run's stretch at the new forces: once more if they moved L0.
        double change = 0.0;
        core::CableArray l0_new;
        for (int k = 0; k < core::kNumCables; ++k)
        {
          const core::CableState cs = core::cableStateFromForces(
              model_, k, fk.state.fx_n[k], fk.state.fz_n[k], l0[k]);
          l0_new[k] = freeSpanFromPayout(model_, k, payout_m_[k], cs);
          change = std::max(change, std::abs(l0_new[k] - l0[k]));
        }
        if (change > 1e-6)
        {
          const core::FkResult again = core::solveFk(model_, l0_new, mass_kg_, fk.state);
          if (accepted(again))
          {
            fk = again;
            l0 = l0_new;
          }
        }
      }
      st.fk_time_us = std::chrono::duration<double, std::micro>(
                          std::chrono::steady_clock::now() - fk_start)
                          .count();
      st.fk_iterations = fk.iterations;
      // B cannot jump: a result beyond the speed bound (an encoder glitch, a wrong root) is
      // refused like an uncertified one.
      const double jump = (fk.state.b_m - fk_state_.b_m).norm();
      const bool plausible =
          jump <= config_.speed_bound_m_s * std::max(0.0, sample.stamp_s - accepted_t_) +
                      config_.max_step_jump_m;
      if (accepted(fk) && !plausible)
      {
        ++counters_.fk_implausible;
      }
      if (accepted(fk) && plausible)
      {
        const double dt_accepted = sample.stamp_s - accepted_t_;
        accepted_t_ = sample.stamp_s;
        const Eigen::Vector3d previous = st.robot.b_m;
        fk_state_ = fk.state;
        st.robot = fk.state;
        // The lengths of the state published: those of its B (a refused FK keeps both).
        st.free_length_m = l0;
        st.payout_m = payout_m_;
        st.fk_certified = true;
        st.fk_radius_m = fk.certificate.radius_m;
        st.fk_uncertified_count = 0;
        for (int k = 0; k < core::kNumCables; ++k)
        {
          cable_[k] =
              core::cableStateFromForces(model_, k, fk.state.fx_n[k], fk.state.fz_n[k], l0[k]);
          st.tension_n[k] = cable_[k].tension_b_n;
        }
        Eigen::Vector3d step = st.robot.b_m - previous;
        if (anchor_step_pending_)
        {
          // A fix re-anchored the cables: what the motion (the velocity) does not explain of
          // this step is the fix's, not a velocity, and not motion for the de-skew either.
          const Eigen::Vector3d jump = step - st.b_velocity_m_s * std::max(0.0, dt_accepted);
          st.anchor_offset_m += jump;
          step -= jump;
          anchor_step_pending_ = false;
        }
        if (dt_accepted > 0.0)
        {
          // Over the time since the last accepted state (uncertified ones in between).
          const Eigen::Vector3d v = step / dt_accepted;
          const double a = 1.0 - std::exp(-dt_accepted / 0.05);
          st.b_velocity_m_s += a * (v - st.b_velocity_m_s);
        }
        st.inverse_jacobian = core::inverseJacobian(model_, st.robot);
      }
      else
      {
        ++st.fk_uncertified_count;
        ++counters_.fk_uncertified_total;
        st.fk_certified = false;
        st.fk_radius_m = fk.certificate.radius_m;
      }
      // Slack cable of the state: the detector's when it is sure, else the least loaded.
      const bool slack_fresh = have_slack_ && slack_.confident &&
                               std::abs(sample.stamp_s - slack_.stamp_s) <= config_.slack_timeout_s;
      st.slack_from_accelerometers = slack_fresh && slack_.slack_cable >= 0;
      st.slack_cable = st.slack_from_accelerometers ? slack_.slack_cable : leastLoaded(st.robot);
    }
    st.drum_radius_m = radius_.radii();

    HistoryEntry& e = history_.pushSlot();
    e.t = sample.stamp_s;
    e.turns = turns_;
    e.b = st.robot.b_m;
    e.has_b = anchored_;
  }
  updateCovariance(st.stamp_s);
  stale_states_ = stale ? stale_states_ + 1 : 0;
  counters_.stale_states += stale ? 1 : 0;
  updateStatus(st.stamp_s);
  st.update_time_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  counters_.update_time_max_us = std::max(counters_.update_time_max_us, st.update_time_us);
  counters_.update_time_sum_us += st.update_time_us;
  return st;
}

void StateEstimator::updateCovariance(double t)
{
  EstimatedState& st = state_;
  if (!anchored_)
  {
    st.b_covariance_m2 = Eigen::Matrix3d::Identity();
    return;
  }
  // B's error from the pay-out errors of the three taut cables: dL = M dB.
  Eigen::Matrix3d m;
  int row = 0;
  const int slack = st.slack_cable >= 0 ? st.slack_cable : leastLoaded(st.robot);
  for (int k = 0; k < core::kNumCables && row < 3; ++k)
  {
    if (k != slack)
    {
      m.row(row++) = st.inverse_jacobian.row(k);
    }
  }
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  bool invertible = false;
  Eigen::Matrix3d m_inv;
  m.computeInverseWithCheck(m_inv, invertible);
  if (invertible)
  {
    Eigen::Vector3d dxy, dz;
    row = 0;
    for (int k = 0; k < core::kNumCables && row < 3; ++k)
    {
      if (k != slack)
      {
        dxy[row] = drift_xy_m_[k];
        dz[row] = drift_z_m_[k];
        ++row;
      }
    }
    const Eigen::Matrix3d cxy = m_inv * dxy.cwiseAbs2().asDiagonal() * m_inv.transpose();
    const Eigen::Matrix3d cz = m_inv * dz.cwiseAbs2().asDiagonal() * m_inv.transpose();
    cov.topLeftCorner<2, 2>() = cxy.topLeftCorner<2, 2>();
    cov(2, 2) = cz(2, 2);
  }
  const double age_xy = std::max(0.0, t - pose_fix_t_);
  const double age_z = std::max(0.0, t - height_fix_t_);
  cov(0, 0) += fix_variance_m2_[0] + config_.process_noise_m2_s * age_xy;
  cov(1, 1) += fix_variance_m2_[1] + config_.process_noise_m2_s * age_xy;
  cov(2, 2) += fix_variance_m2_[2] + config_.process_noise_m2_s * age_z;
  st.b_covariance_m2 = cov;
}

void StateEstimator::updateStatus(double t)
{
  EstimatedState& st = state_;
  std::uint32_t flags = 0;
  std::size_t used = 0;
  st.text.fill('\0');
  char buf[96];
  if (!anchored_)
  {
    flags |= kFlagNoFix;
    st.lidar_fix_age_s = st.height_fix_age_s = std::numeric_limits<double>::infinity();
    appendText(&st.text, &used,
               pending_pose_   ? "waiting for the first lidar fix (height)"
               : pending_height_ ? "waiting for the first lidar fix (x-y)"
                                 : "waiting for the first lidar fix");
  }
  else
  {
    st.lidar_fix_age_s = std::max(0.0, t - pose_fix_t_);
    st.height_fix_age_s = std::max(0.0, t - height_fix_t_);
    if (st.fk_uncertified_count > static_cast<std::uint32_t>(config_.max_uncertified))
    {
      flags |= kFlagFkInvalid;
      std::snprintf(buf, sizeof(buf), "FK not certified for %u states", st.fk_uncertified_count);
      appendText(&st.text, &used, buf);
    }
    else if (st.fk_uncertified_count > 0)
    {
      flags |= kFlagFkNotCertified;
      std::snprintf(buf, sizeof(buf),
                    "FK not certified or implausible (%u): last certified state kept",
                    st.fk_uncertified_count);
      appendText(&st.text, &used, buf);
    }
    auto age = [&](double a, double invalid_age_s, std::uint32_t silent, std::uint32_t lost,
                   const char* what)
    {
      if (a > invalid_age_s)
      {
        flags |= lost;
        std::snprintf(buf, sizeof(buf), "%s silent for %.1f s: lost", what, a);
        appendText(&st.text, &used, buf);
      }
      else if (a > config_.fix_degraded_age_s)
      {
        flags |= silent;
        std::snprintf(buf, sizeof(buf), "%s silent for %.1f s (encoders only)", what, a);
        appendText(&st.text, &used, buf);
      }
    };
    age(st.lidar_fix_age_s, config_.fix_invalid_age_s, kFlagLidarSilent, kFlagLidarLost,
        "lidar x-y");
    age(st.height_fix_age_s, config_.height_fix_invalid_age_s, kFlagHeightSilent, kFlagHeightLost,
        "lidar height");
    const bool slack_fresh =
        have_slack_ && slack_.confident && std::abs(t - slack_.stamp_s) <= config_.slack_timeout_s;
    if (!slack_fresh)
    {
      flags |= kFlagSlackLost;
      appendText(&st.text, &used,
                 have_slack_ ? "slack detection lost: slack cable from the FK forces"
                             : "no slack detection yet: slack cable from the FK forces");
    }
    if (provisional_)
    {
      flags |= kFlagProvisional;
      appendText(&st.text, &used, "anchored before any slack answer: lengths provisional");
    }
    if (stale_states_ > config_.max_stale_states)
    {
      // One late SYNC reply holds the last angle for 10 ms: harmless. Several are not.
      flags |= kFlagDrivesStale;
      std::snprintf(buf, sizeof(buf), "drive encoders stale for %d SYNCs", stale_states_);
      appendText(&st.text, &used, buf);
    }
    if (t - glitch_t_ < 1.0)
    {
      flags |= kFlagEncoderGlitch;
      appendText(&st.text, &used, "an encoder stepped beyond the motor's speed: step dropped");
    }
    if (last_fix_rejected_[0] || last_fix_rejected_[1])
    {
      flags |= kFlagFixRejected;
      appendText(&st.text, &used, "last lidar fix refused (too far from the estimate)");
    }
  }
  const std::uint32_t invalid = kFlagNoFix | kFlagFkInvalid | kFlagLidarLost | kFlagHeightLost;
  st.flags = flags;
  st.status = (flags & invalid)  ? StateStatus::kInvalid
              : flags != 0       ? StateStatus::kDegraded
                                 : StateStatus::kOk;
  if (used == 0)
  {
    appendText(&st.text, &used, "ok");
  }
}

}  // namespace estimation
}  // namespace cdpr_printer
