// Where B is along the printed curve: the closest point, followed by its arc length.
#ifndef CDPR_PRINTER_CONTROL_CLOSEST_POINT_TRACKER_H
#define CDPR_PRINTER_CONTROL_CLOSEST_POINT_TRACKER_H

#include "cdpr_printer/control/trajectory.h"

#include <Eigen/Core>

namespace cdpr_printer
{
namespace control
{
/// Follows the closest point of the curve by tracking the arc length: each update searches
/// only near the previous one, so that at a self-intersection the tracker stays on its
/// branch (a global search would jump to the other one).
class ClosestPointTracker
{
public:
  /// `window_m`: how far along the curve an update may move (both ways).
  ClosestPointTracker(const Trajectory& trajectory, double window_m);
  /// Starts at the closest point over the whole curve (before the first motion only).
  void resetGlobal(const Eigen::Vector2d& p);
  /// Starts at a given arc length.
  void reset(double s_m);
  /// Closest point near the last one; returns its arc length (unwrapped: laps add up).
  double update(const Eigen::Vector2d& p);
  /// Unwrapped arc length (laps * length + s).
  double unwrappedS_m() const { return s_unwrapped_m_; }
  double s_m() const;
  /// Signed distance from the last p to the curve, positive to the left of the direction.
  double lateralError_m() const { return lateral_error_m_; }
  double distance_m() const;

private:
  const Trajectory& trajectory_;
  double window_m_;
  double s_unwrapped_m_ = 0.0;
  double lateral_error_m_ = 0.0;
};

}  // namespace control
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CONTROL_CLOSEST_POINT_TRACKER_H
