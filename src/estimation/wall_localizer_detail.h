// Helpers of the wall localiser's two parts (wall_localizer.cpp: scans, residuals, refinement,
// tracking; wall_localizer_search.cpp: the global search): not a public interface.
#ifndef CDPR_PRINTER_SRC_ESTIMATION_WALL_LOCALIZER_DETAIL_H
#define CDPR_PRINTER_SRC_ESTIMATION_WALL_LOCALIZER_DETAIL_H

#include <Eigen/Core>

#include <cmath>
#include <cstdio>
#include <string>

namespace cdpr_printer
{
namespace estimation
{
namespace detail
{
inline Eigen::Vector2d rotate(double angle, const Eigen::Vector2d& v)
{
  const double c = std::cos(angle), s = std::sin(angle);
  return Eigen::Vector2d(c * v.x() - s * v.y(), s * v.x() + c * v.y());
}

inline std::string format(const char* fmt, double a, double b = 0.0, double c = 0.0)
{
  char buffer[256];
  std::snprintf(buffer, sizeof(buffer), fmt, a, b, c);
  return buffer;
}

}  // namespace detail
}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SRC_ESTIMATION_WALL_LOCALIZER_DETAIL_H
