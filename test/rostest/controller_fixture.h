// What the controller rostests watch of the whole printer (sim.launch): every controller
// status, winch command, winch state, light barrier message, estimated state and truth, in
// the order this node received them, with the simulated time of their reception; waiting
// with generous wall-clock timeouts (the machine is shared), and fault injection.
#ifndef CDPR_PRINTER_TEST_ROSTEST_CONTROLLER_FIXTURE_H
#define CDPR_PRINTER_TEST_ROSTEST_CONTROLLER_FIXTURE_H

#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <cdpr_printer/InjectFault.h>
#include <cdpr_printer/SimTruth.h>
#include <cdpr_printer/WinchCommand.h>
#include <cdpr_printer/WinchState.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <std_msgs/Bool.h>

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace test
{
template <typename M>
struct Received
{
  double t_s;      // simulated time when this node received it
  uint64_t order;  // reception order over every topic watched
  typename M::ConstPtr msg;
};

class ControllerWatch
{
public:
  ControllerWatch()
  {
    const auto hints = ::ros::TransportHints().tcpNoDelay();
    subs_.push_back(nh_.subscribe<ControllerStatus>(
        "/cdpr/controller_status", 1000, [this](const ControllerStatus::ConstPtr& m) { add(status_, m); },
        ::ros::VoidConstPtr(), hints));
    subs_.push_back(nh_.subscribe<WinchCommand>(
        "/winch/command", 1000, [this](const WinchCommand::ConstPtr& m) { add(commands_, m); },
        ::ros::VoidConstPtr(), hints));
    subs_.push_back(nh_.subscribe<WinchState>(
        "/winch/state", 1000, [this](const WinchState::ConstPtr& m) { add(winch_, m); },
        ::ros::VoidConstPtr(), hints));
    subs_.push_back(nh_.subscribe<std_msgs::Bool>(
        "/safety/light_barrier", 1000, [this](const std_msgs::Bool::ConstPtr& m) { add(barrier_, m); },
        ::ros::VoidConstPtr(), hints));
    subs_.push_back(nh_.subscribe<CdprState>(
        "/cdpr/state", 1000, [this](const CdprState::ConstPtr& m) { add(states_, m); },
        ::ros::VoidConstPtr(), hints));
    subs_.push_back(nh_.subscribe<SimTruth>(
        "/sim/truth", 1000, [this](const SimTruth::ConstPtr& m) { add(truth_, m); },
        ::ros::VoidConstPtr(), hints));
    // One thread: the callbacks run in the order the messages came in.
    spinner_ = std::make_unique<::ros::AsyncSpinner>(1);
    spinner_->start();
  }

  ~ControllerWatch()
  {
    // No callback may run on the logs while they go.
    spinner_->stop();
    for (auto& sub : subs_)
    {
      sub.shutdown();
    }
  }
  ControllerWatch(const ControllerWatch&) = delete;
  ControllerWatch& operator=(const ControllerWatch&) = delete;

  /// Polls `done` every 20 ms of wall clock until it holds or `wall_timeout_s` has passed.
  bool waitUntil(const std::function<bool()>& done, double wall_timeout_s) const
  {
    const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(wall_timeout_s);
    while (::ros::ok() && ::ros::WallTime::now() < deadline)
    {
      if (done())
      {
        return true;
      }
      ::ros::WallDuration(0.02).sleep();
    }
    return done();
  }

  /// Waits until simulated time has advanced by `sim_s` (false after `wall_timeout_s`).
  bool waitSim(double sim_s, double wall_timeout_s) const
  {
    const double until = ::ros::Time::now().toSec() + sim_s;
    return waitUntil([until] { return ::ros::Time::now().toSec() >= until; }, wall_timeout_s);
  }

  ControllerStatus::ConstPtr lastStatus() const { return last(status_); }
  WinchState::ConstPtr lastWinch() const { return last(winch_); }
  CdprState::ConstPtr lastState() const { return last(states_); }
  SimTruth::ConstPtr lastTruth() const { return last(truth_); }

  /// Copies of the logs (the spinner goes on appending to the originals).
  std::vector<Received<ControllerStatus>> statuses() const { return copy(status_); }
  std::vector<Received<WinchCommand>> commands() const { return copy(commands_); }
  std::vector<Received<WinchState>> winchStates() const { return copy(winch_); }
  std::vector<Received<std_msgs::Bool>> barrier() const { return copy(barrier_); }
  std::vector<Received<CdprState>> states() const { return copy(states_); }
  std::vector<Received<SimTruth>> truth() const { return copy(truth_); }

  /// Waits until the controller prints (the estimators up, the pose confirmed, the start
  /// point reached), for `more_sim_s` of simulated time, then until it prints again: on a
  /// loaded machine the 10 ms chain can run late enough for a stale-state stop, from which
  /// the controller resumes by itself.
  ::testing::AssertionResult waitForPrinting(double more_sim_s, double wall_timeout_s) const
  {
    const auto printing = [this]
    {
      const auto s = lastStatus();
      return s && s->phase == ControllerStatus::PHASE_PRINTING;
    };
    if (!waitUntil(printing, wall_timeout_s) || !waitSim(more_sim_s, wall_timeout_s) ||
        !waitUntil(printing, wall_timeout_s))
    {
      const auto s = lastStatus();
      return ::testing::AssertionFailure()
             << "not printing after " << wall_timeout_s << " s of wall clock: "
             << (s ? s->state + " / " + s->stop_reason + " / " + s->stop_text : std::string("no status"));
    }
    return ::testing::AssertionSuccess();
  }

  /// sim/inject_fault; the service's answer when it refuses.
  ::testing::AssertionResult inject(const std::string& fault, const std::string& target,
                                    double duration_s, bool clear) const
  {
    InjectFault srv;
    srv.request.fault = fault;
    srv.request.target = target;
    srv.request.duration_s = duration_s;
    srv.request.clear = clear;
    if (!::ros::service::waitForService("/sim/inject_fault", ::ros::Duration(30.0)))
    {
      return ::testing::AssertionFailure() << "no /sim/inject_fault";
    }
    if (!::ros::service::call("/sim/inject_fault", srv) || !srv.response.success)
    {
      return ::testing::AssertionFailure() << fault << ": " << srv.response.message;
    }
    return ::testing::AssertionSuccess();
  }

  static double maxAbsMotorSpeed(const WinchState& w)
  {
    double v = 0.0;
    for (const auto& d : w.drives)
    {
      v = std::max(v, std::fabs(d.motor_velocity_rad_s));
    }
    return v;
  }
  static bool nonZero(const WinchCommand& c)
  {
    bool any = c.enable;
    for (double v : c.motor_velocity_rad_s)
    {
      any = any || v != 0.0;
    }
    return any;
  }

private:
  template <typename M>
  void add(std::vector<Received<M>>& log, const typename M::ConstPtr& m)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    log.push_back({::ros::Time::now().toSec(), received_++, m});
  }
  template <typename M>
  typename M::ConstPtr last(const std::vector<Received<M>>& log) const
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return log.empty() ? nullptr : log.back().msg;
  }
  template <typename M>
  std::vector<Received<M>> copy(const std::vector<Received<M>>& log) const
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return log;
  }

  ::ros::NodeHandle nh_;
  std::vector<::ros::Subscriber> subs_;
  std::unique_ptr<::ros::AsyncSpinner> spinner_;
  mutable std::mutex mutex_;
  uint64_t received_ = 0;
  std::vector<Received<ControllerStatus>> status_;
  std::vector<Received<WinchCommand>> commands_;
  std::vector<Received<WinchState>> winch_;
  std::vector<Received<std_msgs::Bool>> barrier_;
  std::vector<Received<CdprState>> states_;
  std::vector<Received<SimTruth>> truth_;
};

}  // namespace test
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TEST_ROSTEST_CONTROLLER_FIXTURE_H
