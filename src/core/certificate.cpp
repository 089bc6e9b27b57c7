// Kantorovich certificate of an FK solution; see certificate.h for what is rigorous.
// This file is compiled with -frounding-math (cmake/core.cmake): the interval code runs with
// the FPU rounding upward and relies on the compiler not folding -(-a * b) into a * b.
#include "cdpr_printer/core/certificate.h"

#include "cdpr_printer/core/fk.h"

#include <Eigen/LU>
#include <boost/numeric/interval.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace core
{
namespace
{
namespace bi = boost::numeric::interval_lib;
// Rounding mode switched once per certificate (the `rounding` object below), not per op.
using ProtectedInterval =
    boost::numeric::interval<double, bi::policies<bi::save_state<bi::rounded_transc_opp<double>>,
                                                  bi::checking_base<double>>>;
using I = bi::unprotect<ProtectedInterval>::type;

double lo(const I& x)
{
  return x.lower();
}
double hi(const I& x)
{
  return x.upper();
}
/// Upper bound of |x|.
double mag(const I& x)
{
  return std::max(-x.lower(), x.upper());
}
bool positive(const I& x)
{
  return x.lower() > 0.0;
}
bool negative(const I& x)
{
  return x.upper() < 0.0;
}

/// Moves v by n ulps (exact in any rounding mode).
double ulpsDown(double v, int n)
{
  for (int k = 0; k < n; ++k)
  {
    v = std::nextafter(v, -std::numeric_limits<double>::infinity());
  }
  return v;
}
double ulpsUp(double v, int n)
{
  for (int k = 0; k < n; ++k)
  {
    v = std::nextafter(v, std::numeric_limits<double>::infinity());
  }
  return v;
}

/// asinh over an interval: monotone; libm's value (<= 3 ulp in directed rounding modes per
/// glibc's libm-test-ulps) widened by 8 ulp each side.
I asinhEnclosure(const I& x)
{
  return I(ulpsDown(std::asinh(lo(x)), 8), ulpsUp(std::asinh(hi(x)), 8));
}

/// asinh(d) / d over an interval d.
I asinhOverX(const I& d)
{
  if (mag(d) <= 1e-3)
  {
    // Alternating series with decreasing terms: the truncation error is below the next
    // term, 35 d^8 / 1152 <= 3.1e-26, added as an interval.
    const I d2 = square(d);
    const I series = I(1.0) - d2 * (I(1.0) / 6.0 - d2 * (I(3.0) / 40.0 - d2 * (I(5.0) / 112.0)));
    return series + I(-3.1e-26, 3.1e-26);
  }
  return asinhEnclosure(d) / d;
}

/// Cable closure residual over intervals, same formulas as catenary.cpp / pulley.cpp.
void cableResidualInterval(const I& fx, const I& fz, double l0, const I& rho, const I& height,
                           const KinematicsModel& model, I* r0, I* r1)
{
  const double w = model.cable.weight_per_length_n_per_m;
  const double ea = model.cable.axial_stiffness_n;
  const double rad = model.pulley_radius_m;
  const I wl0 = I(w) * l0;
  const I vb = fz - wl0;
  const I a = fz / fx;
  const I b = vb / fx;
  const I ca = sqrt(I(1.0) + square(a));
  const I cb = sqrt(I(1.0) + square(b));
  I x_sag;
  if ((positive(a) && positive(b)) || (negative(a) && negative(b)))
  {
    const I g = (a + b) / (a * cb + b * ca);
    const I d = (wl0 / fx) * g;
    x_sag = I(l0) * g * asinhOverX(d);
  }
  else
  {
    x_sag = (fx / w) * asinhEnclosure(a * cb - b * ca);
  }
  const I x_cat = fx * l0 / ea + x_sag;
  const I z_cat = (vb * l0 + I(0.5) * w * l0 * l0) / ea + I(l0) * (a + b) / (ca + cb);
  const I q = wl0 - fz;
  const I n = sqrt(square(fx) + square(q));
  *r0 = x_cat + I(rad) + I(rad) * q / n - rho;
  *r1 = z_cat + I(rad) * fx / n - height;
}

struct CablePlaneInterval
{
  I dx, dy, rho, height;
};

CablePlaneInterval planeInterval(const Eigen::Vector3d& a, const I& bx, const I& by, const I& bz)
{
  CablePlaneInterval p;
  p.dx = bx - a.x();
  p.dy = by - a.y();
  p.rho = sqrt(square(p.dx) + square(p.dy));
  p.height = bz - a.z();
  return p;
}

/// sum_jk |d2 F / dy_j dy_k| of the two closure rows of a cable w.r.t. its own (fx, fz)
/// (each scaled by t), over the box. Closed forms (see the derivation in the report):
/// with p = fx, q = w L0 - fz, n = |(p, q)|, Ta = |(fx, fz)|, Tb = |(fx, fz - w L0)|:
///   x_HH = (Vb^3/Tb^3 - V^3/Ta^3) / (w H),  x_HV = (V^2/Ta^3 - Vb^2/Tb^3) / w,
///   x_VV = H (Vb/Tb^3 - V/Ta^3) / w,        z_HH = x_HV, z_HV = x_VV,
///   z_VV = H^2 (1/Ta^3 - 1/Tb^3) / w,
///   cos a = q/n: f_HH = q(2p^2-q^2)/n^5, f_HV = -p(2q^2-p^2)/n^5, f_VV = -3p^2 q/n^5,
///   sin a = p/n: g_HH = -3q^2 p/n^5,     g_HV = -q(2p^2-q^2)/n^5, g_VV = p(2q^2-p^2)/n^5.
void cableForceHessianSums(const I& h, const I& v, double l0, double th, double tv,
                           const KinematicsModel& model, I* row_x, I* row_z)
{
  const double w = model.cable.weight_per_length_n_per_m;
  const double rad = model.pulley_radius_m;
  const I vb = v - I(w) * l0;
  const I ta2 = square(h) + square(v);
  const I tb2 = square(h) + square(vb);
  const I ta3 = ta2 * sqrt(ta2);
  const I tb3 = tb2 * sqrt(tb2);
  const I x_hh = (vb * square(vb) / tb3 - v * square(v) / ta3) / (I(w) * h);
  const I x_hv = (square(v) / ta3 - square(vb) / tb3) / w;
  const I x_vv = h * (vb / tb3 - v / ta3) / w;
  const I z_vv = square(h) * (I(1.0) / ta3 - I(1.0) / tb3) / w;
  const I p = h;
  const I q = I(w) * l0 - v;
  const I p2 = square(p), q2 = square(q);
  const I n2 = p2 + q2;
  const I n5 = square(n2) * sqrt(n2);
  const I f_hh = q * (I(2.0) * p2 - q2) / n5;
  const I f_hv = -p * (I(2.0) * q2 - p2) / n5;
  const I f_vv = I(-3.0) * p2 * q / n5;
  const I g_hh = I(-3.0) * q2 * p / n5;
  const I g_hv = -q * (I(2.0) * p2 - q2) / n5;
  const I g_vv = p * (I(2.0) * q2 - p2) / n5;
  // Scaled: d2/dyH2 = th^2 d2/dH2, d2/dyH dyV = th tv d2/dHdV, d2/dyV2 = tv^2 d2/dV2.
  const I thh = I(th) * th, thv = I(th) * tv, tvv = I(tv) * tv;
  // Row x: X = x_cat + r cos a; row z: Z = z_cat + r sin a.
  *row_x = thh * mag(x_hh + I(rad) * f_hh) + I(2.0) * thv * mag(x_hv + I(rad) * f_hv) +
           tvv * mag(x_vv + I(rad) * f_vv);
  *row_z = thh * mag(x_hv + I(rad) * g_hh) + I(2.0) * thv * mag(x_vv + I(rad) * g_hv) +
           tvv * mag(z_vv + I(rad) * g_vv);
}

/// K over the box |y - y0| <= radius (scaled units); +inf when the box leaves the domain.
/// Must run with the rounding mode set upward (inside a `rounding` scope).
double lipschitzInScope(const KinematicsModel& model, const CableArray& l0_m, const FkVector& x0,
                        const FkScaling& scaling, double radius)
{
  const I unit(-radius, radius);
  const I bx(x0(0)), by(x0(1)), bz(x0(2));
  const I box_bx = bx + unit, box_by = by + unit;
  I k_rows(0.0);
  I eq_x_sum(0.0), eq_y_sum(0.0);
  I cxx(0.0), cxy(0.0), cyy(0.0), sxx(0.0), sxy(0.0), syy(0.0);
  const double inv_f = scaling.row(8);
  for (int i = 0; i < kNumCables; ++i)
  {
    const double t = scaling.col(3 + 2 * i);   // fx scale
    const double tv = scaling.col(4 + 2 * i);  // fz scale
    const I h = I(x0(3 + 2 * i)) + unit * t;
    const I v = I(x0(4 + 2 * i)) + unit * tv;
    const CablePlaneInterval p = planeInterval(model.axis_points[i], box_bx, box_by, bz);
    if (!positive(h) || !positive(p.rho))
    {
      return std::numeric_limits<double>::infinity();
    }
    I row_x, row_z;
    cableForceHessianSums(h, v, l0_m[i], t, tv, model, &row_x, &row_z);
    // rho's Hessian (I - u u^T) / rho = [dy^2, -dx dy; -dx dy, dx^2] / rho^3.
    const I rho3 = square(p.rho) * p.rho;
    row_x += (square(p.dy) + I(2.0) * abs(p.dx * p.dy) + square(p.dx)) / rho3;
    k_rows = I(std::max(hi(k_rows), std::max(hi(row_x), hi(row_z))));
    // Equilibrium rows: mixed (fx_i, B) terms and fx_i * Hessian of cos b / sin b:
    // c = dx/rho: c_xx = -3 dx dy^2/rho^5, c_xy = dy(2dx^2 - dy^2)/rho^5,
    // c_yy = dx(2dy^2 - dx^2)/rho^5; s = dy/rho symmetric.
    const I rho5 = rho3 * square(p.rho);
    const I dx2 = square(p.dx), dy2 = square(p.dy);
    const I c_x = dy2 / rho3, c_y = -(p.dx * p.dy) / rho3;
    const I s_x = c_y, s_y = dx2 / rho3;
    eq_x_sum += I(2.0 * t) * (abs(c_x) + abs(c_y));
    eq_y_sum += I(2.0 * t) * (abs(s_x) + abs(s_y));
    cxx += h * (I(-3.0) * p.dx * dy2 / rho5);
    cxy += h * (p.dy * (I(2.0) * dx2 - dy2) / rho5);
    cyy += h * (p.dx * (I(2.0) * dy2 - dx2) / rho5);
    sxx += h * (p.dy * (I(2.0) * dx2 - dy2) / rho5);
    sxy += h * (p.dx * (I(2.0) * dy2 - dx2) / rho5);
    syy += h * (I(-3.0) * p.dy * dx2 / rho5);
  }
  const I eq_x = (eq_x_sum + I(mag(cxx)) + I(2.0) * mag(cxy) + I(mag(cyy))) * inv_f;
  const I eq_y = (eq_y_sum + I(mag(sxx)) + I(2.0) * mag(sxy) + I(mag(syy))) * inv_f;
  // Row sum_z is linear: no second derivative.
  return std::max(hi(k_rows), std::max(hi(eq_x), hi(eq_y)));
}

KantorovichCertificate refuse(KantorovichCertificate c, const char* why)
{
  c.certified = false;
  c.message = why;
  return c;
}

// 1 % for the rounding of J's entries themselves (not enclosed) and of the few lines that
// bound beta0 and eta.
constexpr double kSafety = 1.01;

/// Why the certificate cannot even be tried on these inputs; nullptr when it can.
const char* invalidInput(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                         const FkVector& x0)
{
  if (!x0.allFinite() || !(mass_kg > 0.0) || !std::isfinite(mass_kg) ||
      !(model.cable.weight_per_length_n_per_m > 0.0))
  {
    return "invalid state for the certificate";
  }
  for (double l : l0_m)
  {
    if (!(l > 0.0) || !std::isfinite(l))
    {
      return "invalid L0 for the certificate";
    }
  }
  return nullptr;
}

/// R, the computed inverse of the scaled Jacobian Js; delta >= |I - R Js|; beta0 >= |Js^-1|.
struct InverseBound
{
  FkMatrix r_inv;
  double delta = 0.0;
  double beta0 = 0.0;
};

/// beta0 in round-to-nearest double arithmetic, before the rounding mode changes. Returns
/// why it cannot be bounded, or nullptr.
const char* inverseBound(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                         const FkVector& x0, const FkScaling& scaling, InverseBound* out)
{
  FkMatrix j;
  if (!fkResidual(model, l0_m, mass_kg, x0, nullptr, &j))
  {
    return "state outside the domain (fx <= 0 or B on an axis)";
  }
  const FkMatrix js = scaling.row.asDiagonal() * j * scaling.col.asDiagonal();
  const FkMatrix r_inv = js.partialPivLu().inverse();
  if (!r_inv.allFinite())
  {
    return "singular Jacobian";
  }
  // delta >= |I - R Js|: computed residual plus the a priori bound gamma_n |R| |Js| of the
  // rounding of the product (n = 11 terms, u = 2^-53), then a margin for the final sums.
  const double u = std::numeric_limits<double>::epsilon() / 2.0;
  const double gamma = (kFkSize + 2) * u / (1.0 - (kFkSize + 2) * u);
  const FkMatrix e = FkMatrix::Identity() - r_inv * js;
  const FkMatrix rj_abs = r_inv.cwiseAbs() * js.cwiseAbs();
  double delta = 0.0;
  for (int i = 0; i < kFkSize; ++i)
  {
    delta = std::max(delta, e.row(i).cwiseAbs().sum() + gamma * rj_abs.row(i).sum());
  }
  delta *= 1.0 + 1e-12;
  if (!(delta < 0.5))
  {
    return "Jacobian too ill-conditioned to bound its inverse";
  }
  double r_norm = 0.0;
  for (int i = 0; i < kFkSize; ++i)
  {
    r_norm = std::max(r_norm, r_inv.row(i).cwiseAbs().sum());
  }
  out->r_inv = r_inv;
  out->delta = delta;
  out->beta0 = kSafety * r_norm / (1.0 - delta);
  return nullptr;
}

/// Upper bounds of the interval part: eta, K, h = beta0 K eta and the radius t* of the box
/// (0 unless h <= 1/2); domain_ok is false when the box of radius 2 eta leaves the domain.
struct IntervalBounds
{
  double eta = 0.0, k = 0.0, h = 0.0, t = 0.0;
  bool domain_ok = true;
};

/// eta and K in interval arithmetic (rounding upward until `rounding` is destroyed).
IntervalBounds intervalBounds(const KinematicsModel& model, const CableArray& l0_m,
                              double mass_kg, const FkVector& x0, const FkScaling& scaling,
                              const InverseBound& inverse)
{
  IntervalBounds out;
  ProtectedInterval::traits_type::rounding rounding;
  const I bx(x0(0)), by(x0(1)), bz(x0(2));
  I g[kFkSize];
  I ex(0.0), ey(0.0), ez = I(mass_kg) * model.gravity_m_per_s2;
  for (int i = 0; i < kNumCables; ++i)
  {
    const CablePlaneInterval p = planeInterval(model.axis_points[i], bx, by, bz);
    const I fx(x0(3 + 2 * i)), fz(x0(4 + 2 * i));
    cableResidualInterval(fx, fz, l0_m[i], p.rho, p.height, model, &g[2 * i], &g[2 * i + 1]);
    ex += fx * p.dx / p.rho;
    ey += fx * p.dy / p.rho;
    ez += fz;
  }
  g[8] = ex * scaling.row(8);
  g[9] = ey * scaling.row(9);
  g[10] = ez * scaling.row(10);
  // eta >= |J^-1 G| <= |R G| / (1 - delta).
  I rg_max(0.0);
  for (int i = 0; i < kFkSize; ++i)
  {
    I acc(0.0);
    for (int k = 0; k < kFkSize; ++k)
    {
      acc += inverse.r_inv(i, k) * g[k];
    }
    rg_max = I(std::max(hi(rg_max), mag(acc)));
  }
  const I eta = I(kSafety) * rg_max / (I(1.0) - inverse.delta);
  out.eta = hi(eta);

  const double k_bound = lipschitzInScope(model, l0_m, x0, scaling, 2.0 * out.eta);
  out.domain_ok = std::isfinite(k_bound);
  if (out.domain_ok)
  {
    const I k(k_bound);
    out.k = k_bound;
    const I h = I(inverse.beta0) * k * eta;
    out.h = hi(h);
    if (out.h <= 0.5)
    {
      // t* = (1 - sqrt(1 - 2h)) / (beta0 K) = 2 eta / (1 + sqrt(1 - 2h)), stable for K -> 0.
      const I one_minus = I(1.0) - I(2.0) * I(out.h);
      const I root = sqrt(I(std::max(0.0, lo(one_minus)), std::max(0.0, hi(one_minus))));
      out.t = hi(I(2.0) * eta / (I(1.0) + root));
    }
  }
  return out;
}
}  // namespace

double fkLipschitzBound(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                        const RobotState& state, double radius_scaled)
{
  const FkScaling scaling = fkScaling(mass_kg, model.gravity_m_per_s2, state);
  const FkVector x0 = packFkState(state);
  ProtectedInterval::traits_type::rounding rounding;
  return lipschitzInScope(model, l0_m, x0, scaling, radius_scaled);
}

KantorovichCertificate certifyFk(const KinematicsModel& model, const CableArray& l0_m,
                                 double mass_kg, const RobotState& state)
{
  KantorovichCertificate cert;
  const FkVector x0 = packFkState(state);
  if (const char* why = invalidInput(model, l0_m, mass_kg, x0))
  {
    return refuse(cert, why);
  }
  const FkScaling scaling = fkScaling(mass_kg, model.gravity_m_per_s2, state);
  InverseBound inverse;
  if (const char* why = inverseBound(model, l0_m, mass_kg, x0, scaling, &inverse))
  {
    return refuse(cert, why);
  }
  cert.beta0 = inverse.beta0;
  const IntervalBounds bounds = intervalBounds(model, l0_m, mass_kg, x0, scaling, inverse);
  cert.eta = bounds.eta;
  cert.lipschitz = bounds.k;
  cert.h = bounds.h;
  if (!bounds.domain_ok)
  {
    return refuse(cert, "the Kantorovich box leaves the domain (fx <= 0)");
  }
  if (!std::isfinite(bounds.h) || !(bounds.h <= 0.5))
  {
    return refuse(cert, "Kantorovich condition beta0 K eta <= 1/2 fails");
  }
  cert.radius_scaled = bounds.t;
  cert.radius_m = bounds.t;
  double max_force_scale = 0.0;
  for (int i = 0; i < kNumCables; ++i)
  {
    max_force_scale = std::max(max_force_scale, scaling.col(4 + 2 * i));
  }
  cert.radius_n = bounds.t * max_force_scale * (1.0 + 1e-15);
  cert.certified = true;
  cert.message = "certified";
  return cert;
}

}  // namespace core
}  // namespace cdpr_printer
