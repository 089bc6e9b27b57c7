#include "cdpr_printer/core/catenary.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace core
{
namespace
{
/// asinh(d) / d, exact at d = 0.
double asinhOverX(double d)
{
  if (std::abs(d) < 1e-3)
  {
    const double d2 = d * d;
    // Alternating series; next term 35 d^8 / 1152 < 3e-26.
    return 1.0 - d2 * (1.0 / 6.0 - d2 * (3.0 / 40.0 - d2 * (5.0 / 112.0)));
  }
  return std::asinh(d) / d;
}

/// The sag terms of a sub-span of unstrained length s, without the 1/w cancellation.
/// a = V(end)/fx, b = V(start)/fx, a - b = w s / fx. Returns
///   g with asinh(a) - asinh(b) = asinh(d), d = (w s / fx) g,
/// using asinh(a) - asinh(b) = asinh(a sqrt(1+b^2) - b sqrt(1+a^2)).
struct SagTerms
{
  double ca, cb;  // sqrt(1 + a^2), sqrt(1 + b^2)
  double g;       // d / (a - b)
  double d;
};

SagTerms sagTerms(double a, double b, double ws_over_fx)
{
  SagTerms t;
  t.ca = std::sqrt(1.0 + a * a);
  t.cb = std::sqrt(1.0 + b * b);
  if (a * b > 0.0)
  {
    // Same sign: a cb - b ca = (a^2 - b^2) / (a cb + b ca) has no cancellation.
    t.g = (a + b) / (a * t.cb + b * t.ca);
    t.d = ws_over_fx * t.g;
  }
  else
  {
    // Opposite signs (or zero): a cb and -b ca add up, no cancellation.
    t.d = a * t.cb - b * t.ca;
    const double diff = a - b;
    t.g = diff != 0.0 ? t.d / diff : 1.0 / t.ca;
  }
  return t;
}

Eigen::Vector2d spanPoint(double fx, double v_end, double v_start, double s,
                          const CableParameters& cable, SagTerms* terms_out)
{
  const double w = cable.weight_per_length_n_per_m;
  const double ea = cable.axial_stiffness_n;
  const double a = v_end / fx;
  const double b = v_start / fx;
  const SagTerms t = sagTerms(a, b, w * s / fx);
  if (terms_out)
  {
    *terms_out = t;
  }
  const double x = fx * s / ea + s * t.g * asinhOverX(t.d);
  // (T(s) - T(0)) / w = s (V(s) + V(0)) / (T(s) + T(0)).
  const double z = (v_start * s + 0.5 * w * s * s) / ea + s * (a + b) / (t.ca + t.cb);
  return Eigen::Vector2d(x, z);
}

bool finite(double v)
{
  return std::isfinite(v);
}

}  // namespace

Eigen::Vector2d catenaryPoint(double fx_n, double fz_n, double l0_m, double s_m,
                              const CableParameters& cable)
{
  const double w = cable.weight_per_length_n_per_m;
  const double v_start = fz_n - w * l0_m;
  const double v_s = fz_n - w * (l0_m - s_m);
  return spanPoint(fx_n, v_s, v_start, s_m, cable, nullptr);
}

Eigen::Vector2d catenaryEnd(double fx_n, double fz_n, double l0_m, const CableParameters& cable,
                            CatenaryJacobian* jacobian)
{
  const double w = cable.weight_per_length_n_per_m;
  const double ea = cable.axial_stiffness_n;
  const double vb = fz_n - w * l0_m;
  SagTerms t;
  const Eigen::Vector2d end = spanPoint(fx_n, fz_n, vb, l0_m, cable, &t);
  if (jacobian)
  {
    const double a = fz_n / fx_n;
    const double b = vb / fx_n;
    const double k = l0_m / fx_n;
    const double inv_cacb = 1.0 / (t.ca * t.cb);
    const double dxdfx = l0_m / ea + k * t.g * (asinhOverX(t.d) - inv_cacb);
    const double dxdfz = -k * (a + b) / ((t.ca + t.cb) * t.ca * t.cb);
    const double dzdfz = l0_m / ea + k * t.g * inv_cacb;
    jacobian->d_force << dxdfx, dxdfz, dxdfz, dzdfz;
    jacobian->d_length << fx_n / ea + 1.0 / t.cb, vb / ea + b / t.cb;
  }
  return end;
}

double catenaryTangentAngle(double fx_n, double fz_n, double l0_m, double s_m,
                            const CableParameters& cable)
{
  return std::atan2(fz_n - cable.weight_per_length_n_per_m * (l0_m - s_m), fx_n);
}

Eigen::Vector2d catenaryInitialGuess(double span_x_m, double span_z_m, double l0_m,
                                     const CableParameters& cable)
{
  const double w = cable.weight_per_length_n_per_m;
  const double ea = cable.axial_stiffness_n;
  const double x = span_x_m;
  const double z = span_z_m;
  const double chord = std::hypot(x, z);
  if (l0_m > chord && w > 0.0)
  {
    // Clearly slack: inextensible catenary, sinh(lambda)/lambda = sqrt(L0^2 - Z^2)/X.
    // lambda0 = sqrt(6(k-1)) is right of the root (sinh l / l >= 1 + l^2/6) and the function
    // is convex there, so Newton decreases monotonically to the root.
    const double k = std::sqrt(l0_m * l0_m - z * z) / x;
    double lambda = std::sqrt(6.0 * (k - 1.0));
    for (int i = 0; i < 60; ++i)
    {
      const double f = std::sinh(lambda) - k * lambda;
      const double step = f / (std::cosh(lambda) - k);
      lambda -= step;
      if (std::abs(step) < 1e-12 * lambda)
      {
        break;
      }
    }
    const double fx = w * x / (2.0 * lambda);
    // For the inextensible catenary: asinh(fz/fx) = atanh(Z/L0) + lambda.
    const double fz = fx * std::sinh(std::atanh(z / l0_m) + lambda);
    // Valid while the elastic stretch is small against the excess length L0 - chord.
    if (std::hypot(fx, fz) * l0_m / ea < 0.1 * (l0_m - chord))
    {
      return Eigen::Vector2d(fx, fz);
    }
  }
  // Near-taut or stretched: tension T of the parabolic elastic cable,
  //   (L0 - c) + L0 T / EA = w^2 X^2 c / (24 T^2)   (stretch + sag excess = needed length)
  // (sag excess of a chord c under the transverse load w X / c), increasing in T: bisection
  // on log T.
  const double k_sag = w * w * x * x * chord / 24.0;
  auto f = [&](double t) { return (l0_m - chord) + l0_m * t / ea - k_sag / (t * t); };
  double lo = std::log(1e-6);
  double hi = std::log(1e8);
  for (int i = 0; i < 50; ++i)
  {
    const double mid = 0.5 * (lo + hi);
    if (f(std::exp(mid)) > 0.0)
    {
      hi = mid;
    }
    else
    {
      lo = mid;
    }
  }
  const double tension = std::exp(0.5 * (lo + hi));
  const double fx = tension * x / chord;
  // Mid-span slope equals the chord slope: V(L0/2) = fz - w L0/2 = fx Z/X.
  const double fz = fx * z / x + 0.5 * w * l0_m;
  return Eigen::Vector2d(fx, fz);
}

namespace
{
CatenarySolution newtonTwoPoint(double span_x, double span_z, double l0,
                                const CableParameters& cable, double fx, double fz)
{
  CatenarySolution sol;
  const double chord = std::hypot(span_x, span_z);
  const Eigen::Vector2d target(span_x, span_z);
  const double tol = 1e-13 * std::max(chord, 1.0);
  CatenaryJacobian jac;
  Eigen::Vector2d r = catenaryEnd(fx, fz, l0, cable, &jac) - target;
  double norm = r.lpNorm<Eigen::Infinity>();
  for (int it = 1; it <= 100; ++it)
  {
    sol.iterations = it;
    // Newton in (log fx, fz): fx stays positive and its scale can change by decades.
    Eigen::Matrix2d j;
    j.col(0) = jac.d_force.col(0) * fx;
    j.col(1) = jac.d_force.col(1);
    const Eigen::PartialPivLU<Eigen::Matrix2d> lu(j);
    const Eigen::Vector2d step = -lu.solve(r);
    if (!finite(step(0)) || !finite(step(1)))
    {
      break;
    }
    // Steps are measured as (d log fx, d fz / |F|): both dimensionless.
    const double force_scale = std::hypot(fx, fz);
    const double step_norm = std::max(std::abs(step(0)), std::abs(step(1)) / force_scale);
    // At most a factor e^3 on fx per iteration (whole step scaled: same direction).
    const double scale = std::abs(step(0)) > 3.0 ? 3.0 / std::abs(step(0)) : 1.0;
    const double du = step(0) * scale;
    const double dfz = step(1) * scale;
    // Damping by the natural monotonicity test (Deuflhard): the simplified Newton
    // correction J_k^-1 r(x_trial) must shrink. Unlike |r|, it is affine invariant, so the
    // narrow valley between the stiff (stretch) and soft (sag) directions does not stall it.
    double lambda = 1.0;
    double fx_new = fx, fz_new = fz, norm_new = norm;
    Eigen::Vector2d r_new;
    bool accepted = false;
    for (int ls = 0; ls < 40; ++ls)
    {
      fx_new = fx * std::exp(lambda * du);
      fz_new = fz + lambda * dfz;
      r_new = catenaryEnd(fx_new, fz_new, l0, cable, &jac) - target;
      norm_new = r_new.lpNorm<Eigen::Infinity>();
      if (finite(norm_new))
      {
        const Eigen::Vector2d simplified = lu.solve(r_new);
        const double simplified_norm =
            std::max(std::abs(simplified(0)), std::abs(simplified(1)) / force_scale);
        if (norm_new <= tol || simplified_norm <= (1.0 - 0.25 * lambda) * step_norm)
        {
          accepted = true;
          break;
        }
      }
      lambda *= 0.5;
    }
    if (!accepted)
    {
      break;  // no progress possible: at the rounding floor (checked below) or stuck
    }
    fx = fx_new;
    fz = fz_new;
    r = r_new;
    norm = norm_new;
    if (norm <= tol || lambda * step_norm < 1e-15)
    {
      break;
    }
  }
  sol.fx_n = fx;
  sol.fz_n = fz;
  if (finite(norm) && norm <= 1e-10 * std::max(chord, 1.0))
  {
    sol.status = CatenaryStatus::kOk;
    sol.message = "ok";
  }
  else
  {
    sol.status = CatenaryStatus::kNoConvergence;
    sol.message = "catenary two-point problem did not converge";
  }
  return sol;
}

const char* checkInputs(double span_x, double span_z, double l0, const CableParameters& cable)
{
  if (!finite(span_x) || !finite(span_z) || !finite(l0) || !finite(cable.axial_stiffness_n) ||
      !finite(cable.weight_per_length_n_per_m))
  {
    return "non-finite input";
  }
  if (span_x <= 0.0)
  {
    return "horizontal span must be > 0";
  }
  if (l0 <= 0.0)
  {
    return "unstrained length L0 must be > 0";
  }
  if (cable.axial_stiffness_n <= 0.0 || cable.weight_per_length_n_per_m < 0.0)
  {
    return "EA must be > 0 and w >= 0";
  }
  if (cable.weight_per_length_n_per_m == 0.0 && l0 >= std::hypot(span_x, span_z))
  {
    return "weightless cable longer than the chord has no taut equilibrium";
  }
  return nullptr;
}
}  // namespace

CatenarySolution solveCatenaryTwoPoint(double span_x_m, double span_z_m, double l0_m,
                                       const CableParameters& cable)
{
  if (const char* err = checkInputs(span_x_m, span_z_m, l0_m, cable))
  {
    CatenarySolution sol;
    sol.message = err;
    return sol;
  }
  const Eigen::Vector2d guess = catenaryInitialGuess(span_x_m, span_z_m, l0_m, cable);
  return newtonTwoPoint(span_x_m, span_z_m, l0_m, cable, guess(0), guess(1));
}

}  // namespace core
}  // namespace cdpr_printer
