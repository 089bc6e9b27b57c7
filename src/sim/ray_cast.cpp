#include "cdpr_printer/sim/ray_cast.h"

#include <cmath>

namespace cdpr_printer
{
namespace sim
{
double intersectPlane(const Ray& ray, const Eigen::Vector3d& normal, double offset, double t_max)
{
  const double denom = normal.dot(ray.direction);
  if (std::abs(denom) < 1e-15)
  {
    return kNoHit;
  }
  const double t = (offset - normal.dot(ray.origin)) / denom;
  return (t > kRayEpsilon && t <= t_max) ? t : kNoHit;
}

double intersectCylinder(const Ray& ray, const Eigen::Vector3d& base, const Eigen::Vector3d& axis,
                         double radius, double length, double t_max, Eigen::Vector3d* normal_out)
{
  // Work in the cylinder's coordinates: axial h = (p - base).axis, radial part q.
  const Eigen::Vector3d w = ray.origin - base;
  const double h0 = w.dot(axis);
  const double dh = ray.direction.dot(axis);
  const Eigen::Vector3d q0 = w - h0 * axis;
  const Eigen::Vector3d dq = ray.direction - dh * axis;

  // Interval of t inside the infinite cylinder |q| <= r.
  const double a = dq.squaredNorm();
  const double b = q0.dot(dq);
  const double c = q0.squaredNorm() - radius * radius;
  double t_in_lat, t_out_lat;
  if (a < 1e-18)
  {
    if (c > 0.0)
    {
      return kNoHit;  // parallel to the axis, outside
    }
    t_in_lat = -kNoHit;
    t_out_lat = kNoHit;
  }
  else
  {
    const double disc = b * b - a * c;
    if (disc < 0.0)
    {
      return kNoHit;
    }
    const double s = std::sqrt(disc);
    t_in_lat = (-b - s) / a;
    t_out_lat = (-b + s) / a;
  }
  // Interval inside the slab 0 <= h <= length.
  double t_in_cap, t_out_cap;
  if (std::abs(dh) < 1e-18)
  {
    if (h0 < 0.0 || h0 > length)
    {
      return kNoHit;
    }
    t_in_cap = -kNoHit;
    t_out_cap = kNoHit;
  }
  else
  {
    const double ta = (0.0 - h0) / dh;
    const double tb = (length - h0) / dh;
    t_in_cap = std::min(ta, tb);
    t_out_cap = std::max(ta, tb);
  }
  const double t_in = std::max(t_in_lat, t_in_cap);
  const double t_out = std::min(t_out_lat, t_out_cap);
  if (t_in > t_out)
  {
    return kNoHit;
  }
  double t;
  bool lateral;
  bool entering;
  if (t_in > kRayEpsilon)
  {
    t = t_in;
    lateral = t_in_lat >= t_in_cap;
    entering = true;
  }
  else if (t_out > kRayEpsilon)
  {
    t = t_out;
    lateral = t_out_lat <= t_out_cap;
    entering = false;
  }
  else
  {
    return kNoHit;
  }
  if (t > t_max)
  {
    return kNoHit;
  }
  if (normal_out)
  {
    Eigen::Vector3d n;
    if (lateral)
    {
      n = (q0 + t * dq) / radius;
    }
    else
    {
      const double h = h0 + t * dh;
      n = (h > 0.5 * length) ? axis : Eigen::Vector3d(-axis);
    }
    *normal_out = entering ? n : Eigen::Vector3d(-n);
  }
  return t;
}

double intersectAabb(const Ray& ray, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                     double t_max, Eigen::Vector3d* normal_out)
{
  double t_in = -kNoHit, t_out = kNoHit;
  int axis_in = -1, axis_out = -1;
  for (int k = 0; k < 3; ++k)
  {
    const double d = ray.direction[k];
    const double o = ray.origin[k];
    if (std::abs(d) < 1e-18)
    {
      if (o < lo[k] || o > hi[k])
      {
        return kNoHit;
      }
      continue;
    }
    double ta = (lo[k] - o) / d;
    double tb = (hi[k] - o) / d;
    if (ta > tb)
    {
      std::swap(ta, tb);
    }
    if (ta > t_in)
    {
      t_in = ta;
      axis_in = k;
    }
    if (tb < t_out)
    {
      t_out = tb;
      axis_out = k;
    }
  }
  if (t_in > t_out)
  {
    return kNoHit;
  }
  double t;
  int axis;
  if (t_in > kRayEpsilon)
  {
    t = t_in;
    axis = axis_in;
  }
  else if (t_out > kRayEpsilon)
  {
    t = t_out;
    axis = axis_out;
  }
  else
  {
    return kNoHit;
  }
  if (t > t_max || axis < 0)
  {
    return kNoHit;
  }
  if (normal_out)
  {
    Eigen::Vector3d n = Eigen::Vector3d::Zero();
    n[axis] = ray.direction[axis] > 0.0 ? -1.0 : 1.0;
    *normal_out = n;
  }
  return t;
}

}  // namespace sim
}  // namespace cdpr_printer
