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

double CableChain::dual(const Eigen::Vector2d& f, const Eigen::Vector2d& d, Eigen::Vector2d* grad,
                        Eigen::Matrix2d* hess, double* scale) const
{
  const double l = free_length_m_ / segments_;
  double psi = f.dot(d);
  *scale = 0.0;
  Eigen::Vector2d span = Eigen::Vector2d::Zero();
  Eigen::Matrix2d h = Eigen::Matrix2d::Zero();
  double sum_inv_g = 0.0;
  for (int j = 0; j < segments_; ++j)
  {
    const Eigen::Vector2d g(-f.x(), -f.y() + w_n_per_m_ * (j + 0.5) * l);
    const double g2 = g.squaredNorm();
    const double gn = std::sqrt(g2 + kTensionEpsilonSq);
    psi += l * (gn + 0.5 * g2 / ea_n_);
    *scale += l * gn;
    if (grad != nullptr)
    {
      span += (l / gn) * g;
    }
    if (hess != nullptr)
    {
      const Eigen::Vector2d n = g / gn;
      const double c = l / gn;
      sum_inv_g += c;
      h.noalias() -= c * n * n.transpose();
    }
  }
  *scale += std::abs(f.dot(d));
  if (grad != nullptr)
  {
    // The elastic part of the span is linear in the segment forces: summed in closed form.
    const double s_mid_sum = 0.5 * free_length_m_ * free_length_m_;  // sum_j l * s_j
    const Eigen::Vector2d elastic(-f.x() * free_length_m_,
                                  -f.y() * free_length_m_ + w_n_per_m_ * s_mid_sum);
    span += elastic / ea_n_;
    *grad = d - span;
  }
  if (hess != nullptr)
  {
    h.diagonal().array() += sum_inv_g + free_length_m_ / ea_n_;
    *hess = h;
  }
  return psi;
}

Eigen::Vector2d CableChain::coldStart(const Eigen::Vector2d& d) const
{
  // Straight-line estimate: tension from the stretch if the chord is longer than the cable,
  // else of the order of the cable's weight. Newton does the rest (Psi is convex).
  const double chord = d.norm();
  const double tension =
      std::max(ea_n_ * (chord / free_length_m_ - 1.0), 0.0) + w_n_per_m_ * free_length_m_;
  return chord > 0.0 ? Eigen::Vector2d(-tension * d / chord) : Eigen::Vector2d(0.0, -tension);
}

bool CableChain::newton(const Eigen::Vector2d& d, Eigen::Vector2d* f_io, Eigen::Vector2d* grad_out,
                        int* iterations) const
{
  Eigen::Vector2d f = *f_io;
  Eigen::Vector2d grad;
  Eigen::Matrix2d hess;
  double scale = 0.0;
  double psi = dual(f, d, &grad, &hess, &scale);
  bool converged = false;
  int it = 0;
  for (; it < kMaxNewtonIterations; ++it)
  {
    const double res = grad.norm();
    if (res < kClosureTolerance)
    {
      converged = true;
      break;
    }
    const Eigen::Vector2d step = -hess.ldlt().solve(grad);
    double t = 1.0;
    Eigen::Vector2d f_new;
    Eigen::Vector2d grad_new;
    bool accepted = false;
    for (int ls = 0; ls < 60; ++ls)
    {
      f_new = f + t * step;
      double scale_new = 0.0;
      const double psi_new = dual(f_new, d, &grad_new, nullptr, &scale_new);
      // Armijo on Psi; near the solution Psi's decrease drowns in rounding (Psi is a sum of
      // terms of size `scale`), then a smaller closure residual decides.
      const double rounding = 1e-12 * (scale + scale_new);
      if (psi_new <= psi + 1e-4 * t * grad.dot(step) ||
          (psi_new <= psi + rounding && grad_new.norm() < 0.5 * res))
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
    psi = dual(f, d, &grad, &hess, &scale);
  }
  *iterations = it;
  *grad_out = grad;
  *f_io = f;
  return converged || grad.norm() < 1e-10;
}

bool CableChain::solve(const Eigen::Vector3d& u, const Eigen::Vector3d& b, double free_length_m,
                       const Eigen::Vector3d& fallback_plane_dir, double reference_height_m)
{
  if (!u.allFinite() || !b.allFinite() || !(free_length_m > 0.0) || !std::isfinite(free_length_m))
  {
    return false;
  }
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

  Eigen::Vector2d f = force_;
  bool converged = false;
  int iterations = 0;
  Eigen::Vector2d grad = Eigen::Vector2d::Zero();
  // Warm start first; if that fails (a far trial point of the outer minimisation), again
  // from the straight-line estimate.
  for (int attempt = (have_solution_ && f.allFinite()) ? 0 : 1; attempt < 2 && !converged;
       ++attempt)
  {
    if (attempt == 1)
    {
      f = coldStart(d);
    }
    converged = newton(d, &f, &grad, &iterations);
  }
  residual_m_ = grad.norm();
  iterations_ = iterations;
  if (!converged)
  {
    have_solution_ = false;
    return false;
  }
  force_ = f;
  have_solution_ = true;

  u_height_rel_m_ = u.z() - reference_height_m;

  // Node positions (from B) and minimum potential energy.
  const double l = free_length_m_ / segments_;
  nodes_[0] = b;
  double elastic = 0.0;
  const double b_height = b.z() - reference_height_m;
  double node_height_sum = 0.5 * b_height;
  double rise = 0.0;  // node height above B
  for (int j = 0; j < segments_; ++j)
  {
    const Eigen::Vector2d g(-f.x(), -f.y() + w_n_per_m_ * (j + 0.5) * l);
    const double g2 = g.squaredNorm();
    const double gn = std::sqrt(g2 + kTensionEpsilonSq);
    const Eigen::Vector2d step = l * (g / gn + g / ea_n_);
    nodes_[j + 1] = nodes_[j] + step.x() * plane_dir_ + step.y() * kUp();
    elastic += 0.5 * l * g2 / ea_n_;
    rise += step.y();
    node_height_sum += (j + 1 < segments_ ? 1.0 : 0.5) * (b_height + rise);
  }
  energy_j_ = elastic + w_n_per_m_ * l * node_height_sum;
  // The chain closes on U only to ~1e-12 m; with ~400 N at the ends that is ~1e-10 J, more
  // than the energy differences L-BFGS must resolve near the minimum. First-order correction
  // to the exact end: E(U) = E(U + r) - R . r, R = w L0 e_z - F the force holding the U end.
  const Eigen::Vector3d closure = nodes_[segments_] - u;
  const Eigen::Vector3d hold_u = -forceWorld() + w_n_per_m_ * free_length_m_ * kUp();
  energy_j_ -= hold_u.dot(closure);
  return true;
}

void CableChain::lengthDerivatives(double* first_j_per_m, double* second_n_per_m) const
{
  // Psi(F, L0) = F.d + sum_j l (|G_j| + |G_j|^2 / 2 EA), l = L0 / N,
  // G_j = -F + k_j L0 e_z with k_j = w (j + 1/2) / N. With m_j = dpsi/dG = G/|G| + G/EA and
  // P_j = d2psi/dG2 = (I - n n') / |G| + I / EA:
  //   Psi_L  = sum (|G_j| + |G_j|^2/2EA) / N + l k_j m_j,z
  //   Psi_FL = -sum m_j / N + l k_j P_j e_z,  Psi_LL = sum 2 k_j m_j,z / N + l k_j^2 P_j,zz
  //   Psi_FF = sum l P_j.
  const double n_seg = static_cast<double>(segments_);
  const double l = free_length_m_ / n_seg;
  double psi_l = 0.0;
  double psi_ll = 0.0;
  Eigen::Vector2d psi_fl = Eigen::Vector2d::Zero();
  Eigen::Matrix2d psi_ff = Eigen::Matrix2d::Zero();
  for (int j = 0; j < segments_; ++j)
  {
    const double k = w_n_per_m_ * (j + 0.5) / n_seg;
    const Eigen::Vector2d g(-force_.x(), -force_.y() + k * free_length_m_);
    const double g2 = g.squaredNorm();
    const double gn = std::sqrt(g2 + kTensionEpsilonSq);
    const Eigen::Vector2d n = g / gn;
    const Eigen::Vector2d m = n + g / ea_n_;
    Eigen::Matrix2d p = (Eigen::Matrix2d::Identity() - n * n.transpose()) / gn;
    p.diagonal().array() += 1.0 / ea_n_;
    psi_l += (gn + 0.5 * g2 / ea_n_) / n_seg + l * k * m.y();
    psi_fl -= m / n_seg + l * k * p.col(1);
    psi_ll += 2.0 * k * m.y() / n_seg + l * k * k * p(1, 1);
    psi_ff += l * p;
  }
  *first_j_per_m = w_n_per_m_ * u_height_rel_m_ - psi_l;
  *second_n_per_m = -psi_ll + psi_fl.dot(psi_ff.ldlt().solve(psi_fl));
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
  p.position = nodes_[k] + t * (nodes_[k + 1] - nodes_[k]);
  const Eigen::Vector2d g(-force_.x(), -force_.y() + w_n_per_m_ * s);
  p.tension_n = g.norm();
  if (p.tension_n > 1e-12)
  {
    p.tangent = (g.x() * plane_dir_ + g.y() * kUp()) / p.tension_n;
  }
  else
  {
    const Eigen::Vector3d seg = nodes_[k + 1] - nodes_[k];
    p.tangent = seg.norm() > 0.0 ? Eigen::Vector3d(seg.normalized()) : Eigen::Vector3d::UnitZ();
  }
  return p;
}

}  // namespace sim
}  // namespace cdpr_printer
