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
  : t_(std::max<std::size_t>(capacity, 2)), b_(std::max<std::size_t>(capacity, 2))
{
}

bool MotionHistory::add(double t_s, const Eigen::Vector3d& b_world)
{
  if (!std::isfinite(t_s) || !b_world.allFinite())
  {
    return false;
  }
  if (count_ > 0 && t_s <= t_[index(count_ - 1)])
  {
    if (t_[index(count_ - 1)] - t_s <= kTimelineReset_s)
    {
      return false;
    }
    clear();
    ++resets_;
  }
  t_[index(count_ < t_.size() ? count_ : 0)] = t_s;
  b_[index(count_ < t_.size() ? count_ : 0)] = b_world;
  if (count_ < t_.size())
  {
    ++count_;
  }
  else
  {
    head_ = (head_ + 1) % t_.size();
  }
  return true;
}

double MotionHistory::latestTime() const
{
  return count_ ? t_[index(count_ - 1)] : -std::numeric_limits<double>::infinity();
}

bool MotionHistory::at(double t_s, DrumMotionSample* out) const
{
  if (count_ == 0 || !std::isfinite(t_s))
  {
    return false;
  }
  const double first = t_[index(0)], last = t_[index(count_ - 1)];
  if (t_s < first - max_extrapolation_s_ || t_s > last + max_extrapolation_s_)
  {
    return false;
  }
  out->yaw_rad = 0.0;
  if (t_s <= first)
  {
    out->b_world = b_[index(0)];
    return true;
  }
  if (t_s >= last)
  {
    // Beyond the newest state (a scan handled before the latest states): extrapolated with
    // the velocity over the last 0.1 s or more.
    out->b_world = b_[index(count_ - 1)];
    for (std::size_t k = count_ - 1; k-- > 0;)
    {
      const double span = last - t_[index(k)];
      if (span >= 0.1 || k == 0)
      {
        if (span > 0.0)
        {
          out->b_world += (t_s - last) / span * (b_[index(count_ - 1)] - b_[index(k)]);
        }
        break;
      }
    }
    return true;
  }
  // Binary search over the ring: the first sample after t.
  std::size_t lo = 0, hi = count_ - 1;
  while (hi - lo > 1)
  {
    const std::size_t mid = (lo + hi) / 2;
    if (t_[index(mid)] <= t_s)
    {
      lo = mid;
    }
    else
    {
      hi = mid;
    }
  }
  const double ta = t_[index(lo)], tb = t_[index(hi)];
  const double s = (t_s - ta) / (tb - ta);
  out->b_world = b_[index(lo)] + s * (b_[index(hi)] - b_[index(lo)]);
  return true;
}

}  // namespace estimation
}  // namespace cdpr_printer
