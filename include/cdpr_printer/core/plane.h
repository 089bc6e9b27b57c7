// Plane vectors: the one 2-D cross product (the trajectory, the tracker, the lidar lines).
#ifndef CDPR_PRINTER_CORE_PLANE_H
#define CDPR_PRINTER_CORE_PLANE_H

#include <Eigen/Core>

namespace cdpr_printer
{
namespace core
{
/// z of the cross product of two plane vectors (positive: b is to the left of a).
inline double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
  return a.x() * b.y() - a.y() * b.x();
}

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_PLANE_H
