// The closed curve's spline: the periodic cubic spline through the artist's points, knots at
// the cumulative chord lengths (scipy's CubicSpline(t, points, bc_type="periodic")), its
// second derivatives from the cyclic tridiagonal system in O(n).
#ifndef CDPR_PRINTER_CONTROL_PERIODIC_SPLINE_H
#define CDPR_PRINTER_CONTROL_PERIODIC_SPLINE_H

#include <Eigen/Core>

#include <vector>

namespace cdpr_printer
{
namespace control
{
/// Periodic cubic spline through p_0 .. p_{n-1} (and back to p_0), knots at the cumulative
/// chord lengths: C2 everywhere, period = perimeter of the polygon.
class PeriodicSpline
{
public:
  /// At least 3 distinct successive points (std::invalid_argument otherwise).
  explicit PeriodicSpline(const std::vector<Eigen::Vector2d>& points);

  double period() const { return knots_.back(); }
  int segments() const { return static_cast<int>(coefficients_.size()); }
  /// Parameter wrapped into [0, period).
  double wrap(double t) const;
  Eigen::Vector2d position(double t) const;
  Eigen::Vector2d derivative(double t) const;
  Eigen::Vector2d secondDerivative(double t) const;
  const std::vector<double>& knots() const { return knots_; }
  /// The point of the curve with the smallest (largest) coordinate `axis` (0 x, 1 y), exact.
  Eigen::Vector2d extremePoint(int axis, bool largest) const;

private:
  struct Segment
  {
    // p(u) = a + b u + c u^2 + d u^3, u = t - knot of the segment.
    Eigen::Vector2d a, b, c, d;
  };
  int segmentOf(double t) const;
  std::vector<double> knots_;
  std::vector<Segment> coefficients_;
  // Segment at the start of each of n equal parameter buckets: segmentOf in O(1) for an
  // even spacing (a binary search over 30000 knots for each of the millions of evaluations
  // of a load took most of its time).
  std::vector<int> bucket_first_;
  double bucket_width_ = 1.0;
};

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_PERIODIC_SPLINE_H
