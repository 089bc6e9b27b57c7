#include "cdpr_printer/control/trajectory.h"

#include "cdpr_printer/core/plane.h"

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
using core::cross2;

namespace
{
// 3-point Gauss-Legendre on [0, 1]: exact enough for the arc length between table entries a
// few millimetres apart on a cubic.
constexpr double kGaussNodes[3] = {0.5 - 0.3872983346207417, 0.5, 0.5 + 0.3872983346207417};
constexpr double kGaussWeights[3] = {5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0};
// Table entries per spline segment.
constexpr int kTablePerSegment = 32;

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

}  // namespace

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
  // Sweep over the segments sorted by their smallest x: only pairs whose boxes overlap are
  // tested (all n^2 / 2 pairs of the 4000 segments took most of a file's load).
  struct Box
  {
    double x0, x1, y0, y1;
    int segment;
  };
  std::vector<Box> boxes(n);
  for (int i = 0; i < n; ++i)
  {
    const Eigen::Vector2d& a = p[i];
    const Eigen::Vector2d& b = p[(i + 1) % n];
    boxes[i] = Box{std::min(a.x(), b.x()), std::max(a.x(), b.x()), std::min(a.y(), b.y()),
                   std::max(a.y(), b.y()), i};
  }
  std::sort(boxes.begin(), boxes.end(), [](const Box& l, const Box& r) { return l.x0 < r.x0; });
  int crossings = 0;
  for (int k = 0; k < n; ++k)
  {
    for (int m = k + 1; m < n && boxes[m].x0 <= boxes[k].x1; ++m)
    {
      if (boxes[m].y0 > boxes[k].y1 || boxes[k].y0 > boxes[m].y1)
      {
        continue;
      }
      const int i = std::min(boxes[k].segment, boxes[m].segment);
      const int j = std::max(boxes[k].segment, boxes[m].segment);
      if (j < i + 2 || (i == 0 && j == n - 1))
      {
        continue;  // neighbours, also across the closing point
      }
      crossings += segmentsCross(p[i], p[i + 1], p[j], p[(j + 1) % n]) ? 1 : 0;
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
/// `trajectory.points`: 4 to kMaxTrajectoryPoints [x, y], successive ones at least 1 mm apart.
void readPoints(const core::YamlReader& root, const core::YamlReader& t, TrajectoryConfig* out)
{
  TrajectoryConfig& c = *out;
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
}

/// The curve against the machine: inside the workspace with its margin, no cusp, enough
/// self-intersections, every layer's height in reach.
void checkCurve(const core::YamlReader& root, const core::YamlReader& t, const TrajectoryConfig& c,
                const core::Geometry& geometry, const TrajectoryChecks& checks)
{
  const std::string points_key = t.keyPath("points");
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
  if (r_min < checks.min_radius_of_curvature_m ||
      curve.minParametricSpeed() < checks.min_parametric_speed)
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
}

TrajectoryConfig readTrajectory(const core::YamlReader& root, const core::Geometry& geometry,
                                const TrajectoryChecks& checks)
{
  const core::YamlReader t = root.child("trajectory");
  TrajectoryConfig c;
  c.source = root.file();
  c.name = t.text("name");
  c.speed_m_s = t.inRange("speed", checks.min_speed_m_s, checks.max_speed_m_s);
  c.layers = static_cast<int>(t.integer("layers", 1, checks.max_layers));
  c.first_layer_height_m = t.number("first_layer_height");
  c.layer_rise_m = t.inRange("layer_rise", 0.0, 0.1);
  readPoints(root, t, &c);
  checkCurve(root, t, c, geometry, checks);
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
