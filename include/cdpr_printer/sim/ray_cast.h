// Exact ray / primitive intersections used by the simulated range sensors.
// Every function returns the ray parameter t (m along a unit direction) of the
// first hit with t in (kRayEpsilon, t_max], or +inf when there is none.
#ifndef CDPR_PRINTER_SIM_RAY_CAST_H
#define CDPR_PRINTER_SIM_RAY_CAST_H

#include <Eigen/Core>

#include <cstdint>
#include <limits>

namespace cdpr_printer
{
namespace sim
{
constexpr double kNoHit = std::numeric_limits<double>::infinity();
/// Hits closer than this are ignored (self-intersection of a ray starting on a surface).
constexpr double kRayEpsilon = 1e-9;

enum class Surface : std::uint8_t
{
  kNone = 0,
  kWallWest,
  kWallEast,
  kWallNorth,
  kWindowRecess,
  kFloor,
  kCeiling,
  kHeap,
  kPerson,
  kDrum,
};


struct Ray
{
  Eigen::Vector3d origin;
  /// Unit direction.
  Eigen::Vector3d direction;
  Eigen::Vector3d at(double t) const { return origin + t * direction; }
};

struct RayHit
{
  double t = kNoHit;
  /// Unit surface normal at the hit, facing the ray (normal.dot(direction) <= 0).
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Surface surface = Surface::kNone;
  bool hit() const { return t < kNoHit; }
  /// Keeps the closer of *this and `other`.
  void takeCloser(const RayHit& other)
  {
    if (other.t < t)
    {
      *this = other;
    }
  }
};

/// Plane n.p = offset (n unit). Both sides count.
double intersectPlane(const Ray& ray, const Eigen::Vector3d& normal, double offset, double t_max);

/// Solid finite cylinder: axis through `base` along unit `axis`, from base to
/// base + length * axis, radius `radius` (lateral surface and the two caps). A ray starting
/// inside returns the exit. `normal_out` (optional) receives the outward normal at the hit.
double intersectCylinder(const Ray& ray, const Eigen::Vector3d& base, const Eigen::Vector3d& axis,
                         double radius, double length, double t_max,
                         Eigen::Vector3d* normal_out = nullptr);

/// Axis-aligned box [lo, hi] (slab method). Returns the entry t, or the exit t when the ray
/// starts inside.
double intersectAabb(const Ray& ray, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                     double t_max, Eigen::Vector3d* normal_out = nullptr);

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_RAY_CAST_H
