// Shared by the lidar estimators' rostests (test code only): /sim/truth recorded by stamp
// for scoring, a stand-in for the encoder-driven /cdpr/state (truth's B, what the kinematics
// node will publish), and the test's own steering of B through /winch/command (truth-based,
// like sim_demo: a test, not a steering node).
#ifndef CDPR_PRINTER_TEST_ROSTEST_WALL_LOCALIZER_FIXTURE_H
#define CDPR_PRINTER_TEST_ROSTEST_WALL_LOCALIZER_FIXTURE_H

#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/InjectFault.h>
#include <cdpr_printer/SimTruth.h>
#include <cdpr_printer/WinchCommand.h>
#include <cdpr_printer/WinchState.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <deque>
#include <mutex>
#include <string>

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/kinematics.h"

namespace cdpr_test
{
using namespace cdpr_printer;

class SimFixture
{
public:
  explicit SimFixture(::ros::NodeHandle& nh)
    : geometry_(core::loadGeometryFile(core::defaultGeometryPath()))
    , model_(core::KinematicsModel::fromGeometry(geometry_))
  {
    truth_sub_ = nh.subscribe("/sim/truth", 2000, &SimFixture::onTruth, this);
    winch_sub_ = nh.subscribe("/winch/state", 10, &SimFixture::onWinch, this);
    state_pub_ = nh.advertise<cdpr_printer::CdprState>("/cdpr/state", 100);
    command_pub_ = nh.advertise<cdpr_printer::WinchCommand>("/winch/command", 10);
  }

  // The spinner's threads outlive the fixture: no callback may run on into a destroyed
  // publisher (roscpp asserts; the test binary died before writing its results).
  ~SimFixture()
  {
    truth_sub_.shutdown();
    winch_sub_.shutdown();
    std::lock_guard<std::mutex> lock(callback_mutex_);
    alive_ = false;
  }

  /// Truth at time t (nearest sample); false when not recorded.
  bool truthAt(double t, cdpr_printer::SimTruth* out)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (truths_.empty() || t < truths_.front().header.stamp.toSec() - 0.02 ||
        t > truths_.back().header.stamp.toSec() + 0.02)
    {
      return false;
    }
    auto it = std::lower_bound(truths_.begin(), truths_.end(), t,
                               [](const cdpr_printer::SimTruth& s, double x)
                               { return s.header.stamp.toSec() < x; });
    if (it == truths_.end())
    {
      --it;
    }
    *out = *it;
    return true;
  }
  cdpr_printer::SimTruth latest()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return truths_.empty() ? cdpr_printer::SimTruth() : truths_.back();
  }
  bool haveTruth()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return !truths_.empty();
  }
  uint8_t winchSafety()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return winch_safety_;
  }

  static double yawOf(const cdpr_printer::SimTruth& t)
  {
    const Eigen::Quaterniond q(t.drum_orientation.w, t.drum_orientation.x, t.drum_orientation.y,
                               t.drum_orientation.z);
    const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
    return std::atan2(x.y(), x.x());
  }

  /// Steering: B towards `target` at `speed` (m/s) from now on (nullptr: hold still).
  void steer(const Eigen::Vector3d* target, double speed)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    steering_ = target != nullptr;
    if (target)
    {
      target_ = *target;
    }
    speed_ = speed;
  }

private:
  void onTruth(const cdpr_printer::SimTruth::ConstPtr& m)
  {
    std::lock_guard<std::mutex> alive(callback_mutex_);
    if (!alive_)
    {
      return;
    }
    bool steer = false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      truths_.push_back(*m);
      while (truths_.size() > 6000)
      {
        truths_.pop_front();
      }
      steer = steering_;
    }
    // The encoder-driven state of B, as the kinematics node would give it.
    cdpr_printer::CdprState s;
    s.header = m->header;
    s.valid = true;
    s.b = m->b;
    state_pub_.publish(s);
    if (steer)
    {
      command(*m);
    }
  }

  void onWinch(const cdpr_printer::WinchState::ConstPtr& m)
  {
    std::lock_guard<std::mutex> alive(callback_mutex_);
    if (!alive_)
    {
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    winch_safety_ = m->safety;
  }

  void command(const cdpr_printer::SimTruth& t)
  {
    core::CableArray l0{};
    for (int i = 0; i < core::kNumCables; ++i)
    {
      l0[i] = t.free_length_m[i];
    }
    const Eigen::Vector3d b(t.b.x, t.b.y, t.b.z);
    const core::FkResult fk = have_fk_ ? core::solveFk(model_, l0, t.load_mass_kg, fk_state_)
                                       : core::solveFkFromPose(model_, l0, t.load_mass_kg, b);
    cdpr_printer::WinchCommand c;
    c.header.stamp = t.header.stamp;
    c.enable = true;
    if (fk.ok())
    {
      fk_state_ = fk.state;
      have_fk_ = true;
      Eigen::Vector3d target;
      double speed;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        target = target_;
        speed = speed_;
      }
      const Eigen::Vector3d to = target - b;
      // At `speed` along the way, slowing down over the last 2 cm.
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      if (to.norm() > 1e-6)
      {
        v = to / to.norm() * std::min(speed, 1.5 * to.norm());
      }
      const auto rate = core::inverseJacobian(model_, fk.state) * v;
      for (int i = 0; i < core::kNumCables; ++i)
      {
        c.motor_velocity_rad_s[i] = rate[i] / (t.drum_radius_m[i] * geometry_.winch.reduction);
      }
    }
    command_pub_.publish(c);
  }

  core::Geometry geometry_;
  core::KinematicsModel model_;
  std::mutex mutex_;
  std::mutex callback_mutex_;  // held by a callback from start to end
  bool alive_ = true;
  std::deque<cdpr_printer::SimTruth> truths_;
  uint8_t winch_safety_ = 0;
  bool steering_ = false, have_fk_ = false;
  core::RobotState fk_state_;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();
  double speed_ = 0.0;
  ::ros::Subscriber truth_sub_, winch_sub_;
  ::ros::Publisher state_pub_, command_pub_;
};

inline bool waitWall(const std::function<bool()>& condition, double wall_timeout_s)
{
  const ::ros::WallTime end = ::ros::WallTime::now() + ::ros::WallDuration(wall_timeout_s);
  while (::ros::ok() && ::ros::WallTime::now() < end)
  {
    if (condition())
    {
      return true;
    }
    ::ros::WallDuration(0.005).sleep();
  }
  return false;
}

/// Waits `sim_s` of simulated time (false on a wall-clock timeout).
inline bool waitSim(double sim_s, double wall_timeout_s = 30.0)
{
  const ::ros::Time end = ::ros::Time::now() + ::ros::Duration(sim_s);
  return waitWall([&] { return ::ros::Time::now() >= end; }, wall_timeout_s);
}

inline bool injectFault(const std::string& fault, const std::string& target, bool clear)
{
  cdpr_printer::InjectFault srv;
  srv.request.fault = fault;
  srv.request.target = target;
  srv.request.clear = clear;
  return ::ros::service::call("/sim/inject_fault", srv) && srv.response.success;
}

}  // namespace cdpr_test

#endif  // CDPR_PRINTER_TEST_ROSTEST_WALL_LOCALIZER_FIXTURE_H
