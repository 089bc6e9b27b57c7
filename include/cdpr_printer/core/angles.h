// Angles: the one wrap into [-pi, pi] that every area uses.
#ifndef CDPR_PRINTER_CORE_ANGLES_H
#define CDPR_PRINTER_CORE_ANGLES_H

#include <cmath>

namespace cdpr_printer
{
namespace core
{
/// `angle_rad` wrapped into [-pi, pi] (IEEE remainder by 2 pi: exact, no round trip through
/// sin and cos).
inline double wrapAngle(double angle_rad) { return std::remainder(angle_rad, 2.0 * M_PI); }

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_ANGLES_H
