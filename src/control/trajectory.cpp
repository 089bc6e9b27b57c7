#include "cdpr_printer/control/trajectory.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace cdpr_printer
{
namespace control
{
namespace
{
// 3-point Gauss-Legendre on [0, 1]: exact enough for the arc length between table entries a
// few millimetres apart on a cubic.
constexpr double kGaussNodes[3] = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
constexpr double kGaussWeights[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
// Table entries per spline segment.
constexpr int kTablePerSegment = 32;

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
  return a.x() * b.y() - a.y() * b.x();
}

bool segmentsCross(const Eigen::Vector2d& p, const Eigen::Vector2d& p2, const Eigen::Vector2d& q,
                   const Eigen::Vector2d& q2)
{
  const Eigen::Vector2d r = p2 - p;
  const Eigen::Vector2d s = q2 - q;
  const double den = cross2(r, s);
  if (std::abs(den) < 1e-15)
  {
    return false;
  }
  const double t = cross2(q - p, s) / den;
  const double u = cross2(q - p, r) / den;
  // Half-open on both: a crossing exactly at a shared sample counts once.
  return t >= 0.0 && t < 1.0 && u >= 0.0 && u < 1.0;
}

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

Trajectory::Trajectory(const std::vector<Eigen::Vector2d>& points) : spline_(points)
{
  const int entries = spline_.segments() * kTablePerSegment;
  table_step_ = spline_.period() / entries;
  arc_table_.assign(entries + 1, 0.0);
  for (int k = 0; k < entries; ++k)
  {
    double piece = 0.0;
    for (int g = 0; g < 3; ++g)
    {
      piece += kGaussWeights[g] * spline_.derivative((k + kGaussNodes[g]) * table_step_).norm();
    }
    arc_table_[k + 1] = arc_table_[k] + piece * table_step_;
  }
  length_m_ = arc_table_.back();
}

double Trajectory::arcLength(double t) const
{
  t = spline_.wrap(t);
  const int k = std::min(static_cast<int>(t / table_step_), static_cast<int>(arc_table_.size()) - 2);
  const double t0 = k * table_step_;
  const double dt = t - t0;
  double piece = 0.0;
  for (int g = 0; g < 3; ++g)
  {
    piece += kGaussWeights[g] * spline_.derivative(t0 + kGaussNodes[g] * dt).norm();
  }
  return arc_table_[k] + piece * dt;
}

double Trajectory::parameterAt(double s) const
{
  double w = std::fmod(s, length_m_);
  if (w < 0.0)
  {
    w += length_m_;
  }
  const auto it = std::upper_bound(arc_table_.begin(), arc_table_.end(), w);
  const int k = std::max(0, std::min(static_cast<int>(arc_table_.size()) - 2,
                                     static_cast<int>(it - arc_table_.begin()) - 1));
  const double span = arc_table_[k + 1] - arc_table_[k];
  double t = (k + (span > 0.0 ? (w - arc_table_[k]) / span : 0.0)) * table_step_;
  // The table interpolation is within micrometres; Newton makes it exact.
  for (int iteration = 0; iteration < 3; ++iteration)
  {
    const double speed = spline_.derivative(t).norm();
    if (!(speed > 1e-12))
    {
      break;
    }
    t -= (arcLength(t) - w) / speed;
    t = std::max(k * table_step_, std::min((k + 1) * table_step_, t));
  }
  return t;
}

Eigen::Vector2d Trajectory::point(double s) const
{
  return spline_.position(parameterAt(s));
}

Eigen::Vector2d Trajectory::tangent(double s) const
{
  return spline_.derivative(parameterAt(s)).normalized();
}

double Trajectory::curvature(double s) const
{
  const double t = parameterAt(s);
  const Eigen::Vector2d d1 = spline_.derivative(t);
  const Eigen::Vector2d d2 = spline_.secondDerivative(t);
  return cross2(d1, d2) / std::pow(d1.norm(), 3);
}

std::vector<Eigen::Vector2d> Trajectory::sample(double step_m) const
{
  const int n = std::max(3, static_cast<int>(std::ceil(length_m_ / step_m)));
  std::vector<Eigen::Vector2d> points;
  points.reserve(n);
  for (int i = 0; i < n; ++i)
  {
    points.push_back(point(length_m_ * i / n));
  }
  return points;
}

int Trajectory::selfIntersections() const
{
  const std::vector<Eigen::Vector2d> p = sample(std::max(0.005, length_m_ / 4000.0));
  const int n = static_cast<int>(p.size());
  int crossings = 0;
  for (int i = 0; i < n; ++i)
  {
    const Eigen::Vector2d& a = p[i];
    const Eigen::Vector2d& a2 = p[(i + 1) % n];
    for (int j = i + 2; j < n; ++j)
    {
      if (i == 0 && j == n - 1)
      {
        continue;  // neighbours across the closing point
      }
      crossings += segmentsCross(a, a2, p[j], p[(j + 1) % n]) ? 1 : 0;
    }
  }
  return crossings;
}

double Trajectory::minRadiusOfCurvature_m() const
{
  double max_curvature = 0.0;
  const int n = spline_.segments() * kTablePerSegment;
  for (int i = 0; i < n; ++i)
  {
    const double t = spline_.period() * i / n;
    const Eigen::Vector2d d1 = spline_.derivative(t);
    const Eigen::Vector2d d2 = spline_.secondDerivative(t);
    const double speed = d1.norm();
    max_curvature = std::max(max_curvature, std::abs(cross2(d1, d2)) / (speed * speed * speed));
  }
  return max_curvature > 0.0 ? 1.0 / max_curvature : std::numeric_limits<double>::infinity();
}

double Trajectory::minParametricSpeed() const
{
  double lowest = std::numeric_limits<double>::infinity();
  const int n = spline_.segments() * kTablePerSegment;
  for (int i = 0; i < n; ++i)
  {
    lowest = std::min(lowest, spline_.derivative(spline_.period() * i / n).norm());
  }
  return lowest;
}

ClosestPointTracker::ClosestPointTracker(const Trajectory& trajectory, double window_m)
  : trajectory_(trajectory), window_m_(window_m)
{
}

void ClosestPointTracker::reset(double s_m)
{
  s_unwrapped_m_ = s_m;
  lateral_error_m_ = 0.0;
}

void ClosestPointTracker::resetGlobal(const Eigen::Vector2d& p)
{
  const double step = 0.01;
  const int n = static_cast<int>(std::ceil(trajectory_.length_m() / step));
  double best_s = 0.0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i)
  {
    const double s = trajectory_.length_m() * i / n;
    const double d = (trajectory_.point(s) - p).squaredNorm();
    if (d < best_d)
    {
      best_d = d;
      best_s = s;
    }
  }
  reset(best_s);
  update(p);
}

double ClosestPointTracker::s_m() const
{
  const double l = trajectory_.length_m();
  double w = std::fmod(s_unwrapped_m_, l);
  return w < 0.0 ? w + l : w;
}

double ClosestPointTracker::distance_m() const { return std::abs(lateral_error_m_); }

double ClosestPointTracker::update(const Eigen::Vector2d& p)
{
  // Coarse: samples of the window around the last arc length; fine: Newton on the spline
  // parameter, kept inside the window. Never looks at the rest of the curve.
  const PeriodicSpline& spline = trajectory_.spline();
  const double t_last = trajectory_.parameterAt(s_m());
  constexpr int kSamples = 24;
  double best_t = t_last;
  double best_d = (spline.position(t_last) - p).squaredNorm();
  for (int i = -kSamples; i <= kSamples; ++i)
  {
    const double t = t_last + window_m_ * i / kSamples;
    const double d = (spline.position(t) - p).squaredNorm();
    if (d < best_d)
    {
      best_d = d;
      best_t = t;
    }
  }
  double t = best_t;
  const double step = window_m_ / kSamples;
  for (int iteration = 0; iteration < 6; ++iteration)
  {
    const Eigen::Vector2d r = spline.position(t) - p;
    const Eigen::Vector2d d1 = spline.derivative(t);
    const Eigen::Vector2d d2 = spline.secondDerivative(t);
    const double g = r.dot(d1);
    const double h = d1.squaredNorm() + r.dot(d2);
    if (!(h > 1e-12))
    {
      break;
    }
    const double dt = std::max(-step, std::min(step, -g / h));
    t += dt;
    if (std::abs(dt) < 1e-10)
    {
      break;
    }
  }
  t = std::max(t_last - window_m_, std::min(t_last + window_m_, t));
  const double s_new = trajectory_.arcLength(t);
  const double l = trajectory_.length_m();
  double delta = s_new - s_m();
  if (delta > 0.5 * l)
  {
    delta -= l;
  }
  else if (delta < -0.5 * l)
  {
    delta += l;
  }
  s_unwrapped_m_ += delta;
  const Eigen::Vector2d foot = spline.position(t);
  const Eigen::Vector2d tangent = spline.derivative(t).normalized();
  lateral_error_m_ = cross2(tangent, p - foot);
  return s_unwrapped_m_;
}

namespace
{
std::string flow(const YAML::Node& node)
{
  YAML::Emitter out;
  out << YAML::Flow << node;
  return out.c_str();
}
}  // namespace

namespace
{
TrajectoryConfig readTrajectory(const core::YamlReader& root, const core::Geometry& geometry,
                                const TrajectoryChecks& checks)
{
  const core::YamlReader t = root.child("trajectory");
  TrajectoryConfig c;
  c.source = root.file();
  c.name = t.text("name");
  c.speed_m_s = t.inRange("speed", 1e-3, 0.2);
  c.layers = static_cast<int>(t.integer("layers", 1, 100000));
  c.first_layer_height_m = t.number("first_layer_height");
  c.layer_rise_m = t.inRange("layer_rise", 0.0, 0.1);

  const YAML::Node points = t.child("points").node();
  const std::string points_key = t.keyPath("points");
  if (!points.IsSequence() || points.size() < 4)
  {
    throw core::ConfigError(root.file(), points_key, flow(points),
                            "must be a sequence of at least 4 [x, y] points");
  }
  // Refused before any work on them: every node that loads the file would stall.
  if (points.size() > static_cast<std::size_t>(kMaxTrajectoryPoints))
  {
    throw core::ConfigError(root.file(), points_key, std::to_string(points.size()) + " points",
                            "at most " + std::to_string(kMaxTrajectoryPoints) +
                                " points (the spline passes smoothly between fewer)");
  }
  c.points.reserve(points.size());
  for (const core::YamlReader& p : t.sequence("points"))
  {
    try
    {
      const Eigen::VectorXd xy = p.asVector(2);
      c.points.emplace_back(xy[0], xy[1]);
    }
    catch (const core::ConfigError& e)
    {
      throw core::ConfigError(e.file(), e.key(), e.value(),
                              "must be [x, y], two finite numbers (m): " + e.reason());
    }
  }
  for (std::size_t i = 0; i < c.points.size(); ++i)
  {
    const std::size_t next = (i + 1) % c.points.size();
    if ((c.points[next] - c.points[i]).norm() < 1e-3)
    {
      throw core::ConfigError(root.file(), points_key + "[" + std::to_string(next) + "]",
                              flow(points[next]),
                              "coincides with point " + std::to_string(i) +
                                  " (successive points must be at least 1 mm apart)");
    }
  }

  const Trajectory curve(c.points);
  const core::WorkspaceConfig& ws = geometry.workspace;
  const double margin = checks.workspace_margin_m;
  // The exact extremes of the cubic pieces: the cost does not grow with the curve's length.
  for (int axis = 0; axis < 2; ++axis)
  {
    for (bool largest : {false, true})
    {
      const Eigen::Vector2d p = curve.spline().extremePoint(axis, largest);
      const char* name = axis == 0 ? "x" : "y";
      if (p[axis] < ws.min_m[axis] + margin || p[axis] > ws.max_m[axis] - margin)
      {
        throw core::ConfigError(
            root.file(), points_key, "curve point (" + core::formatNumber(p.x()) + ", " +
                                         core::formatNumber(p.y()) + ")",
            std::string("the curve leaves the workspace: ") + name + " must stay in [" +
                core::formatNumber(ws.min_m[axis] + margin) + ", " +
                core::formatNumber(ws.max_m[axis] - margin) + "] (workspace." + name + " of " +
                geometry.source + " with a " + core::formatNumber(margin) + " m margin)");
      }
    }
  }
  const double r_min = curve.minRadiusOfCurvature_m();
  if (r_min < checks.min_radius_of_curvature_m || curve.minParametricSpeed() < 0.05)
  {
    throw core::ConfigError(root.file(), points_key, "minimum radius of curvature " +
                                                         core::formatNumber(r_min) + " m",
                            "the curve has a cusp: radius of curvature must stay >= " +
                                core::formatNumber(checks.min_radius_of_curvature_m) + " m");
  }
  const int crossings = curve.selfIntersections();
  if (crossings < checks.min_self_intersections)
  {
    throw core::ConfigError(root.file(), points_key,
                            std::to_string(crossings) + " self-intersections",
                            "the curve must cross itself at least " +
                                std::to_string(checks.min_self_intersections) + " times");
  }
  for (int layer : {1, c.layers})
  {
    const double z = c.layerHeight_m(layer);
    if (z < ws.min_m.z() || z > ws.max_m.z())
    {
      throw core::ConfigError(root.file(), t.keyPath(layer == 1 ? "first_layer_height" : "layer_rise"),
                              "layer " + std::to_string(layer) + " at z = " + core::formatNumber(z),
                              "B's height must stay in workspace.z [" +
                                  core::formatNumber(ws.min_m.z()) + ", " +
                                  core::formatNumber(ws.max_m.z()) + "]");
    }
  }
  return c;
}
}  // namespace

TrajectoryConfig loadTrajectoryFile(const std::string& path, const core::Geometry& geometry,
                                    const TrajectoryChecks& checks)
{
  return readTrajectory(core::YamlReader::fromFile(path), geometry, checks);
}

TrajectoryConfig loadTrajectoryString(const std::string& text, const std::string& source_name,
                                      const core::Geometry& geometry,
                                      const TrajectoryChecks& checks)
{
  return readTrajectory(core::YamlReader::fromString(text, source_name), geometry, checks);
}

}  // namespace control
}  // namespace cdpr_printer
