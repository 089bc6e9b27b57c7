#include "cdpr_printer/sim/equilibrium.h"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
static bool dbgTrace(){static int v=std::getenv("EQ_TRACE")?1:0;return v;}
static bool dbgNoAccel(){static int v=std::getenv("EQ_NOACCEL")?1:0;return v;}

namespace cdpr_printer
{
namespace sim
{
namespace
{
// One step of the fixed point x -> g(x), accelerated by the secant of the last two rounds
// (1-D per unknown): x + (g - x) / (1 - slope), the slope capped, the step at most 10x the
// plain one.
double accelerate(int round, double in, double out, double* in_prev, double* out_prev)
{
  double next = out;
  if (!dbgNoAccel() && round > 0 && std::abs(in - *in_prev) > 1e-15)
  {
    const double slope = std::min((out - *out_prev) / (in - *in_prev), 0.95);
    const double plain = out - in;
    next = in + std::max(std::min(plain / (1.0 - slope), 10.0 * std::abs(plain)),
                         -10.0 * std::abs(plain));
  }
  *in_prev = in;
  *out_prev = out;
  return next;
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

void EquilibriumSolver::setSegments(int segments)
{
  config_.segments = std::min(std::max(segments, 2), kMaxChainSegments);
  for (auto& chain : chains_)
  {
    chain.setSegments(config_.segments);
  }
}

void EquilibriumSolver::resetWarmStart()
{
  have_solution_ = false;
  for (auto& chain : chains_)
  {
    chain.resetWarmStart();
  }
}

double EquilibriumSolver::nonFreeLength(int cable, double exit_angle_rad,
                                        double tension_at_u_n) const
{
  const double ea = geometry_.cable.axial_stiffness_n;
  const double w = geometry_.cable.weight_per_length_n_per_m;
  const double tension = std::max(tension_at_u_n, 0.0);
  const double wrap = geometry_.pulley_radius_m * (M_PI - exit_angle_rad) / (1.0 + tension / ea);
  // The vertical run carries the pulley tension minus its own weight; its mean stretches it.
  const double run = vertical_run_m_[cable];
  const double run_tension = std::max(tension - 0.5 * w * run, 0.0);
  return wrap + run / (1.0 + run_tension / ea);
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
    const Eigen::Vector3d& a = geometry_.cables[i].pulley_axis_point;
    const Eigen::Vector3d fallback(b.x() - a.x(), b.y() - a.y(), 0.0);
    if (!chains_[i].solve(u_fixed_[i], b, l0_fixed_[i], fallback, reference_height_m_))
    {
      chain_failed_ = true;
    }
    e += chains_[i].energy();
    g += chains_[i].forceWorld();
  }
  if (grad != nullptr)
  {
    *grad = g;
  }
  return e;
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
  bool valid = guess.allFinite() && std::isfinite(load_mass_kg) && load_mass_kg >= 0.0;
  for (double l : lengths)
  {
    valid = valid && std::isfinite(l) && l > 0.0;
  }
  if (!valid)
  {
    result.message = "NaN, infinite or non-positive length, mass or guess";
    return result;
  }
  load_weight_n_ = load_mass_kg * geometry_.gravity_m_per_s2;
  evaluations_ = 0;
  chain_failed_ = false;

  Eigen::Vector3d b = guess;
  if (!have_solution_)
  {
    // Exit angle of a straight cable from the wheel towards B; no tension yet.
    for (int i = 0; i < kNumCables; ++i)
    {
      const Eigen::Vector3d d = b - geometry_.cables[i].pulley_axis_point;
      const double rho = std::hypot(d.x(), d.y());
      alpha_[i] = std::atan2(rho, -d.z());
      tension_u_[i] = 0.0;
      chains_[i].resetWarmStart();
    }
  }

  nlopt_opt opt = static_cast<nlopt_opt>(opt_);
  bool pulley_converged = false;
  nlopt_result nlopt_status = NLOPT_SUCCESS;
  int round = 0;
  std::array<double, kNumCables> alpha_in_prev{};
  std::array<double, kNumCables> alpha_out_prev{};
  std::array<double, kNumCables> l0_in_prev{};
  std::array<double, kNumCables> l0_out_prev{};
  std::array<double, kNumCables> l0_next{};
  for (; round < config_.max_pulley_iterations && !pulley_converged; ++round)
  {
    for (int i = 0; i < kNumCables; ++i)
    {
      u_fixed_[i] = exitPoint(i, b, alpha_[i], nullptr);
      if (mode == Mode::kFreeSpan)
      {
        l0_fixed_[i] = lengths[i];
      }
      else
      {
        l0_fixed_[i] = round == 0 ? lengths[i] - nonFreeLength(i, alpha_[i], tension_u_[i])
                                  : l0_next[i];
      }
      if (!(l0_fixed_[i] > 1e-3))
      {
        result.message = "pay-out shorter than the pulley wrap and vertical run";
        return result;
      }
    }
    // Energies relative to the start height: differences of ~1e-12 J stay resolvable.
    reference_height_m_ = b.z();
    double x[3] = {b.x(), b.y(), b.z()};
    double f_min = 0.0;
    nlopt_status = nlopt_optimize(opt, x, &f_min);
    if (nlopt_status < 0 && nlopt_status != NLOPT_ROUNDOFF_LIMITED)
    {
      // Keep the best point NLopt reports; convergence is judged on the net force below.
      x[0] = std::isfinite(x[0]) ? x[0] : b.x();
      x[1] = std::isfinite(x[1]) ? x[1] : b.y();
      x[2] = std::isfinite(x[2]) ? x[2] : b.z();
    }
    b = Eigen::Vector3d(x[0], x[1], x[2]);
    // Chains at the final point (NLopt's last evaluation need not be its best point).
    energy(b, nullptr);

    double max_du = 0.0;
    double max_dl = 0.0;
    for (int i = 0; i < kNumCables; ++i)
    {
      // (alpha, L0) -> (exit angle, pay-out split) of the solution is a contraction, but a
      // slow one: for a slack cable its shape depends strongly on U, and for a taut one the
      // stretch of the 3.8 m vertical run feeds back on the free span (factor ~run / (run +
      // L0) ~ 0.5-0.8). Secant (Steffensen-like) acceleration per cable on both.
      const double alpha_out = chains_[i].exitAngle();
      tension_u_[i] = chains_[i].tensionAtU();
      const double alpha_next = accelerate(round, alpha_[i], alpha_out, &alpha_in_prev[i],
                                           &alpha_out_prev[i]);
      max_du = std::max(max_du, (exitPoint(i, b, alpha_next, nullptr) - u_fixed_[i]).norm());
      alpha_[i] = alpha_next;
      if (mode == Mode::kPayout)
      {
        const double l0_out = lengths[i] - nonFreeLength(i, alpha_out, tension_u_[i]);
        max_dl = std::max(max_dl, std::abs(l0_out - l0_fixed_[i]));
        l0_next[i] = accelerate(round, l0_fixed_[i], l0_out, &l0_in_prev[i], &l0_out_prev[i]);
      }
    }
    pulley_converged = max_du < config_.pulley_tolerance_m && max_dl < config_.pulley_tolerance_m;
    if (dbgTrace()) { fprintf(stderr, "  round %d nlopt %d evals %d du %.3e dl %.3e B %.9f %.9f %.9f T %.2f %.2f %.2f %.2f L0 %.9f %.9f %.9f %.9f\n", round, (int)nlopt_status, evaluations_, max_du, max_dl, b.x(), b.y(), b.z(), chains_[0].tensionAtB(), chains_[1].tensionAtB(), chains_[2].tensionAtB(), chains_[3].tensionAtB(), l0_fixed_[0], l0_fixed_[1], l0_fixed_[2], l0_fixed_[3]); }
  }

  // Judge the final point only (a failed chain at a far trial point of L-BFGS is harmless).
  chain_failed_ = false;
  Eigen::Vector3d grad;
  energy(b, &grad);
  pose_ = b;
  have_solution_ = true;
  updateCableStates(mode);
  result.pose = b;
  result.residual_force_n = grad.norm();
  result.pulley_iterations = round;
  result.evaluations = evaluations_;
  if (chain_failed_)
  {
    result.status = EquilibriumStatus::kNotConverged;
    result.message = "a chain did not close (see CableChain::residual)";
  }
  else if (result.residual_force_n > config_.force_tolerance_n)
  {
    result.status = EquilibriumStatus::kNotConverged;
    result.message = "net force on B above force_tolerance_n";
  }
  else if (!pulley_converged)
  {
    result.status = EquilibriumStatus::kNotConverged;
    result.message = "pulley exit points did not settle";
  }
  else
  {
    result.status = EquilibriumStatus::kOk;
    result.message = "ok";
  }
  return result;
}

void EquilibriumSolver::updateCableStates(Mode mode)
{
  (void)mode;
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
    s.payout_m = s.free_length_m + nonFreeLength(i, s.exit_angle_rad, s.tension_at_u_n);
    s.slack = s.tension_at_b_n < config_.slack_tension_threshold_n;
  }
}

}  // namespace sim
}  // namespace cdpr_printer
