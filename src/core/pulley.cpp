#include "cdpr_printer/core/pulley.h"

#include "cdpr_printer/core/newton.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace core
{
CablePlane cablePlane(const Eigen::Vector3d& axis_point, const Eigen::Vector3d& b)
{
  CablePlane plane;
  const double dx = b.x() - axis_point.x();
  const double dy = b.y() - axis_point.y();
  plane.rho_m = std::hypot(dx, dy);
  if (plane.rho_m > 0.0)
  {
    plane.cos_beta = dx / plane.rho_m;
    plane.sin_beta = dy / plane.rho_m;
  }
  else
  {
    plane.cos_beta = 1.0;
    plane.sin_beta = 0.0;
  }
  plane.height_m = b.z() - axis_point.z();
  return plane;
}

double pulleyExitAngle(double fx_n, double fz_n, double l0_m, double weight_per_length)
{
  return std::atan2(fx_n, weight_per_length * l0_m - fz_n);
}

Eigen::Vector2d pulleyExitPoint(double alpha_rad, double radius_m)
{
  return Eigen::Vector2d(radius_m * (1.0 + std::cos(alpha_rad)), radius_m * std::sin(alpha_rad));
}

double pulleyWrapLength(double alpha_rad, double radius_m)
{
  return radius_m * (M_PI - alpha_rad);
}

IdealPulleyCable idealPulleyCable(const CablePlane& plane, double radius_m)
{
  IdealPulleyCable ideal;
  // From B = (rho, h), the tangent to the circle centred (r, 0) on the side where the cable
  // wraps over the top of the wheel: U = C + r (cos t, sin t), t = phi + acos(r / |B - C|).
  const Eigen::Vector2d c(radius_m, 0.0);
  const Eigen::Vector2d bc = Eigen::Vector2d(plane.rho_m, plane.height_m) - c;
  const double dist = bc.norm();
  if (!(dist > radius_m))
  {
    return ideal;
  }
  const double t = std::atan2(bc.y(), bc.x()) + std::acos(radius_m / dist);
  ideal.alpha_rad = t;
  ideal.exit_point = pulleyExitPoint(t, radius_m);
  const Eigen::Vector2d span = Eigen::Vector2d(plane.rho_m, plane.height_m) - ideal.exit_point;
  ideal.length_m = span.norm();
  ideal.direction = span / ideal.length_m;
  ideal.ok = true;
  return ideal;
}

Eigen::Vector2d pulleyCableResidual(double fx_n, double fz_n, double l0_m, const CablePlane& plane,
                                    double radius_m, const CableParameters& cable,
                                    Eigen::Matrix<double, 2, 3>* jacobian)
{
  const double w = cable.weight_per_length_n_per_m;
  CatenaryJacobian cj;
  const Eigen::Vector2d end = catenaryEnd(fx_n, fz_n, l0_m, cable, jacobian ? &cj : nullptr);
  // cos a = q / n, sin a = p / n with p = fx, q = w L0 - fz: no trigonometric call needed.
  const double p = fx_n;
  const double q = w * l0_m - fz_n;
  const double n2 = p * p + q * q;
  const double n = std::sqrt(n2);
  const double cos_a = q / n;
  const double sin_a = p / n;
  Eigen::Vector2d r(end(0) + radius_m * (1.0 + cos_a) - plane.rho_m,
                    end(1) + radius_m * sin_a - plane.height_m);
  if (jacobian)
  {
    // d alpha / d(fx, fz, L0) = (q, p, -p w) / n^2.
    const double da[3] = {q / n2, p / n2, -p * w / n2};
    for (int k = 0; k < 3; ++k)
    {
      const double dx = k < 2 ? cj.d_force(0, k) : cj.d_length(0);
      const double dz = k < 2 ? cj.d_force(1, k) : cj.d_length(1);
      (*jacobian)(0, k) = dx - radius_m * sin_a * da[k];
      (*jacobian)(1, k) = dz + radius_m * cos_a * da[k];
    }
  }
  return r;
}

namespace
{
/// One cable over its pulley: the plane of B, L0, the wheel, the cable.
struct PulleyCableProblem
{
  const CablePlane& plane;
  double l0_m;
  double radius_m;
  const CableParameters& cable;
};

/// Closure residual and its (fx, fz) Jacobian at forces f; false outside the domain fx > 0.
bool closure(const PulleyCableProblem& p, const Eigen::Vector2d& f, Eigen::Vector2d& res,
             Eigen::Matrix2d& jac)
{
  if (!(f(0) > 0.0))
  {
    return false;
  }
  Eigen::Matrix<double, 2, 3> j3;
  res = pulleyCableResidual(f(0), f(1), p.l0_m, p.plane, p.radius_m, p.cable, &j3);
  jac = j3.leftCols<2>();
  return true;
}

/// Damped Newton on the closure from the forces of *sol (the two-point solution at the
/// ideal exit point); *sol receives the forces and the iterations. True when the closure
/// holds to tol.
bool newtonOnClosure(const PulleyCableProblem& p, double tol, CatenarySolution* sol)
{
  Eigen::Vector2d x(sol->fx_n, sol->fz_n);
  auto eval = [&](const Eigen::Vector2d& f, Eigen::Vector2d& res, Eigen::Matrix2d& jac)
  { return closure(p, f, res, jac); };
  const double t = std::hypot(x(0), x(1));
  const Eigen::Vector2d col(t, t);
  const Eigen::Vector2d row(1.0, 1.0);
  const Eigen::Matrix<bool, 2, 1> positive(true, false);
  NewtonOptions options;
  options.max_iterations = 50;
  options.step_tolerance = 1e-13;
  const NewtonReport report = dampedNewton<2>(eval, x, col, row, positive, options);
  sol->iterations += report.iterations;
  sol->fx_n = x(0);
  sol->fz_n = x(1);
  Eigen::Vector2d r;
  Eigen::Matrix2d unused;
  closure(p, x, r, unused);
  return r.lpNorm<Eigen::Infinity>() <= tol;
}

/// The fallback: a 1-D problem in the exit angle. For a fixed alpha the two-point problem is
/// well posed; g(alpha) = alpha - exit angle of that solution. Near-straight cables (L0
/// within ~0.5 mm of the straight length, tens of newtons) can have two roots and a fold
/// that stalls Newton; bracket the root nearest the ideal angle and bisect. Sets the
/// forces, status and message of *sol.
void bisectExitAngle(const PulleyCableProblem& p, double ideal_alpha_rad, double tol,
                     CatenarySolution* sol)
{
  auto g = [&](double alpha, CatenarySolution* out)
  {
    const Eigen::Vector2d u = pulleyExitPoint(alpha, p.radius_m);
    *out = solveCatenaryTwoPoint(p.plane.rho_m - u.x(), p.plane.height_m - u.y(), p.l0_m, p.cable);
    return out->ok() ? alpha - pulleyExitAngle(out->fx_n, out->fz_n, p.l0_m,
                                               p.cable.weight_per_length_n_per_m)
                     : std::numeric_limits<double>::quiet_NaN();
  };
  CatenarySolution at;
  const double g0 = g(ideal_alpha_rad, &at);
  double lo = ideal_alpha_rad, hi = ideal_alpha_rad, g_lo = g0, g_hi = g0;
  bool bracketed = false;
  for (int k = 1; k <= 60 && !bracketed && std::isfinite(g0); ++k)
  {
    for (int sign : {-1, 1})
    {
      const double a = ideal_alpha_rad + sign * 0.01 * k;
      const double ga = g(a, &at);
      const double a_prev = ideal_alpha_rad + sign * 0.01 * (k - 1);
      const double g_prev = k == 1 ? g0 : g(a_prev, &at);
      if (std::isfinite(ga) && std::isfinite(g_prev) && (ga <= 0.0) != (g_prev <= 0.0))
      {
        lo = std::min(a, a_prev);
        hi = std::max(a, a_prev);
        g_lo = sign < 0 ? ga : g_prev;
        g_hi = sign < 0 ? g_prev : ga;
        bracketed = true;
        break;
      }
    }
  }
  if (!bracketed)
  {
    sol->status = CatenaryStatus::kNoConvergence;
    sol->message = "pulley cable closure did not converge";
    return;
  }
  for (int it = 0; it < 80 && hi - lo > 1e-15; ++it)
  {
    const double mid = 0.5 * (lo + hi);
    const double gm = g(mid, &at);
    if (!std::isfinite(gm))
    {
      break;
    }
    if ((gm <= 0.0) == (g_lo <= 0.0))
    {
      lo = mid;
      g_lo = gm;
    }
    else
    {
      hi = mid;
      g_hi = gm;
    }
  }
  (void)g_hi;
  g(0.5 * (lo + hi), &at);
  const Eigen::Vector2d x(at.fx_n, at.fz_n);
  Eigen::Vector2d r;
  Eigen::Matrix2d unused;
  closure(p, x, r, unused);
  sol->fx_n = x(0);
  sol->fz_n = x(1);
  if (at.ok() && r.lpNorm<Eigen::Infinity>() <= tol)
  {
    sol->status = CatenaryStatus::kOk;
    sol->message = "ok";
  }
  else
  {
    sol->status = CatenaryStatus::kNoConvergence;
    sol->message = "pulley cable closure did not converge";
  }
}
}  // namespace

CatenarySolution solvePulleyCable(const CablePlane& plane, double l0_m, double radius_m,
                                  const CableParameters& cable)
{
  CatenarySolution sol;
  if (!std::isfinite(plane.rho_m) || !std::isfinite(plane.height_m) || !std::isfinite(l0_m))
  {
    sol.message = "non-finite input";
    return sol;
  }
  if (l0_m <= 0.0)
  {
    sol.message = "unstrained length L0 must be > 0";
    return sol;
  }
  const IdealPulleyCable ideal = idealPulleyCable(plane, radius_m);
  if (!ideal.ok || ideal.exit_point.x() >= plane.rho_m)
  {
    sol.message = "B is too close to the pulley";
    return sol;
  }
  // Two-point problem on the ideal exit point, then Newton on the closure with the exit
  // point moving (it moves by at most r times the change of alpha).
  sol = solveCatenaryTwoPoint(plane.rho_m - ideal.exit_point.x(),
                              plane.height_m - ideal.exit_point.y(), l0_m, cable);
  if (!sol.ok())
  {
    return sol;
  }
  const PulleyCableProblem problem{plane, l0_m, radius_m, cable};
  const double tol = 1e-10 * std::max(1.0, ideal.length_m);
  if (newtonOnClosure(problem, tol, &sol))
  {
    sol.status = CatenaryStatus::kOk;
    sol.message = "ok";
    return sol;
  }
  bisectExitAngle(problem, ideal.alpha_rad, tol, &sol);
  return sol;
}

}  // namespace core
}  // namespace cdpr_printer
