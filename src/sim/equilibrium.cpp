#include "cdpr_printer/sim/equilibrium.h"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace sim
{
namespace
{
bool validInput(const CableArray& lengths, double load_mass_kg, const Eigen::Vector3d& guess)
{
  bool valid = guess.allFinite() && std::isfinite(load_mass_kg) && load_mass_kg >= 0.0;
  for (double l : lengths)
  {
    valid = valid && std::isfinite(l) && l > 0.0;
  }
  return valid;
}

/// Status and message of a solve from how it ended (the chains at its last point).
void judge(bool chain_failed, double force_tolerance_n, bool pulley_converged,
           EquilibriumResult* result)
{
  if (chain_failed)
  {
    result->status = EquilibriumStatus::kNotConverged;
    result->message = "a chain did not close (see CableChain::residual)";
  }
  else if (result->residual_force_n > force_tolerance_n)
  {
    result->status = EquilibriumStatus::kNotConverged;
    result->message = "net force on B above force_tolerance_n";
  }
  else if (!pulley_converged)
  {
    result->status = EquilibriumStatus::kNotConverged;
    result->message = "pulley exit points did not settle";
  }
  else
  {
    result->status = EquilibriumStatus::kOk;
    result->message = "ok";
  }
}
}  // namespace

const char* toString(EquilibriumStatus status)
{
  switch (status)
  {
    case EquilibriumStatus::kOk:
      return "ok";
    case EquilibriumStatus::kNotConverged:
      return "not converged";
    case EquilibriumStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

EquilibriumSolver::EquilibriumSolver(const core::Geometry& geometry, const ChainConfig& config)
  : geometry_(geometry), config_(config)
{
  for (int i = 0; i < kNumCables; ++i)
  {
    chains_[i] = CableChain(geometry_.cable.axial_stiffness_n,
                            geometry_.cable.weight_per_length_n_per_m, config_.segments);
    vertical_run_m_[i] =
        (geometry_.cables[i].pulley_axis_point - geometry_.cables[i].winch_point).norm();
    alpha_[i] = 0.5 * M_PI;
    tension_u_[i] = 0.0;
  }
  nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, 3);
  nlopt_set_min_objective(opt, &EquilibriumSolver::energyCallback, this);
  nlopt_set_xtol_abs1(opt, config_.position_tolerance_m);
  nlopt_set_ftol_rel(opt, 0.0);
  nlopt_set_ftol_abs(opt, 0.0);
  nlopt_set_maxeval(opt, config_.max_evaluations);
  opt_ = opt;
}

EquilibriumSolver::~EquilibriumSolver()
{
  nlopt_destroy(static_cast<nlopt_opt>(opt_));
}

void EquilibriumSolver::resetWarmStart()
{
  have_solution_ = false;
  extrapolate_alpha_ = false;
  have_last_stiffness_ = false;
  for (auto& chain : chains_)
  {
    chain.resetWarmStart();
  }
}

Eigen::Vector3d EquilibriumSolver::exitPoint(int cable, const Eigen::Vector3d& b, double alpha,
                                             double* azimuth) const
{
  const Eigen::Vector3d& a = geometry_.cables[cable].pulley_axis_point;
  const double beta = std::atan2(b.y() - a.y(), b.x() - a.x());
  if (azimuth != nullptr)
  {
    *azimuth = beta;
  }
  const double r = geometry_.pulley_radius_m;
  const Eigen::Vector3d e_rho(std::cos(beta), std::sin(beta), 0.0);
  return a + r * e_rho + r * (std::cos(alpha) * e_rho + std::sin(alpha) * Eigen::Vector3d::UnitZ());
}

double EquilibriumSolver::energyCallback(unsigned n, const double* x, double* grad, void* data)
{
  auto* self = static_cast<EquilibriumSolver*>(data);
  (void)n;
  const Eigen::Vector3d b(x[0], x[1], x[2]);
  Eigen::Vector3d g;
  const double e = self->energy(b, &g);
  if (grad != nullptr)
  {
    grad[0] = g.x();
    grad[1] = g.y();
    grad[2] = g.z();
  }
  return e;
}

double EquilibriumSolver::energy(const Eigen::Vector3d& b, Eigen::Vector3d* grad)
{
  ++evaluations_;
  double e = load_weight_n_ * (b.z() - reference_height_m_);
  Eigen::Vector3d g(0.0, 0.0, load_weight_n_);
  for (int i = 0; i < kNumCables; ++i)
  {
    if (mode_ == Mode::kPayout)
    {
      double e_i = 0.0;
      if (!solvePayoutSplit(i, b, &e_i))
      {
        chain_failed_ = true;
      }
      e += e_i;
    }
    else
    {
      const Eigen::Vector3d& a = geometry_.cables[i].pulley_axis_point;
      const Eigen::Vector3d fallback(b.x() - a.x(), b.y() - a.y(), 0.0);
      if (!chains_[i].solve(u_fixed_[i], b, l0_fixed_[i], fallback, reference_height_m_))
      {
        chain_failed_ = true;
      }
      e += chains_[i].energy();
    }
    g += chains_[i].forceWorld();
  }
  if (grad != nullptr)
  {
    *grad = g;
  }
  return e;
}

bool EquilibriumSolver::netForce(const Eigen::Vector3d& b, Eigen::Vector3d* force)
{
  chain_failed_ = false;
  energy(b, force);
  return !chain_failed_ && force->allFinite();
}

bool EquilibriumSolver::polish(Eigen::Vector3d* b, Eigen::Vector3d* force,
                               Eigen::Matrix3d* stiffness, bool* have_stiffness, double target_n)
{
  if (force->norm() <= target_n)
  {
    return true;
  }
  if (!*have_stiffness)
  {
    // Forward differences of the net force: 1e-7 m changes it by ~1e-2 N on a taut cable,
    // 1e8 times its noise.
    const double h = 1e-7;
    for (int c = 0; c < 3; ++c)
    {
      Eigen::Vector3d bc = *b;
      bc[c] += h;
      Eigen::Vector3d fc;
      if (!netForce(bc, &fc))
      {
        return netForce(*b, force);
      }
      stiffness->col(c) = (fc - *force) / h;
    }
    *stiffness = 0.5 * (*stiffness + stiffness->transpose()).eval();
    *have_stiffness = true;
  }
  // A stable equilibrium has a positive definite stiffness; otherwise leave it to L-BFGS.
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(*stiffness);
  bool chains_at_b = false;
  if (ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.vectorD().minCoeff() > 0.0)
  {
    for (int it = 0; it < 4 && force->norm() > target_n; ++it)
    {
      const Eigen::Vector3d step = -ldlt.solve(*force);
      // Only local corrections (the stiffness changes over mm when a cable goes slack).
      if (!step.allFinite() || step.norm() > 1e-3)
      {
        break;
      }
      Eigen::Vector3d f_new;
      const bool ok = netForce(*b + step, &f_new);
      if (!ok || !(f_new.norm() < force->norm()))
      {
        chains_at_b = false;
        break;
      }
      *b += step;
      *force = f_new;
      chains_at_b = true;
    }
  }
  else
  {
    *have_stiffness = false;
  }
  // Leave the chains at b.
  return chains_at_b || netForce(*b, force);
}

EquilibriumResult EquilibriumSolver::solveFreeSpans(const CableArray& free_length_m,
                                                    double load_mass_kg,
                                                    const Eigen::Vector3d& guess)
{
  return solve(Mode::kFreeSpan, free_length_m, load_mass_kg, guess);
}

EquilibriumResult EquilibriumSolver::solvePayouts(const CableArray& payout_m, double load_mass_kg,
                                                  const Eigen::Vector3d& guess)
{
  return solve(Mode::kPayout, payout_m, load_mass_kg, guess);
}

EquilibriumResult EquilibriumSolver::solve(Mode mode, const CableArray& lengths,
                                           double load_mass_kg, const Eigen::Vector3d& guess)
{
  EquilibriumResult result;
  result.pose = pose_;
  if (!validInput(lengths, load_mass_kg, guess))
  {
    result.message = "NaN, infinite or non-positive length, mass or guess";
    return result;
  }
  load_weight_n_ = load_mass_kg * geometry_.gravity_m_per_s2;
  evaluations_ = 0;
  chain_failed_ = false;

  Eigen::Vector3d b = guess;
  startExitAngles(mode, b);
  mode_ = mode;
  if (mode == Mode::kPayout)
  {
    payout_fixed_ = lengths;
  }

  bool pulley_converged = false;
  bool points_ok = true;
  Eigen::Vector3d grad = Eigen::Vector3d::Zero();
  // A warm solve near the last solution starts from its stiffness.
  const bool warm_stiffness = have_solution_ && have_last_stiffness_;
  Eigen::Matrix3d stiffness = warm_stiffness ? last_stiffness_ : Eigen::Matrix3d::Zero();
  bool have_stiffness = warm_stiffness;
  int round = 0;
  for (; round < config_.max_pulley_iterations && !pulley_converged; ++round)
  {
    if (!fixPulleySides(mode, b, lengths))
    {
      result.message = "pay-out shorter than the pulley wrap and vertical run";
      return result;
    }
    // Energies relative to the start height: differences of ~1e-12 J stay resolvable.
    reference_height_m_ = b.z();
    points_ok = settle(round > 0 || warm_stiffness, &b, &grad, &stiffness, &have_stiffness);
    pulley_converged = followExitAngles(b) < config_.pulley_tolerance_m;
  }

  // The chains are at b (last call of netForce); judge that point.
  chain_failed_ = !points_ok;
  extrapolate_alpha_ = mode == Mode::kPayout && pulley_converged && points_ok;
  last_stiffness_ = stiffness;
  have_last_stiffness_ = have_stiffness && points_ok;
  pose_ = b;
  have_solution_ = true;
  updateCableStates();
  result.pose = b;
  result.residual_force_n = grad.norm();
  result.pulley_iterations = round;
  result.evaluations = evaluations_;
  judge(chain_failed_, config_.force_tolerance_n, pulley_converged, &result);
  return result;
}

void EquilibriumSolver::startExitAngles(Mode mode, const Eigen::Vector3d& b)
{
  const double r = geometry_.pulley_radius_m;
  const double w = geometry_.cable.weight_per_length_n_per_m;
  if (!have_solution_)
  {
    // Exit angle of a straight cable from the wheel towards B; no tension yet.
    for (int i = 0; i < kNumCables; ++i)
    {
      const Eigen::Vector3d d = b - geometry_.cables[i].pulley_axis_point;
      const double rho = std::hypot(d.x(), d.y());
      alpha_[i] = std::atan2(rho, -d.z());
      tension_u_[i] = 0.0;
      mu_[i] = w * r * std::sin(alpha_[i]);
      chains_[i].resetWarmStart();
    }
    alpha_before_ = alpha_;
  }
  else if (mode == Mode::kPayout && extrapolate_alpha_)
  {
    // Successive pay-out solves of a moving plant: U moves smoothly, so the linear
    // extrapolation of the exit angles saves one pulley round (a slack span's U moves
    // ~0.1 mm per 10 ms step, 1000 times the tolerance). Only a warm start.
    for (int i = 0; i < kNumCables; ++i)
    {
      const double d = std::max(std::min(alpha_[i] - alpha_before_[i], 0.02), -0.02);
      alpha_before_[i] = alpha_[i];
      alpha_[i] += d;
    }
  }
  else
  {
    alpha_before_ = alpha_;
  }
}

bool EquilibriumSolver::fixPulleySides(Mode mode, const Eigen::Vector3d& b,
                                       const CableArray& lengths)
{
  const double r = geometry_.pulley_radius_m;
  for (int i = 0; i < kNumCables; ++i)
  {
    u_fixed_[i] = exitPoint(i, b, alpha_[i], nullptr);
    wrap_fixed_[i] = r * (M_PI - alpha_[i]);
    u_above_a_fixed_[i] = r * std::sin(alpha_[i]);
    l0_fixed_[i] = lengths[i];
    // A pay-out must at least cover the pulley side stretched by 5 % (Dyneema breaks at
    // ~3.5 %): the rest is the free span.
    if (mode == Mode::kPayout &&
        !(lengths[i] - (wrap_fixed_[i] + vertical_run_m_[i]) / 1.05 > 1e-3))
    {
      return false;
    }
  }
  return true;
}

bool EquilibriumSolver::settle(bool try_newton_first, Eigen::Vector3d* b, Eigen::Vector3d* grad,
                               Eigen::Matrix3d* stiffness, bool* have_stiffness)
{
  // Net force (N) at which the Newton polish stops: far below force_tolerance_n.
  const double polish_target_n = 1e-3 * config_.force_tolerance_n;
  if (try_newton_first)
  {
    // U moved by less than a few um since the last round, or B is near the last solution:
    // Newton steps (with the stiffness of the previous round or solve if there is one)
    // replace a fresh minimisation.
    bool points_ok = netForce(*b, grad);
    points_ok = points_ok && polish(b, grad, stiffness, have_stiffness, polish_target_n);
    if (points_ok && grad->norm() <= polish_target_n)
    {
      return true;
    }
  }
  double x[3] = {b->x(), b->y(), b->z()};
  double f_min = 0.0;
  chain_failed_ = false;
  const nlopt_result nlopt_status = nlopt_optimize(static_cast<nlopt_opt>(opt_), x, &f_min);
  if (nlopt_status < 0 && nlopt_status != NLOPT_ROUNDOFF_LIMITED)
  {
    // Keep the best point NLopt reports; convergence is judged on the net force below.
    x[0] = std::isfinite(x[0]) ? x[0] : b->x();
    x[1] = std::isfinite(x[1]) ? x[1] : b->y();
    x[2] = std::isfinite(x[2]) ? x[2] : b->z();
  }
  *b = Eigen::Vector3d(x[0], x[1], x[2]);
  // Chains at the final point (NLopt's last evaluation need not be its best point).
  const bool points_ok = netForce(*b, grad);
  // L-BFGS stalls at ~1e-4 N: below that the energy decrease of a step (~f^2 / 2k) is
  // lost in the ~1e-13 J rounding noise of the chain energies. The force itself is
  // smooth to ~1e-10 N: Newton on it, with a finite-difference stiffness.
  *have_stiffness = false;
  return points_ok && polish(b, grad, stiffness, have_stiffness, polish_target_n);
}

double EquilibriumSolver::followExitAngles(const Eigen::Vector3d& b)
{
  // U from the direction of the cable at its end: moving U by dU turns a taut span by
  // ~dU / L0, so this fixed point contracts by ~r / L0 per round (more for a very slack
  // span, still < 1): plain iterations.
  double max_du = 0.0;
  for (int i = 0; i < kNumCables; ++i)
  {
    const double alpha_out = chains_[i].exitAngle();
    tension_u_[i] = chains_[i].tensionAtU();
    max_du = std::max(max_du, (exitPoint(i, b, alpha_out, nullptr) - u_fixed_[i]).norm());
    alpha_[i] = alpha_out;
  }
  return max_du;
}

void EquilibriumSolver::updateCableStates()
{
  const double w = geometry_.cable.weight_per_length_n_per_m;
  for (int i = 0; i < kNumCables; ++i)
  {
    const CableChain& chain = chains_[i];
    CableState& s = cables_[i];
    s.free_length_m = chain.freeLength();
    s.force_plane = chain.forcePlane();
    s.force_world = chain.forceWorld();
    s.tension_at_b_n = chain.tensionAtB();
    s.tension_at_u_n = chain.tensionAtU();
    s.exit_angle_rad = chain.exitAngle();
    s.exit_point = u_fixed_[i];
    exitPoint(i, pose_, s.exit_angle_rad, &s.azimuth_rad);
    // Pulley side at the free span's potential (tension continuous over the wheel); in the
    // pay-out mode this gives back the pay-out (to ~1e-12 m), and it warm-starts the split.
    double d1 = 0.0;
    double d2 = 0.0;
    chain.lengthDerivatives(&d1, &d2);
    mu_[i] = d1 - w * (geometry_.cables[i].pulley_axis_point.z() - reference_height_m_);
    s.payout_m = s.free_length_m + nonFree(i, wrap_fixed_[i], u_above_a_fixed_[i], mu_[i]).length_m;
    s.slack = s.tension_at_b_n < config_.slack_tension_threshold_n;
  }
}

}  // namespace sim
}  // namespace cdpr_printer
