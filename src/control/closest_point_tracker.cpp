#include "cdpr_printer/control/closest_point_tracker.h"

#include "cdpr_printer/core/plane.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace control
{
using core::cross2;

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

}  // namespace control
}  // namespace cdpr_printer
