#include "cdpr_printer/sim/cable_chain.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace sim
{
namespace
{
// Smooths |G| at G = 0 (a segment at zero tension); far below any force of interest.
constexpr double kTensionEpsilonSq = 1e-18;
// Closure tolerance of the chain (m); the rounding floor of the span sum is ~1e-15 m, a
// stall above the tolerance is accepted below 1e-10 m (newton()).
constexpr double kClosureTolerance = 1e-13;
constexpr int kMaxNewtonIterations = 80;
}  // namespace

CableChain::CableChain(double axial_stiffness_n, double weight_per_length_n_per_m, int segments)
  : ea_n_(axial_stiffness_n), w_n_per_m_(weight_per_length_n_per_m)
{
  setSegments(segments);
}

void CableChain::setSegments(int segments)
{
  segments_ = std::min(std::max(segments, 1), kMaxChainSegments);
  have_solution_ = false;
}

void CableChain::dual(const Eigen::Vector2d& f, const Eigen::Vector2d& d, DualEval* out) const
{
  // Per segment j: G_j = -F + k_j L0 e_z, k_j = w (j + 1/2) / N; m_j = dpsi/dG = n + G/EA
  // (n = G/|G|), P_j = d2psi/dG2 = (I - n n') / |G| + I / EA. The derivatives with respect
  // to L0 (l = L0 / N):
  //   Psi_L  = sum (|G_j| + |G_j|^2/2EA) / N + l k_j m_j,z
  //   Psi_FL = -sum m_j / N + l k_j P_j e_z,  Psi_LL = sum 2 k_j m_j,z / N + l k_j^2 P_j,zz
  //   Psi_FF = sum l P_j.
  // One sqrt and one division per segment serve all of them.
  const double n_seg = static_cast<double>(segments_);
  const double inv_n = 1.0 / n_seg;
  const double l = free_length_m_ / segments_;
  const double inv_ea = 1.0 / ea_n_;
  double psi = f.dot(d);
  double scale = 0.0;
  double span_x = 0.0;
  double span_z = 0.0;
  double h_xx = 0.0;
  double h_xz = 0.0;
  double h_zz = 0.0;
  double elastic_sum = 0.0;
  double rise = 0.0;
  double weighted_rise = 0.0;
  double psi_l = 0.0;
  double psi_ll = 0.0;
  double psi_fl_x = 0.0;
  double psi_fl_z = 0.0;
  const double gx = -f.x();
  const double gx2 = gx * gx;
  for (int j = 0; j < segments_; ++j)
  {
    const double gz = -f.y() + w_n_per_m_ * (j + 0.5) * l;
    const double k = w_n_per_m_ * (j + 0.5) * inv_n;
    const double g2 = gx2 + gz * gz;
    const double gn = std::sqrt(g2 + kTensionEpsilonSq);
    const double inv_gn = 1.0 / gn;
    const double nx = gx * inv_gn;
    const double nz = gz * inv_gn;
    const double seg_psi = gn + 0.5 * g2 * inv_ea;
    psi += l * seg_psi;
    scale += l * gn;
    const double c = l * inv_gn;
    span_x += c * gx;
    span_z += c * gz;
    h_xx += c * (1.0 - nx * nx);
    h_xz -= c * nx * nz;
    h_zz += c * (1.0 - nz * nz);
    elastic_sum += g2;
    const double mx = nx + gx * inv_ea;
    const double mz = nz + gz * inv_ea;
    rise += l * mz;
    weighted_rise += (j + 1 < segments_ ? 1.0 : 0.5) * rise;
    const double p_xz = -nx * nz * inv_gn;
    const double p_zz = (1.0 - nz * nz) * inv_gn + inv_ea;
    psi_l += seg_psi * inv_n + l * k * mz;
    psi_fl_x -= mx * inv_n + l * k * p_xz;
    psi_fl_z -= mz * inv_n + l * k * p_zz;
    psi_ll += 2.0 * k * mz * inv_n + l * k * k * p_zz;
  }
  out->psi = psi;
  out->scale = scale + std::abs(f.dot(d));
  // The elastic part of the span is linear in the segment forces: summed in closed form.
  const double s_mid_sum = 0.5 * free_length_m_ * free_length_m_;  // sum_j l * s_j
  span_x += -f.x() * free_length_m_ * inv_ea;
  span_z += (-f.y() * free_length_m_ + w_n_per_m_ * s_mid_sum) * inv_ea;
  out->grad = Eigen::Vector2d(d.x() - span_x, d.y() - span_z);
  const double diag = free_length_m_ * inv_ea;
  out->hess << h_xx + diag, h_xz, h_xz, h_zz + diag;
  out->elastic_j = 0.5 * l * elastic_sum * inv_ea;
  out->weighted_rise_m = weighted_rise;
  out->psi_l = psi_l;
  out->psi_ll = psi_ll;
  out->psi_fl = Eigen::Vector2d(psi_fl_x, psi_fl_z);
}

namespace
{
// x = A^-1 v for a symmetric positive definite 2x2 A (Psi's Hessian).
Eigen::Vector2d solveSpd2(const Eigen::Matrix2d& a, const Eigen::Vector2d& v)
{
  const double det = a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0);
  return Eigen::Vector2d(a(1, 1) * v.x() - a(0, 1) * v.y(), a(0, 0) * v.y() - a(1, 0) * v.x()) /
         det;
}
}  // namespace

Eigen::Vector2d CableChain::coldStart(const Eigen::Vector2d& d) const
{
  // Straight-line estimate: tension from the stretch if the chord is longer than the cable,
  // else of the order of the cable's weight. Newton does the rest (Psi is convex).
  const double chord = d.norm();
  const double tension =
      std::max(ea_n_ * (chord / free_length_m_ - 1.0), 0.0) + w_n_per_m_ * free_length_m_;
  return chord > 0.0 ? Eigen::Vector2d(-tension * d / chord) : Eigen::Vector2d(0.0, -tension);
}

bool CableChain::newton(const Eigen::Vector2d& d, Eigen::Vector2d* f_io, DualEval* eval) const
{
  Eigen::Vector2d f = *f_io;
  DualEval cur;
  dual(f, d, &cur);
  bool converged = false;
  for (int it = 0; it < kMaxNewtonIterations; ++it)
  {
    const double res = cur.grad.norm();
    if (res < kClosureTolerance)
    {
      converged = true;
      break;
    }
    const Eigen::Vector2d step = -solveSpd2(cur.hess, cur.grad);
    if (!step.allFinite())
    {
      break;
    }
    double t = 1.0;
    DualEval trial;
    Eigen::Vector2d f_new;
    bool accepted = false;
    for (int ls = 0; ls < 60; ++ls)
    {
      f_new = f + t * step;
      dual(f_new, d, &trial);
      // Armijo on Psi; near the solution Psi's decrease drowns in rounding (Psi is a sum of
      // terms of size `scale`), then a smaller closure residual decides.
      const double rounding = 1e-12 * (cur.scale + trial.scale);
      if (trial.psi <= cur.psi + 1e-4 * t * cur.grad.dot(step) ||
          (trial.psi <= cur.psi + rounding && trial.grad.norm() < 0.5 * res))
      {
        accepted = true;
        break;
      }
      t *= 0.5;
    }
    if (!accepted)
    {
      break;
    }
    f = f_new;
    cur = trial;
  }
  *eval = cur;
  *f_io = f;
  return converged || cur.grad.norm() < 1e-10;
}

bool CableChain::solve(const Eigen::Vector3d& u, const Eigen::Vector3d& b, double free_length_m,
                       const Eigen::Vector3d& fallback_plane_dir, double reference_height_m)
{
  if (!u.allFinite() || !b.allFinite() || !(free_length_m > 0.0) || !std::isfinite(free_length_m))
  {
    return false;
  }
  const double previous_length_m = free_length_m_;
  free_length_m_ = free_length_m;
  const Eigen::Vector3d dvec = u - b;
  Eigen::Vector3d h(b.x() - u.x(), b.y() - u.y(), 0.0);
  const double hn = h.norm();
  if (hn > 1e-12)
  {
    plane_dir_ = h / hn;
  }
  else
  {
    plane_dir_ = Eigen::Vector3d(fallback_plane_dir.x(), fallback_plane_dir.y(), 0.0);
    plane_dir_ = plane_dir_.norm() > 0.0 ? plane_dir_.normalized() : Eigen::Vector3d::UnitX();
  }
  const Eigen::Vector2d d(dvec.dot(plane_dir_), dvec.z());

  bool converged = false;
  DualEval eval;
  Eigen::Vector2d f = force_;
  // Starts, best first: the last solution moved to first order to the new ends and length
  // (the implicit function of closure: Psi_FF dF = -(dd + Psi_FL dL0)), the last solution
  // itself, the straight-line estimate (a far trial point of the outer minimisation).
  const bool warm = have_solution_ && force_.allFinite();
  Eigen::Vector2d predicted = force_;
  if (warm)
  {
    const Eigen::Vector2d closure_change =
        (d - d_plane_) + psi_fl_ * (free_length_m - previous_length_m);
    predicted = force_ - solveSpd2(psi_ff_, closure_change);
  }
  const bool use_prediction = warm && predicted.allFinite();
  for (int attempt = use_prediction ? 0 : (warm ? 1 : 2); attempt < 3 && !converged; ++attempt)
  {
    f = attempt == 0 ? predicted : (attempt == 1 ? force_ : coldStart(d));
    converged = newton(d, &f, &eval);
  }
  residual_m_ = eval.grad.norm();
  if (!converged)
  {
    have_solution_ = false;
    return false;
  }
  force_ = f;
  have_solution_ = true;
  d_plane_ = d;
  b_ = b;
  psi_ff_ = eval.hess;
  psi_fl_ = eval.psi_fl;

  u_height_rel_m_ = u.z() - reference_height_m;
  d_energy_dl0_ = w_n_per_m_ * u_height_rel_m_ - eval.psi_l;
  d2_energy_dl0_ = -eval.psi_ll + psi_fl_.dot(solveSpd2(psi_ff_, psi_fl_));

  // Minimum potential energy: elastic + the node weights w l at their heights (B and U count
  // half).
  const double l = free_length_m_ / segments_;
  const double b_height = b.z() - reference_height_m;
  energy_j_ = eval.elastic_j + w_n_per_m_ * l * (segments_ * b_height + eval.weighted_rise_m);
  // The chain closes on U only to ~1e-12 m; with ~400 N at the ends that is ~1e-10 J, more
  // than the energy differences L-BFGS must resolve near the minimum. First-order correction
  // to the exact end: E(U) = E(U + r) - R . r, R = w L0 e_z - F the force holding the U end.
  const Eigen::Vector2d span = d - eval.grad;
  const Eigen::Vector3d closure = b + span.x() * plane_dir_ + span.y() * kUp() - u;
  const Eigen::Vector3d hold_u = -forceWorld() + w_n_per_m_ * free_length_m_ * kUp();
  energy_j_ -= hold_u.dot(closure);
  return true;
}

void CableChain::lengthDerivatives(double* first_j_per_m, double* second_n_per_m) const
{
  // By the envelope theorem on Psi (cable_chain.h), from the sums of the last solve.
  *first_j_per_m = d_energy_dl0_;
  *second_n_per_m = d2_energy_dl0_;
}

Eigen::Vector3d CableChain::node(int k) const
{
  const int last = std::min(std::max(k, 0), segments_);
  const double l = free_length_m_ / segments_;
  Eigen::Vector3d p = b_;
  for (int j = 0; j < last; ++j)
  {
    const Eigen::Vector2d g(-force_.x(), -force_.y() + w_n_per_m_ * (j + 0.5) * l);
    const double gn = std::sqrt(g.squaredNorm() + kTensionEpsilonSq);
    const Eigen::Vector2d step = l * (g / gn + g / ea_n_);
    p += step.x() * plane_dir_ + step.y() * kUp();
  }
  return p;
}

double CableChain::tensionAtU() const
{
  return Eigen::Vector2d(-force_.x(), -force_.y() + w_n_per_m_ * free_length_m_).norm();
}

double CableChain::exitAngle() const
{
  return std::atan2(force_.x(), w_n_per_m_ * free_length_m_ - force_.y());
}

double CableChain::stretchedLength() const
{
  const double l = free_length_m_ / segments_;
  double length = 0.0;
  for (int j = 0; j < segments_; ++j)
  {
    const Eigen::Vector2d g(-force_.x(), -force_.y() + w_n_per_m_ * (j + 0.5) * l);
    length += l * (1.0 + g.norm() / ea_n_);
  }
  return length;
}

CablePoint CableChain::pointAt(double s_from_b_m) const
{
  CablePoint p;
  const double s =
      std::min(std::max(std::isfinite(s_from_b_m) ? s_from_b_m : 0.0, 0.0), free_length_m_);
  const double l = free_length_m_ / segments_;
  const double x = l > 0.0 ? s / l : 0.0;
  const int k = std::min(static_cast<int>(x), segments_ - 1);
  const double t = x - k;
  const Eigen::Vector3d node_k = node(k);
  const Eigen::Vector3d node_k1 = node(k + 1);
  p.position = node_k + t * (node_k1 - node_k);
  const Eigen::Vector2d g(-force_.x(), -force_.y() + w_n_per_m_ * s);
  p.tension_n = g.norm();
  if (p.tension_n > 1e-12)
  {
    p.tangent = (g.x() * plane_dir_ + g.y() * kUp()) / p.tension_n;
  }
  else
  {
    const Eigen::Vector3d seg = node_k1 - node_k;
    p.tangent = seg.norm() > 0.0 ? Eigen::Vector3d(seg.normalized()) : Eigen::Vector3d::UnitZ();
  }
  return p;
}

}  // namespace sim
}  // namespace cdpr_printer
