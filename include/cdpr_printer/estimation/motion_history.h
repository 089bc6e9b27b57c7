// B from the state between fixes, interpolated at each lidar ray's time. Fixed capacity: no
// allocation after construction.
#ifndef CDPR_PRINTER_ESTIMATION_MOTION_HISTORY_H
#define CDPR_PRINTER_ESTIMATION_MOTION_HISTORY_H

#include "cdpr_printer/core/ring_buffer.h"
#include "cdpr_printer/estimation/scan.h"

#include <Eigen/Core>

#include <cstddef>

namespace cdpr_printer
{
namespace estimation
{
/// B in the world from the state between fixes, linearly interpolated in time.
class MotionHistory
{
public:
  explicit MotionHistory(std::size_t capacity = 1024);
  /// Samples come in time order: a repeated or slightly older one is ignored (false). One
  /// older than the newest by more than kTimelineReset_s starts the history anew: a state
  /// stamped far ahead (a second publisher, a clock jump) must not lock out every later one.
  bool add(double t_s, const Eigen::Vector3d& b_world);
  static constexpr double kTimelineReset_s = 10.0;
  /// Times the history started anew.
  long resets() const { return resets_; }
  /// B at t (interpolated; beyond the newest sample extrapolated with the recent velocity,
  /// before the oldest held, for at most kMaxExtrapolation_s). False outside, or when empty.
  bool at(double t_s, DrumMotionSample* out) const;
  std::size_t size() const { return samples_.size(); }
  double latestTime() const;
  void clear() { samples_.clear(); }

private:
  struct Sample
  {
    double t_s;
    Eigen::Vector3d b_world;
  };
  core::RingBuffer<Sample> samples_;
  static constexpr double kMaxExtrapolation_s = 0.5;
  long resets_ = 0;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_MOTION_HISTORY_H
