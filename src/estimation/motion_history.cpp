#include "cdpr_printer/estimation/motion_history.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
MotionHistory::MotionHistory(std::size_t capacity)
  : samples_(std::max<std::size_t>(capacity, 2))
{
}

bool MotionHistory::add(double t_s, const Eigen::Vector3d& b_world)
{
  if (!std::isfinite(t_s) || !b_world.allFinite())
  {
    return false;
  }
  if (!samples_.empty() && t_s <= samples_.newest().t_s)
  {
    if (samples_.newest().t_s - t_s <= kTimelineReset_s)
    {
      return false;
    }
    clear();
    ++resets_;
  }
  samples_.push(Sample{t_s, b_world});
  return true;
}

double MotionHistory::latestTime() const
{
  return !samples_.empty() ? samples_.newest().t_s : -std::numeric_limits<double>::infinity();
}

bool MotionHistory::at(double t_s, DrumMotionSample* out) const
{
  if (samples_.empty() || !std::isfinite(t_s))
  {
    return false;
  }
  const double first = samples_[0].t_s, last = samples_.newest().t_s;
  if (t_s < first - kMaxExtrapolation_s || t_s > last + kMaxExtrapolation_s)
  {
    return false;
  }
  out->yaw_rad = 0.0;
  if (t_s <= first)
  {
    out->b_world = samples_[0].b_world;
    return true;
  }
  if (t_s >= last)
  {
    // Beyond the newest state (a scan handled before the latest states): extrapolated with
    // the velocity over the last 0.1 s or more.
    out->b_world = samples_.newest().b_world;
    for (std::size_t k = samples_.size() - 1; k-- > 0;)
    {
      const double span = last - samples_[k].t_s;
      if (span >= 0.1 || k == 0)
      {
        if (span > 0.0)
        {
          out->b_world += (t_s - last) / span * (samples_.newest().b_world - samples_[k].b_world);
        }
        break;
      }
    }
    return true;
  }
  // Binary search over the ring: the first sample after t.
  std::size_t lo = 0, hi = samples_.size() - 1;
  while (hi - lo > 1)
  {
    const std::size_t mid = (lo + hi) / 2;
    if (samples_[mid].t_s <= t_s)
    {
      lo = mid;
    }
    else
    {
      hi = mid;
    }
  }
  const double ta = samples_[lo].t_s, tb = samples_[hi].t_s;
  const double s = (t_s - ta) / (tb - ta);
  out->b_world = samples_[lo].b_world + s * (samples_[hi].b_world - samples_[lo].b_world);
  return true;
}

}  // namespace estimation
}  // namespace cdpr_printer
