#include "cdpr_printer/estimation/gravity_history.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
GravityHistory::GravityHistory(std::size_t capacity)
  : samples_(std::max<std::size_t>(capacity, 2))
{
}

bool GravityHistory::add(double t_s, const Eigen::Vector3d& gravity_drum)
{
  const double norm = gravity_drum.norm();
  if (!std::isfinite(t_s) || !gravity_drum.allFinite() || !(norm > 1e-9))
  {
    return false;
  }
  if (!samples_.empty() && t_s < samples_.newest().t_s)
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
  samples_.push(Sample{t_s, levelled_ ? Eigen::Vector3d(levelling_ * unit) : unit});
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
  const Sample* latest_before = nullptr;
  for (std::size_t k = 0; k < samples_.size(); ++k)
  {
    const Sample& s = samples_[k];
    if (s.t_s >= t0_s && s.t_s <= t1_s)
    {
      sum += s.gravity_drum;
      ++n;
    }
    if (s.t_s <= t1_s)
    {
      latest_before = &s;
    }
  }
  if (n > 0)
  {
    *gravity_drum = sum.normalized();
    return true;
  }
  if (latest_before)
  {
    *gravity_drum = latest_before->gravity_drum;
    return true;
  }
  return false;
}

}  // namespace estimation
}  // namespace cdpr_printer
