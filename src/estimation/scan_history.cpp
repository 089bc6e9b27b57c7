#include "cdpr_printer/estimation/scan_history.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
GravityHistory::GravityHistory(std::size_t capacity)
  : t_(std::max<std::size_t>(capacity, 2)), g_(std::max<std::size_t>(capacity, 2))
{
}

bool GravityHistory::add(double t_s, const Eigen::Vector3d& gravity_drum)
{
  const double norm = gravity_drum.norm();
  if (!std::isfinite(t_s) || !gravity_drum.allFinite() || !(norm > 1e-9))
  {
    return false;
  }
  if (count_ > 0 && t_s < t_[(head_ + count_ - 1) % t_.size()])
  {
    return false;
  }
  const Eigen::Vector3d unit = gravity_drum / norm;
  if (level_duration_s_ > 0.0 && !levelled_)
  {
    if (level_samples_ == 0)
    {
      level_start_s_ = t_s;
    }
    if (t_s - level_start_s_ <= level_duration_s_ || level_samples_ == 0)
    {
      level_sum_ += unit;
      ++level_samples_;
    }
    else
    {
      level_sum_.normalize();
      levelled_ = true;
    }
  }
  else if (levelled_ && level_time_constant_s_ > 0.0)
  {
    const double k = std::min(1.0, std::max(0.0, t_s - level_last_s_) / level_time_constant_s_);
    level_sum_ = (level_sum_ + k * (unit - level_sum_)).normalized();
  }
  if (levelled_)
  {
    level_last_s_ = t_s;
    levelling_ = Eigen::Quaterniond::FromTwoVectors(level_sum_, -Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    levelled_tilt_rad_ = std::acos(std::min(1.0, std::max(-1.0, -level_sum_.z())));
  }
  const std::size_t slot = (head_ + count_) % t_.size();
  t_[slot] = t_s;
  g_[slot] = levelled_ ? Eigen::Vector3d(levelling_ * unit) : unit;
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

void GravityHistory::levelAtStart(double duration_s, double time_constant_s)
{
  level_duration_s_ = std::isfinite(duration_s) ? std::max(0.0, duration_s) : 0.0;
  level_time_constant_s_ = std::isfinite(time_constant_s) ? std::max(0.0, time_constant_s) : 0.0;
  level_sum_.setZero();
  level_samples_ = 0;
  levelled_ = false;
  levelling_.setIdentity();
  levelled_tilt_rad_ = 0.0;
}

bool GravityHistory::mean(double t0_s, double t1_s, Eigen::Vector3d* gravity_drum) const
{
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  int latest_before = -1;
  for (std::size_t k = 0; k < count_; ++k)
  {
    const std::size_t i = (head_ + k) % t_.size();
    if (t_[i] >= t0_s && t_[i] <= t1_s)
    {
      sum += g_[i];
      ++n;
    }
    if (t_[i] <= t1_s)
    {
      latest_before = static_cast<int>(i);
    }
  }
  if (n > 0)
  {
    *gravity_drum = sum.normalized();
    return true;
  }
  if (latest_before >= 0)
  {
    *gravity_drum = g_[latest_before];
    return true;
  }
  return false;
}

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
