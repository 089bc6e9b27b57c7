#include "cdpr_printer/control/periodic_spline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace cdpr_printer
{
namespace control
{
namespace
{
// Thomas algorithm for the tridiagonal part (sub[0] and super[n-1] ignored), no pivoting:
// fine for a diagonally dominant matrix.
Eigen::MatrixX2d solveTridiagonal(const std::vector<double>& sub, const std::vector<double>& diag,
                                  const std::vector<double>& super, const Eigen::MatrixX2d& rhs)
{
  const int n = static_cast<int>(diag.size());
  std::vector<double> c(n);
  Eigen::MatrixX2d x(n, 2);
  double pivot = diag[0];
  c[0] = super[0] / pivot;
  x.row(0) = rhs.row(0) / pivot;
  for (int i = 1; i < n; ++i)
  {
    pivot = diag[i] - sub[i] * c[i - 1];
    c[i] = i + 1 < n ? super[i] / pivot : 0.0;
    x.row(i) = (rhs.row(i) - sub[i] * x.row(i - 1)) / pivot;
  }
  for (int i = n - 2; i >= 0; --i)
  {
    x.row(i) -= c[i] * x.row(i + 1);
  }
  return x;
}

// The cyclic system (corners sub[0] at (0, n-1) and super[n-1] at (n-1, 0)) by Sherman-Morrison:
// a tridiagonal solve for the right-hand side and one for the rank-one correction. O(n).
Eigen::MatrixX2d solveCyclicTridiagonal(const std::vector<double>& sub,
                                        const std::vector<double>& diag,
                                        const std::vector<double>& super,
                                        const Eigen::MatrixX2d& rhs)
{
  const int n = static_cast<int>(diag.size());
  const double corner_top = sub[0];          // A(0, n-1)
  const double corner_bottom = super[n - 1];  // A(n-1, 0)
  // A = T + u v^T with u = (gamma, 0 .. 0, corner_bottom), v = (1, 0 .. 0, corner_top / gamma).
  const double gamma = -diag[0];
  std::vector<double> t_diag = diag;
  t_diag[0] -= gamma;
  t_diag[n - 1] -= corner_bottom * corner_top / gamma;
  const Eigen::MatrixX2d x = solveTridiagonal(sub, t_diag, super, rhs);
  Eigen::MatrixX2d u = Eigen::MatrixX2d::Zero(n, 2);
  u(0, 0) = gamma;
  u(n - 1, 0) = corner_bottom;
  const Eigen::VectorXd z = solveTridiagonal(sub, t_diag, super, u).col(0);
  const double v_z = z[0] + corner_top * z[n - 1] / gamma;
  const Eigen::RowVector2d v_x = x.row(0) + corner_top * x.row(n - 1) / gamma;
  return x - z * (v_x / (1.0 + v_z));
}
}  // namespace

PeriodicSpline::PeriodicSpline(const std::vector<Eigen::Vector2d>& points)
{
  const int n = static_cast<int>(points.size());
  if (n < 3)
  {
    throw std::invalid_argument("a closed spline needs at least 3 points, got " +
                                std::to_string(n));
  }
  std::vector<double> h(n);
  knots_.assign(n + 1, 0.0);
  for (int i = 0; i < n; ++i)
  {
    h[i] = (points[(i + 1) % n] - points[i]).norm();
    if (!(h[i] > 1e-9))
    {
      throw std::invalid_argument("points " + std::to_string(i) + " and " +
                                  std::to_string((i + 1) % n) + " coincide");
    }
    knots_[i + 1] = knots_[i] + h[i];
  }
  bucket_width_ = knots_[n] / n;
  bucket_first_.resize(n);
  for (int b = 0, i = 0; b < n; ++b)
  {
    while (i + 1 < n && knots_[i + 1] <= b * bucket_width_)
    {
      ++i;
    }
    bucket_first_[b] = i;
  }
  // Second derivatives M_i of the periodic spline: row i reads
  // h[i-1] M[i-1] + 2 (h[i-1] + h[i]) M[i] + h[i] M[i+1] = 6 (slope[i] - slope[i-1]), indices
  // mod n: a cyclic tridiagonal system, strictly diagonally dominant.
  std::vector<double> sub(n), diag(n), super(n);
  Eigen::MatrixX2d rhs(n, 2);
  for (int i = 0; i < n; ++i)
  {
    const int prev = (i + n - 1) % n;
    const int next = (i + 1) % n;
    sub[i] = h[prev];
    diag[i] = 2.0 * (h[prev] + h[i]);
    super[i] = h[i];
    const Eigen::Vector2d slope_next = (points[next] - points[i]) / h[i];
    const Eigen::Vector2d slope_prev = (points[i] - points[prev]) / h[prev];
    rhs.row(i) = 6.0 * (slope_next - slope_prev).transpose();
  }
  const Eigen::MatrixX2d m = solveCyclicTridiagonal(sub, diag, super, rhs);
  coefficients_.resize(n);
  for (int i = 0; i < n; ++i)
  {
    const int next = (i + 1) % n;
    const Eigen::Vector2d mi = m.row(i).transpose();
    const Eigen::Vector2d mn = m.row(next).transpose();
    Segment& s = coefficients_[i];
    s.a = points[i];
    s.b = (points[next] - points[i]) / h[i] - h[i] * (2.0 * mi + mn) / 6.0;
    s.c = 0.5 * mi;
    s.d = (mn - mi) / (6.0 * h[i]);
  }
}

double PeriodicSpline::wrap(double t) const
{
  const double p = period();
  if (t >= 0.0 && t < p)
  {
    return t;  // the usual case, without the cost of fmod
  }
  double w = std::fmod(t, p);
  if (w < 0.0)
  {
    w += p;
  }
  return w >= p ? 0.0 : w;
}

int PeriodicSpline::segmentOf(double t) const
{
  // The bucket of t bounds the search to the segments that overlap it (one or two on a
  // curve of even spacing).
  const int buckets = static_cast<int>(bucket_first_.size());
  const int b = std::max(0, std::min(buckets - 1, static_cast<int>(t / bucket_width_)));
  int lo = bucket_first_[b];
  while (lo > 0 && knots_[lo] > t)  // t / width rounded up into the next bucket
  {
    --lo;
  }
  const int hi = b + 1 < buckets ? bucket_first_[b + 1] : segments() - 1;
  const auto it = std::upper_bound(knots_.begin() + lo + 1, knots_.begin() + hi + 1, t);
  const int i = static_cast<int>(it - knots_.begin()) - 1;
  return std::max(0, std::min(segments() - 1, i));
}

Eigen::Vector2d PeriodicSpline::extremePoint(int axis, bool largest) const
{
  const double sign = largest ? 1.0 : -1.0;
  double best = -std::numeric_limits<double>::infinity();
  Eigen::Vector2d best_point = coefficients_[0].a;
  for (int i = 0; i < segments(); ++i)
  {
    const Segment& s = coefficients_[i];
    const double h = knots_[i + 1] - knots_[i];
    // The ends and the zeros of b + 2c u + 3d u^2 inside the segment.
    double candidates[4] = {0.0, h, -1.0, -1.0};
    const double qa = 3.0 * s.d[axis], qb = 2.0 * s.c[axis], qc = s.b[axis];
    if (std::abs(qa) > 1e-300)
    {
      const double disc = qb * qb - 4.0 * qa * qc;
      if (disc >= 0.0)
      {
        const double q = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
        candidates[2] = q / qa;
        candidates[3] = q != 0.0 ? qc / q : -1.0;
      }
    }
    else if (std::abs(qb) > 1e-300)
    {
      candidates[2] = -qc / qb;
    }
    for (double u : candidates)
    {
      if (!(u >= 0.0 && u <= h))
      {
        continue;
      }
      const Eigen::Vector2d p = s.a + u * (s.b + u * (s.c + u * s.d));
      if (sign * p[axis] > best)
      {
        best = sign * p[axis];
        best_point = p;
      }
    }
  }
  return best_point;
}

Eigen::Vector2d PeriodicSpline::position(double t) const
{
  t = wrap(t);
  const int i = segmentOf(t);
  const Segment& s = coefficients_[i];
  const double u = t - knots_[i];
  return s.a + u * (s.b + u * (s.c + u * s.d));
}

Eigen::Vector2d PeriodicSpline::derivative(double t) const
{
  t = wrap(t);
  const int i = segmentOf(t);
  const Segment& s = coefficients_[i];
  const double u = t - knots_[i];
  return s.b + u * (2.0 * s.c + 3.0 * u * s.d);
}

Eigen::Vector2d PeriodicSpline::secondDerivative(double t) const
{
  t = wrap(t);
  const int i = segmentOf(t);
  const Segment& s = coefficients_[i];
  const double u = t - knots_[i];
  return 2.0 * s.c + 6.0 * u * s.d;
}

}  // namespace control
}  // namespace cdpr_printer
