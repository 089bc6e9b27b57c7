#include "cdpr_printer/estimation/state_estimator.h"

#include "cdpr_printer/core/thread_cpu_clock.h"

#include "state_estimator_detail.h"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace cdpr_printer
{
namespace estimation
{
using detail::drumTurns;
using detail::freeSpanFromPayout;
using detail::kTwoPi;
using detail::leastLoaded;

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
    const core::CableArray d_turns = advanceEncoders(sample);
    updateMass(sample.stamp_s);
    st.load_mass_kg = mass_kg_;
    if (anchored_)
    {
      solveState(sample.stamp_s, d_turns);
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

core::CableArray StateEstimator::advanceEncoders(const WinchSample& sample)
{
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
  return d_turns;
}

void StateEstimator::solveState(double stamp_s, const core::CableArray& d_turns)
{
  EstimatedState& st = state_;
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
  const double fk_cpu_start_us = core::threadCpuNowUs();
  const core::FkResult fk = solveCables(&l0);
  st.fk_time_us = std::chrono::duration<double, std::micro>(
                      std::chrono::steady_clock::now() - fk_start)
                      .count();
  st.fk_cpu_time_us = core::threadCpuNowUs() - fk_cpu_start_us;
  st.fk_iterations = fk.iterations;
  // B cannot jump: a result beyond the speed bound (an encoder glitch, a wrong root) is
  // refused like an uncertified one.
  const double jump = (fk.state.b_m - fk_state_.b_m).norm();
  const bool plausible =
      jump <= config_.speed_bound_m_s * std::max(0.0, stamp_s - accepted_t_) +
                  config_.max_step_jump_m;
  if (fkAccepted(fk) && !plausible)
  {
    ++counters_.fk_implausible;
  }
  if (fkAccepted(fk) && plausible)
  {
    acceptFk(fk, l0, stamp_s);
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
                           std::abs(stamp_s - slack_.stamp_s) <= config_.slack_timeout_s;
  st.slack_from_accelerometers = slack_fresh && slack_.slack_cable >= 0;
  st.slack_cable = st.slack_from_accelerometers ? slack_.slack_cable : leastLoaded(st.robot);
}

bool StateEstimator::fkAccepted(const core::FkResult& r)
{
  return r.certificate.certified && (r.status == core::KinematicsStatus::kOk ||
                                     r.status == core::KinematicsStatus::kOutsideWorkspace);
}

core::FkResult StateEstimator::solveCables(core::CableArray* l0_io) const
{
  core::CableArray& l0 = *l0_io;
  core::FkResult fk = core::solveFk(model_, l0, mass_kg_, fk_state_);
  if (fkAccepted(fk))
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
      if (fkAccepted(again))
      {
        fk = again;
        l0 = l0_new;
      }
    }
  }
  return fk;
}

void StateEstimator::acceptFk(const core::FkResult& fk, const core::CableArray& l0, double stamp_s)
{
  EstimatedState& st = state_;
  const double dt_accepted = stamp_s - accepted_t_;
  accepted_t_ = stamp_s;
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

}  // namespace estimation
}  // namespace cdpr_printer
