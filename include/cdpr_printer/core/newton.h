// Damped Newton for small fixed-size systems (IK of a triplet, FK), allocation-free.
//
// Works on the scaled system y = x / col_scale, G = row_scale .* F so that norms compare
// metres with newtons meaningfully. Damping uses Deuflhard's natural monotonicity test
// (the simplified correction J_k^-1 G(x_trial) must shrink), which is affine invariant and
// does not stall in the narrow valleys of stiff cables the way |F| backtracking does.
// Entries flagged in `positive` (horizontal forces) are kept > 0 with a fraction-to-the-
// boundary rule.
#ifndef CDPR_PRINTER_CORE_NEWTON_H
#define CDPR_PRINTER_CORE_NEWTON_H

#include <Eigen/Core>
#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace core
{
struct NewtonReport
{
  bool converged = false;
  /// Some step was shortened (line search or positivity).
  bool damped = false;
  int iterations = 0;
  /// Last scaled step taken (infinity norm).
  double last_step = 0.0;
  /// Scaled residual (infinity norm) at the returned point.
  double residual = 0.0;
};

struct NewtonOptions
{
  int max_iterations = 40;
  /// Converged after taking a scaled step at most this long.
  double step_tolerance = 1e-10;
  /// Also converged once a full step is at most `quadratic_step` and shows quadratic
  /// contraction (step <= quadratic_ratio * previous step): the next one would be ~step^2.
  double quadratic_step = 1e-7;
  double quadratic_ratio = 1e-3;
  /// Only full steps when false (plain Newton: fails instead of damping).
  bool allow_damping = true;
};

/// `eval(x, r, J)` fills the residual r and Jacobian J at x and returns false when x is
/// outside the domain. x is updated in place.
template <int N, class Eval>
NewtonReport dampedNewton(Eval&& eval, Eigen::Matrix<double, N, 1>& x,
                          const Eigen::Matrix<double, N, 1>& col_scale,
                          const Eigen::Matrix<double, N, 1>& row_scale,
                          const Eigen::Matrix<bool, N, 1>& positive, const NewtonOptions& options)
{
  using Vec = Eigen::Matrix<double, N, 1>;
  using Mat = Eigen::Matrix<double, N, N>;
  NewtonReport report;
  Vec r, r_trial, x_trial;
  Mat j, j_trial;
  if (!eval(x, r, j) || !r.allFinite() || !j.allFinite())
  {
    return report;
  }
  double previous_step = HUGE_VAL;
  for (int it = 1; it <= options.max_iterations; ++it)
  {
    report.iterations = it;
    const Mat js = row_scale.asDiagonal() * j * col_scale.asDiagonal();
    const Eigen::PartialPivLU<Mat> lu(js);
    const Vec dy = -lu.solve(row_scale.cwiseProduct(r));
    if (!dy.allFinite())
    {
      break;
    }
    const Vec dx = col_scale.cwiseProduct(dy);
    const double step_norm = dy.template lpNorm<Eigen::Infinity>();
    double lambda = 1.0;
    for (int k = 0; k < N; ++k)
    {
      if (positive(k) && dx(k) < 0.0)
      {
        lambda = std::min(lambda, 0.9 * x(k) / -dx(k));
      }
    }
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls)
    {
      x_trial = x + lambda * dx;
      if (eval(x_trial, r_trial, j_trial) && r_trial.allFinite() && j_trial.allFinite())
      {
        if (step_norm < 1e-9 || !options.allow_damping)
        {
          accepted = true;  // at the rounding floor the test is meaningless
          break;
        }
        const double simplified =
            lu.solve(row_scale.cwiseProduct(r_trial)).template lpNorm<Eigen::Infinity>();
        if (simplified <= (1.0 - 0.25 * lambda) * step_norm)
        {
          accepted = true;
          break;
        }
      }
      if (!options.allow_damping)
      {
        break;
      }
      lambda *= 0.5;
    }
    if (!accepted)
    {
      break;
    }
    if (lambda < 1.0)
    {
      report.damped = true;
    }
    x = x_trial;
    r = r_trial;
    j = j_trial;
    report.last_step = lambda * step_norm;
    if (report.last_step <= options.step_tolerance ||
        (lambda == 1.0 && step_norm <= options.quadratic_step &&
         step_norm <= options.quadratic_ratio * previous_step))
    {
      report.converged = true;
      break;
    }
    previous_step = lambda == 1.0 ? step_norm : HUGE_VAL;
  }
  report.residual = row_scale.cwiseProduct(r).template lpNorm<Eigen::Infinity>();
  return report;
}

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_NEWTON_H
