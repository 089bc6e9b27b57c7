// The pulley side of a cable (the vertical run from the winch A0 up to A and the wrap over
// the wheel to U, on a fixed path along which the material slides freely), and the split of
// a winch pay-out between it and the free span (the pay-out mode of EquilibriumSolver).
#include "cdpr_printer/sim/equilibrium.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace sim
{
namespace
{
// Pay-out split of one cable (solvePayoutSplit): Newton iterations on mu, stop when the free
// span's and the pulley side's potentials agree to this (relative; ~1e-12 m of cable).
constexpr double kSplitTolerance = 1e-10;
constexpr int kMaxSplitIterations = 40;

// Tension of a cable whose q = T + T^2 / 2 EA is given (q > 0), without cancellation.
double tensionFromQ(double q, double ea)
{
  return 2.0 * q / (1.0 + std::sqrt(1.0 + 2.0 * q / ea));
}
}  // namespace

EquilibriumSolver::NonFree EquilibriumSolver::nonFree(int cable, double wrap_m, double u_above_a_m,
                                                      double mu) const
{
  // A cable on a fixed path (the wrap at the height of U, the vertical run from A down to
  // A0) whose material slides freely: mu = -T - T^2 / 2 EA + w z is uniform along it, so
  // q(z) = T + T^2 / 2 EA = w z - mu. Per unit of path: unstrained length 1 / sigma
  // (sigma = 1 + T / EA = sqrt(1 + 2 q / EA)), complementary energy T. Where q <= 0 the path
  // holds unstretched cable at zero tension (length 1, complementary energy q). The run's
  // integrals over z are closed-form (q is linear in z).
  const double ea = geometry_.cable.axial_stiffness_n;
  const double w = geometry_.cable.weight_per_length_n_per_m;
  NonFree out{0.0, 0.0, 0.0};
  // Wrap (its material's weight counted at the height of U: the wheel is 7.5 cm tall).
  const double q_wrap = w * u_above_a_m - mu;
  if (q_wrap > 0.0)
  {
    const double t = tensionFromQ(q_wrap, ea);
    const double sigma = 1.0 + t / ea;
    out.length_m += wrap_m / sigma;
    out.dlength_dmu += wrap_m / (ea * sigma * sigma * sigma);
    out.phi_j += wrap_m * t;
  }
  else
  {
    out.length_m += wrap_m;
    out.phi_j += wrap_m * q_wrap;
  }
  // Vertical run, z from -h (A0) to 0 (A).
  const double h = vertical_run_m_[cable];
  const double q_top = -mu;
  const double q_bottom = q_top - w * h;
  if (q_top <= 0.0)
  {
    out.length_m += h;
    out.phi_j += 0.5 * h * (q_top + q_bottom);
    return out;
  }
  // Stretched part: from the top down to where q reaches 0 (or to A0).
  const double h_active = q_bottom > 0.0 ? h : q_top / w;
  const double t_top = tensionFromQ(q_top, ea);
  const double t_bottom = q_bottom > 0.0 ? tensionFromQ(q_bottom, ea) : 0.0;
  const double s_top = 1.0 + t_top / ea;
  const double s_bottom = 1.0 + t_bottom / ea;
  // int dz / sigma = (EA / w)(s_top - s_bottom), s_top^2 - s_bottom^2 = 2 w h / EA.
  const double active_length = 2.0 * h_active / (s_top + s_bottom);
  out.length_m += active_length + (h - h_active);
  out.dlength_dmu += active_length / (ea * s_top * s_bottom);
  out.phi_j +=
      active_length * (0.5 * (t_top + t_bottom) +
                       (t_top * t_top + t_top * t_bottom + t_bottom * t_bottom) / (3.0 * ea));
  if (q_bottom < 0.0)
  {
    out.phi_j += 0.5 * (h - h_active) * q_bottom;
  }
  return out;
}

double EquilibriumSolver::nonFreeLength(int cable, double exit_angle_rad,
                                        double tension_at_u_n) const
{
  const double ea = geometry_.cable.axial_stiffness_n;
  const double w = geometry_.cable.weight_per_length_n_per_m;
  const double t = std::max(tension_at_u_n, 0.0);
  const double r = geometry_.pulley_radius_m;
  const double u_above_a = r * std::sin(exit_angle_rad);
  const double mu = w * u_above_a - (t + 0.5 * t * t / ea);
  return nonFree(cable, r * (M_PI - exit_angle_rad), u_above_a, mu).length_m;
}

bool EquilibriumSolver::solvePayoutSplit(int i, const Eigen::Vector3d& b, double* energy_j)
{
  // Find mu (pulley side's chemical potential, heights from A_i) such that the free span of
  // L0 = P - L_nf(mu) has dE_chain/dL0 = mu: r(mu) = mu_chain(P - L_nf(mu)) - mu = 0. r falls
  // strictly (dr/dmu = -E_chain'' L_nf' - 1 <= -1 up to a tiny term for very slack spans), so
  // Newton safeguarded by a bracket always converges; warm-started it takes 1-2 chain solves.
  const double w = geometry_.cable.weight_per_length_n_per_m;
  const Eigen::Vector3d& a = geometry_.cables[i].pulley_axis_point;
  const Eigen::Vector3d fallback(b.x() - a.x(), b.y() - a.y(), 0.0);
  // Heights of the chain are from reference_height_m_, those of the pulley side from A.
  const double shift = w * (a.z() - reference_height_m_);
  CableChain& chain = chains_[i];
  double mu = mu_[i];
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool converged = false;
  NonFree nf{0.0, 0.0, 0.0};
  for (int it = 0; it < kMaxSplitIterations; ++it)
  {
    nf = nonFree(i, wrap_fixed_[i], u_above_a_fixed_[i], mu);
    const double l0 = payout_fixed_[i] - nf.length_m;
    if (!(l0 > 1e-3))
    {
      // Too little free span at this tension: more tension (lower mu) shortens the pulley side.
      hi = mu;
      mu = std::isfinite(lo) ? 0.5 * (lo + hi) : mu - std::max(1.0, std::abs(mu));
      continue;
    }
    if (!chain.solve(u_fixed_[i], b, l0, fallback, reference_height_m_))
    {
      return false;
    }
    double d1 = 0.0;
    double d2 = 0.0;
    chain.lengthDerivatives(&d1, &d2);
    const double residual = (d1 - shift) - mu;
    const double scale = 1.0 + std::abs(mu);
    if (std::abs(residual) <= kSplitTolerance * scale)
    {
      converged = true;
      break;
    }
    if (residual > 0.0)
    {
      lo = mu;
    }
    else
    {
      hi = mu;
    }
    double slope = -d2 * nf.dlength_dmu - 1.0;
    if (!(slope < -0.5))
    {
      slope = -1.0;
    }
    double next = mu - residual / slope;
    if (!(next > lo && next < hi))
    {
      next = 0.5 * (lo + hi);
    }
    if (std::abs(next - mu) <= 4.0 * std::numeric_limits<double>::epsilon() * scale)
    {
      // Rounding floor of the potentials (~1e-13 N): as good as it gets.
      converged = std::abs(residual) <= 1e3 * kSplitTolerance * scale;
      break;
    }
    mu = next;
  }
  mu_[i] = mu;
  // Pulley-side energy at the same mu (its length is exactly P - L0): Phi + mu L, plus the
  // weight of its material moved from heights above A to heights above the reference.
  *energy_j = chain.energy() + nf.phi_j + mu * nf.length_m + shift * nf.length_m;
  return converged;
}

}  // namespace sim
}  // namespace cdpr_printer
