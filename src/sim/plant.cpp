#include "cdpr_printer/sim/plant.h"

#include "cdpr_printer/sim/split_mix64.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace sim
{
namespace
{
std::array<WinchDrum, kNumCables> makeWinches(const core::Geometry& geometry,
                                              const PlantConfig& config)
{
  // Independent, reproducible sub-seeds: one per winch.
  SplitMix64 seeds(config.seed);
  auto make = [&]()
  { return WinchDrum(geometry.winch, geometry.cable.diameter_m, config.coiling, seeds.next()); };
  WinchDrum w0 = make();
  WinchDrum w1 = make();
  WinchDrum w2 = make();
  WinchDrum w3 = make();
  return {w0, w1, w2, w3};
}

std::uint64_t pendulumSeed(std::uint64_t seed)
{
  SplitMix64 rng(seed ^ 0xA0761D6478BD642FULL);
  return rng.next();
}
}  // namespace

Plant::Plant(const core::Geometry& geometry, const PlantConfig& config)
  : geometry_(geometry)
  , config_(config)
  , solver_(geometry, config.chain)
  , winches_(makeWinches(geometry, config))
  , pendulum_(config.drum, geometry.gravity_m_per_s2, pendulumSeed(config.seed))
  , powder_kg_(std::min(config.powder.initial_mass_kg, geometry.platform.powder_capacity_kg))
{
  updateMassProperties();
}

void Plant::updateMassProperties()
{
  pendulum_.setMassProperties(drumMassProperties(geometry_.platform, powder_kg_,
                                                 config_.drum.powder_bulk_density_kg_per_m3));
}

EquilibriumResult Plant::resetAtPose(const Eigen::Vector3d& b, int slack_cable,
                                     double slack_extra_m, const CableArray& motor_angles_rad)
{
  EquilibriumResult fail;
  fail.pose = b;
  if (!b.allFinite() || slack_cable < 0 || slack_cable >= kNumCables ||
      !std::isfinite(slack_extra_m) || slack_extra_m < 0.0)
  {
    fail.message = "resetAtPose: non-finite pose, bad cable index or negative slack";
    return fail;
  }
  // Start: straight cables, the taut ones shortened by a typical stretch (300 N / EA).
  CableArray l0{};
  int taut[3];
  int n_taut = 0;
  for (int i = 0; i < kNumCables; ++i)
  {
    const Eigen::Vector3d d = b - geometry_.cables[i].pulley_axis_point;
    const double alpha = std::atan2(std::hypot(d.x(), d.y()), -d.z());
    const double chord = (b - solver_.exitPoint(i, b, alpha, nullptr)).norm();
    if (i == slack_cable)
    {
      l0[i] = chord + slack_extra_m;
    }
    else
    {
      l0[i] = chord * (1.0 - 300.0 / geometry_.cable.axial_stiffness_n);
      taut[n_taut++] = i;
    }
  }
  // Newton on the three taut free spans so that this plant's equilibrium sits at b; the
  // Jacobian by finite differences of warm-started equilibria.
  solver_.resetWarmStart();
  const double h = 1e-5;
  EquilibriumResult r;
  bool converged = false;
  for (int it = 0; it < 25; ++it)
  {
    r = solver_.solveFreeSpans(l0, loadMass(), it == 0 ? b : solver_.pose());
    if (r.status == EquilibriumStatus::kInvalidInput)
    {
      return r;
    }
    const Eigen::Vector3d e = r.pose - b;
    if (e.norm() < 1e-9)
    {
      converged = true;
      break;
    }
    Eigen::Matrix3d jac;
    for (int k = 0; k < 3; ++k)
    {
      CableArray l = l0;
      l[taut[k]] += h;
      const EquilibriumResult rk = solver_.solveFreeSpans(l, loadMass(), r.pose);
      jac.col(k) = (rk.pose - r.pose) / h;
    }
    const Eigen::Vector3d delta = jac.fullPivLu().solve(-e);
    if (!delta.allFinite())
    {
      break;
    }
    for (int k = 0; k < 3; ++k)
    {
      // Limit the step (the Jacobian is only local).
      l0[taut[k]] += std::max(std::min(delta[k], 0.05), -0.05);
    }
  }
  if (!converged)
  {
    fail.status = EquilibriumStatus::kNotConverged;
    fail.message = "resetAtPose: free spans for this pose not found";
    return fail;
  }
  for (int k = 0; k < 3; ++k)
  {
    if (solver_.cable(taut[k]).slack)
    {
      fail.status = EquilibriumStatus::kInvalidInput;
      fail.message = "resetAtPose: the three other cables cannot hold B taut at this pose";
      return fail;
    }
  }
  // Final solve from the pose itself (same state the plant will step from).
  return finishReset(solver_.solveFreeSpans(l0, loadMass(), b), motor_angles_rad);
}

EquilibriumResult Plant::finishReset(const EquilibriumResult& result,
                                     const CableArray& motor_angles_rad)
{
  last_equilibrium_ = result;
  if (result.status == EquilibriumStatus::kInvalidInput)
  {
    return result;
  }
  for (int i = 0; i < kNumCables; ++i)
  {
    if (!winches_[i].setReference(motor_angles_rad[i], solver_.cable(i).payout_m))
    {
      EquilibriumResult fail = result;
      fail.status = EquilibriumStatus::kInvalidInput;
      fail.message = "reset: non-finite motor angle or pay-out beyond the cable length";
      last_equilibrium_ = fail;
      return fail;
    }
    motor_rad_[i] = motor_angles_rad[i];
    payout_m_[i] = winches_[i].payout(motor_angles_rad[i]);
  }
  solved_payout_m_ = payout_m_;
  last_displacement_.setZero();
  last_solve_interval_s_ = 0.0;
  b_ = result.pose;
  v_.setZero();
  a_.setZero();
  time_s_ = 0.0;
  step_count_ = 0;
  since_solve_s_ = 0.0;
  pendulum_.reset(
      Eigen::Quaterniond(Eigen::AngleAxisd(pendulum_.yawTarget(0.0), Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(0.0, 0.0, pendulum_.yawTargetRate(0.0)));
  updateMassProperties();
  initialised_ = true;
  return result;
}

PlantStepStatus Plant::step(double dt_s, const CableArray& motor_angles_rad, double valve_opening)
{
  PlantStepStatus status;
  if (!initialised_)
  {
    status.ok = false;
    status.message = "plant not reset";
    return status;
  }
  bool finite = std::isfinite(dt_s) && std::isfinite(valve_opening);
  for (double m : motor_angles_rad)
  {
    finite = finite && std::isfinite(m);
  }
  if (!finite || !(dt_s > 0.0) || dt_s > 1.0)
  {
    status.ok = false;
    status.message = "step: dt must be in (0, 1] s and every input finite";
    return status;
  }

  valve_opening_ = std::min(std::max(valve_opening, 0.0), 1.0);
  powder_kg_ =
      std::max(0.0, powder_kg_ - valve_opening_ * config_.powder.flow_rate_kg_per_s * dt_s);

  for (int i = 0; i < kNumCables; ++i)
  {
    bool clamped = false;
    motor_rad_[i] = motor_angles_rad[i];
    payout_m_[i] = winches_[i].payout(motor_angles_rad[i], &clamped);
    status.payout_clamped = status.payout_clamped || clamped;
  }

  ++step_count_;
  since_solve_s_ += dt_s;
  if (step_count_ % config_.equilibrium_every_n_steps == 0)
  {
    status.solved = true;
    // Warm start: B where its last motion extrapolates (clamped to 1 cm); it also puts the
    // pulley exit points (which turn with B's azimuth) within the tolerance at once.
    Eigen::Vector3d guess = b_;
    if (last_solve_interval_s_ > 0.0)
    {
      Eigen::Vector3d db = last_displacement_ * (since_solve_s_ / last_solve_interval_s_);
      if (db.norm() > 0.01)
      {
        db *= 0.01 / db.norm();
      }
      guess += db;
    }
    last_equilibrium_ = solver_.solvePayouts(payout_m_, loadMass(), guess);
    if (last_equilibrium_.status == EquilibriumStatus::kNotConverged)
    {
      last_equilibrium_ = recoverEquilibrium(&status.substeps);
    }
    status.equilibrium = last_equilibrium_.status;
    if (last_equilibrium_.status != EquilibriumStatus::kOk)
    {
      // Previous pose kept (and the cable states restored to it): never a pose that is not
      // an equilibrium.
      status.ok = false;
      status.message = last_equilibrium_.message;
    }
    else
    {
      // B's motion: finite differences of successive equilibria, first-order filtered.
      const double dt = since_solve_s_;
      const double k = config_.motion_filter_time_constant_s > 0.0
                           ? 1.0 - std::exp(-dt / config_.motion_filter_time_constant_s)
                           : 1.0;
      const Eigen::Vector3d v_raw = (last_equilibrium_.pose - b_) / dt;
      const Eigen::Vector3d v_new = v_ + k * (v_raw - v_);
      const Eigen::Vector3d a_raw = (v_new - v_) / dt;
      a_ += k * (a_raw - a_);
      v_ = v_new;
      last_displacement_ = last_equilibrium_.pose - b_;
      last_solve_interval_s_ = dt;
      b_ = last_equilibrium_.pose;
      solved_payout_m_ = payout_m_;
      since_solve_s_ = 0.0;
    }
  }

  updateMassProperties();
  pendulum_.step(time_s_, dt_s, a_);
  time_s_ += dt_s;
  return status;
}

EquilibriumResult Plant::recoverEquilibrium(int* substeps)
{
  // Rare (none in the stress tests): restart from the last equilibrium, which is known to
  // converge, without warm starts, and walk to the new pay-outs in 4, then 16 increments.
  EquilibriumResult r = last_equilibrium_;
  for (int n : {4, 16})
  {
    solver_.resetWarmStart();
    r = solver_.solvePayouts(solved_payout_m_, loadMass(), b_);
    bool ok = r.ok();
    for (int k = 1; k <= n && ok; ++k)
    {
      CableArray p{};
      for (int i = 0; i < kNumCables; ++i)
      {
        p[i] = solved_payout_m_[i] + (payout_m_[i] - solved_payout_m_[i]) * k / n;
      }
      r = solver_.solvePayouts(p, loadMass(), solver_.pose());
      ok = r.ok();
    }
    if (ok)
    {
      *substeps = n;
      return r;
    }
  }
  // Give up for this step: the solver back at the last equilibrium (the plant keeps it).
  const EquilibriumResult failed = r;
  solver_.resetWarmStart();
  solver_.solvePayouts(solved_payout_m_, loadMass(), b_);
  return failed;
}

void Plant::refill()
{
  refill(geometry_.platform.powder_capacity_kg);
}

void Plant::refill(double mass_kg)
{
  if (!std::isfinite(mass_kg))
  {
    return;
  }
  powder_kg_ = std::min(std::max(mass_kg, 0.0), geometry_.platform.powder_capacity_kg);
  updateMassProperties();
}

int Plant::slackestCable() const
{
  int best = 0;
  for (int i = 1; i < kNumCables; ++i)
  {
    if (solver_.cable(i).tension_at_b_n < solver_.cable(best).tension_at_b_n)
    {
      best = i;
    }
  }
  return best;
}

void Plant::fillDrumKinematics(DrumKinematics* out) const
{
  out->time_s = time_s_;
  out->pose.b_world = b_;
  out->pose.drum_to_world = pendulum_.attitude();
  out->b_velocity_world = v_;
  out->b_acceleration_world = a_;
  out->angular_velocity_world = pendulum_.angularVelocityWorld();
  out->angular_acceleration_world = pendulum_.angularAccelerationWorld();
  const double d = geometry_.platform.cable_sensor_distance_m;
  for (int i = 0; i < kNumCables; ++i)
  {
    const CablePoint p = solver_.chain(i).pointAt(d);
    out->cables[i].tangent_world = p.tangent;
    out->cables[i].tension_n = p.tension_n;
    out->cables[i].free_length_m = solver_.cable(i).free_length_m;
    out->cables[i].slack = solver_.cable(i).slack;
  }
}

}  // namespace sim
}  // namespace cdpr_printer
