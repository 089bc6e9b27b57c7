// sim_demo: a test driver of the simulated machine, not part of the printer. It enables the
// winches, makes B trace a circle at the printing speed through /winch/command, and ends with
// a summary. It steers from /sim/truth (B and the drum radii), so that the estimators' rostests
// can watch a moving machine whatever their own state; the printer itself steers from
// /cdpr/state (velocity_controller), and the main job is demo.launch with sim_score.
//
// What it checks of the kinematics core: each /winch/state is paired with the /sim/truth of
// the plant step that produced its encoder readings (stamps within two steps, the motor angles
// equal to the encoder resolution; the driver stamps a SYNC with the simulated clock it last
// heard, which may lag the plant by a step; a state may also arrive before its truth). A state
// without such a truth, or whose truth was already used, is not checked. On each pair the
// certified FK of the plant's own free spans must find the plant's B (model agreement of the
// core's catenaries with the plant's independent chains, not an estimate from encoders), the
// core's pay-out of that state must match the plant's, and, when exactly one cable is slack
// in the plant, the FK's least loaded cable must be that one.
#include <cdpr_printer/SimTruth.h>
#include <cdpr_printer/WinchCommand.h>
#include <cdpr_printer/WinchState.h>
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <mutex>
#include <thread>

#include "cdpr_printer/core/thread_cpu_clock.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/kinematics.h"
#include "cdpr_printer/ros/parameters.h"

using namespace cdpr_printer;
namespace cros = cdpr_printer::ros_io;

namespace
{
class SimDemo
{
public:
  SimDemo(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh)
    : geometry_(cros::loadGeometryParam(pnh))
    , model_(core::KinematicsModel::fromGeometry(geometry_))
  {
    radius_m_ = cros::doubleParam(pnh, "circle_radius", 0.4, 0.05, 1.5);
    speed_m_s_ = cros::doubleParam(pnh, "speed", 0.03, 0.001, 0.2);
    laps_ = cros::doubleParam(pnh, "laps", 1.0, 0.05, 100.0);
    gain_per_s_ = cros::doubleParam(pnh, "position_gain", 1.0, 0.0, 20.0);
    ramp_s_ = cros::doubleParam(pnh, "ramp", 2.0, 0.0, 60.0);
    max_motor_rad_s_ = geometry_.motor.max_speed_rpm * 2.0 * M_PI / 60.0;
    // Two encoder counts: the drives report the count, the plant the exact angle.
    encoder_tolerance_rad_ = 2.0 * 2.0 * M_PI / geometry_.winch.encoder_counts_per_motor_turn;
    command_pub_ = nh.advertise<cdpr_printer::WinchCommand>("winch/command", 10);
    result_pub_ = pnh.advertise<diagnostic_msgs::DiagnosticStatus>("result", 1, true);
    // A late controller acts on the newest state, never on a backlog; every truth is kept
    // (its callback only stores it) so that each state can find the one of its plant step.
    truth_sub_ = nh.subscribe("sim/truth", 100, &SimDemo::onTruth, this,
                              ::ros::TransportHints().tcpNoDelay());
    state_sub_ = nh.subscribe("winch/state", 1, &SimDemo::onState, this,
                              ::ros::TransportHints().tcpNoDelay());
  }

  bool finished() const { return finished_; }

  void printSummary() const
  {
    const double n = std::max<long>(1, cycles_);
    const double tracked = std::max<long>(1, tracked_cycles_);
    std::printf(
        "\n=== cdpr_printer main job: simulated machine, circle r = %.2f m at %.1f cm/s ===\n",
        radius_m_, speed_m_s_ * 100.0);
    std::printf("simulated time            %8.1f s (%.1f s of wall clock, %.1fx)\n", sim_elapsed_s_,
                wall_elapsed_s_, wall_elapsed_s_ > 0 ? sim_elapsed_s_ / wall_elapsed_s_ : 0.0);
    std::printf("winch state cycles        %8ld (%.1f Hz in sim time)\n", states_,
                sim_elapsed_s_ > 0 ? states_ / sim_elapsed_s_ : 0.0);
    std::printf("path length               %8.2f m\n", path_length_m_);
    std::printf("tracking error (truth)    %8.1f mm RMS, %.1f mm max\n",
                1e3 * std::sqrt(sq_error_sum_ / tracked), 1e3 * max_error_m_);
    std::printf("states checked            %8ld paired with the truth of their plant step (%ld "
                "unpaired, %ld repeats dropped)\n",
                cycles_, unpaired_ + static_cast<long>(pending_.size()), repeats_);
    std::printf(
        "FK vs plant ground truth  %8.3f mm mean, %.3f mm max (FK of the plant's free spans)\n",
        1e3 * fk_error_sum_ / n, 1e3 * fk_error_max_);
    std::printf("pay-out core vs plant     %8.3f mm max\n", 1e3 * payout_error_max_);
    std::printf("FK certified              %8.1f %% (%ld of %ld), radius %.1e m max\n",
                100.0 * fk_certified_ / n, fk_certified_, cycles_, fk_radius_max_);
    std::printf("FK time                   %8.1f us mean, %.1f us max\n", fk_time_sum_us_ / n,
                fk_time_max_us_);
    std::printf("FK on the thread's CPU    %8.1f us mean, %.1f us max (the line above is wall clock)\n",
                fk_cpu_sum_us_ / n, fk_cpu_max_us_);
    std::printf("slack cable changes       %8d (plant), FK agreed on the slack cable %.1f %% "
                "(of %ld states with one slack cable)\n",
                slack_changes_, 100.0 * slack_agree_ / std::max<long>(1, single_slack_states_),
                single_slack_states_);
    std::printf("commands sent             %8ld, skipped (no certified FK) %ld\n", commands_,
                skipped_);
    if (!finished_)
    {
      std::printf(
          "run                       did not finish (no enabled winch state for too long)\n");
    }
    if (!stop_reason_.empty())
    {
      std::printf("run                       stopped by the winch driver: %s\n",
                  stop_reason_.c_str());
    }
    std::printf("result                    %s\n", passed() ? "PASS" : "FAIL");
  }

  /// The summary as a latched diagnostic status on ~result (for tests and bags).
  void publishResult() const
  {
    diagnostic_msgs::DiagnosticStatus status;
    status.name = "sim_demo";
    status.hardware_id = "simulated machine";
    status.level =
        passed() ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::ERROR;
    status.message = passed() ? "PASS" : (stop_reason_.empty() ? "FAIL" : "FAIL: " + stop_reason_);
    const double n = std::max<long>(1, cycles_);
    const double tracked = std::max<long>(1, tracked_cycles_);
    auto add = [&status](const std::string& key, double value)
    {
      diagnostic_msgs::KeyValue kv;
      kv.key = key;
      kv.value = std::to_string(value);
      status.values.push_back(kv);
    };
    add("simulated_s", sim_elapsed_s_);
    add("cycles", static_cast<double>(states_));
    add("checked_states", static_cast<double>(cycles_));
    add("path_length_m", path_length_m_);
    add("tracking_rms_m", std::sqrt(sq_error_sum_ / tracked));
    add("tracking_max_m", max_error_m_);
    add("fk_error_mean_m", fk_error_sum_ / n);
    add("fk_error_max_m", fk_error_max_);
    add("fk_certified_fraction", fk_certified_ / n);
    add("unpaired_states", static_cast<double>(unpaired_ + static_cast<long>(pending_.size())));
    add("repeated_truths", static_cast<double>(repeats_));
    add("payout_error_max_m", payout_error_max_);
    add("single_slack_states", static_cast<double>(single_slack_states_));
    add("slack_agreement_fraction",
        static_cast<double>(slack_agree_) / std::max<long>(1, single_slack_states_));
    add("fk_time_mean_us", fk_time_sum_us_ / n);
    add("fk_cpu_time_mean_us", fk_cpu_sum_us_ / n);
    add("fk_cpu_time_max_us", fk_cpu_max_us_);
    add("slack_changes", slack_changes_);
    add("skipped_commands", static_cast<double>(skipped_));
    result_pub_.publish(status);
  }

  bool passed() const
  {
    // The controller's goal is an error below 5 cm; the kinematics must agree with the
    // independent plant model well below a millimetre and certify every state.
    return finished_ && stop_reason_.empty() && cycles_ > 0 && max_error_m_ < 0.05 &&
           fk_error_max_ < 1e-3 && fk_certified_ == cycles_ && skipped_ == 0 &&
           payout_error_max_ < 1e-3 && slack_agree_ == single_slack_states_;
  }

  void stop()
  {
    cdpr_printer::WinchCommand command;
    command.header.stamp = ::ros::Time::now();
    command.enable = false;
    command_pub_.publish(command);
    std_srvs::Trigger disable;
    ::ros::service::call("winch/disable", disable);
  }

private:
  void onTruth(const cdpr_printer::SimTruth::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (have_truth_ && msg->slack_cable != truth_.slack_cable)
    {
      ++slack_changes_;
    }
    truth_ = *msg;
    have_truth_ = true;
    recent_truths_.push_back(msg);
    while (recent_truths_.size() > kRecentTruths)
    {
      recent_truths_.pop_front();
    }
    // States that came before the truth of their plant step.
    for (auto it = pending_.begin(); it != pending_.end();)
    {
      if (matches(*it, *msg))
      {
        it = pending_.erase(it);
        pair(msg);
      }
      else
      {
        ++it;
      }
    }
  }

  /// Whether `truth` is the plant step behind `state`'s encoder readings.
  bool matches(const cdpr_printer::WinchState& state, const cdpr_printer::SimTruth& truth) const
  {
    if (std::abs((truth.header.stamp - state.header.stamp).toSec()) > kPairWindow_s ||
        state.drives.size() < static_cast<std::size_t>(core::kNumCables))
    {
      return false;
    }
    for (int i = 0; i < core::kNumCables; ++i)
    {
      if (std::abs(state.drives[i].motor_angle_rad - truth.motor_angle_rad[i]) >
          encoder_tolerance_rad_)
      {
        return false;
      }
    }
    return true;
  }

  void pair(const cdpr_printer::SimTruth::ConstPtr& truth)
  {
    if (truth->header.stamp == last_paired_stamp_)
    {
      ++repeats_;
      return;
    }
    last_paired_stamp_ = truth->header.stamp;
    checkKinematics(*truth);
  }

  /// The newest received truth of the plant step behind `state`'s encoder readings, or null.
  cdpr_printer::SimTruth::ConstPtr truthOf(const cdpr_printer::WinchState& state) const
  {
    for (auto it = recent_truths_.rbegin(); it != recent_truths_.rend(); ++it)
    {
      if (matches(state, **it))
      {
        return *it;
      }
    }
    return nullptr;
  }

  /// The kinematics checks on the plant state of one /winch/state.
  void checkKinematics(const cdpr_printer::SimTruth& truth)
  {
    const Eigen::Vector3d b_truth(truth.b.x, truth.b.y, truth.b.z);
    core::CableArray l0{};
    for (int i = 0; i < core::kNumCables; ++i)
    {
      l0[i] = truth.free_length_m[i];
    }
    const auto fk_start = std::chrono::steady_clock::now();
    const double fk_cpu_start_us = core::threadCpuNowUs();
    const core::FkResult fk = have_fk_state_
                                  ? core::solveFk(model_, l0, truth.load_mass_kg, fk_state_)
                                  : core::solveFkFromPose(model_, l0, truth.load_mass_kg, b_truth);
    const double fk_us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - fk_start)
            .count();
    const double fk_cpu_us = core::threadCpuNowUs() - fk_cpu_start_us;
    ++cycles_;
    fk_cpu_sum_us_ += fk_cpu_us;
    fk_cpu_max_us_ = std::max(fk_cpu_max_us_, fk_cpu_us);
    fk_time_sum_us_ += fk_us;
    fk_time_max_us_ = std::max(fk_time_max_us_, fk_us);
    const double fk_error = (fk.state.b_m - b_truth).norm();
    fk_error_sum_ += fk_error;
    fk_error_max_ = std::max(fk_error_max_, fk_error);
    if (fk.certificate.certified)
    {
      ++fk_certified_;
      fk_radius_max_ = std::max(fk_radius_max_, fk.certificate.radius_m);
    }
    last_fk_ok_ = fk.ok();
    if (!fk.ok())
    {
      ROS_WARN_THROTTLE(1.0, "sim_demo: FK %s (%s)", core::toString(fk.status), fk.message);
      return;
    }
    fk_state_ = fk.state;
    have_fk_state_ = true;
    int slack_count = 0;
    int slack_cable = -1;
    for (int i = 0; i < core::kNumCables; ++i)
    {
      const core::CableState c =
          core::cableStateFromForces(model_, i, fk.state.fx_n[i], fk.state.fz_n[i], l0[i]);
      payout_error_max_ = std::max(payout_error_max_, std::abs(c.payout_m - truth.payout_m[i]));
      if (truth.slack[i])
      {
        ++slack_count;
        slack_cable = i;
      }
    }
    // With all four taut (a hand-over) the least loaded cable is not a slack cable: not counted.
    if (slack_count == 1)
    {
      ++single_slack_states_;
      slack_agree_ += fk.slack_cable == slack_cable ? 1 : 0;
    }
  }

  void onState(const cdpr_printer::WinchState::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!have_truth_ || finished_)
    {
      return;
    }
    if (started_ && msg->safety == cdpr_printer::WinchState::SAFETY_STOPPED)
    {
      // The driver stopped the machine: the run ends here, as a failure.
      stop_reason_ = msg->stop_reason;
      sim_elapsed_s_ = msg->header.stamp.toSec() - t0_;
      wall_elapsed_s_ = (::ros::WallTime::now() - wall0_).toSec();
      finished_ = true;
      return;
    }
    if (msg->safety != cdpr_printer::WinchState::SAFETY_ENABLED)
    {
      if (!enable_requested_ && msg->safety == cdpr_printer::WinchState::SAFETY_READY)
      {
        enable_requested_ = true;
        // Not from this callback: the service call waits for the driver's answer.
        std::thread(
            []
            {
              std_srvs::Trigger enable;
              ::ros::service::call("winch/enable", enable);
            })
            .detach();
      }
      return;
    }
    const Eigen::Vector3d b_truth(truth_.b.x, truth_.b.y, truth_.b.z);
    const double t = msg->header.stamp.toSec();
    ++states_;
    if (!started_)
    {
      started_ = true;
      t0_ = t;
      wall0_ = ::ros::WallTime::now();
      centre_ = b_truth - Eigen::Vector3d(radius_m_, 0.0, 0.0);
      previous_b_ = b_truth;
      fk_state_.b_m = b_truth;
      have_fk_state_ = false;
    }
    const double tau = t - t0_;
    // Arc length with a linear speed ramp at both ends of the run.
    const double total_s = laps_ * 2.0 * M_PI * radius_m_;
    const double cruise_time = total_s / speed_m_s_ - ramp_s_;
    const double end_time = cruise_time + 2.0 * ramp_s_;
    if (tau >= end_time + 1.0)
    {
      finished_ = true;
      sim_elapsed_s_ = tau;
      wall_elapsed_s_ = (::ros::WallTime::now() - wall0_).toSec();
      return;
    }
    double s = 0.0;
    double v = 0.0;
    if (tau < ramp_s_)
    {
      v = speed_m_s_ * tau / ramp_s_;
      s = 0.5 * v * tau;
    }
    else if (tau < ramp_s_ + cruise_time)
    {
      v = speed_m_s_;
      s = 0.5 * speed_m_s_ * ramp_s_ + speed_m_s_ * (tau - ramp_s_);
    }
    else if (tau < end_time)
    {
      const double left = end_time - tau;
      v = speed_m_s_ * left / ramp_s_;
      s = total_s - 0.5 * v * left;
    }
    else
    {
      s = total_s;
    }
    const double angle = s / radius_m_;
    const Eigen::Vector3d p_ref =
        centre_ + radius_m_ * Eigen::Vector3d(std::cos(angle), std::sin(angle), 0.0);
    const Eigen::Vector3d v_ref = v * Eigen::Vector3d(-std::sin(angle), std::cos(angle), 0.0);

    const cdpr_printer::SimTruth::ConstPtr paired = truthOf(*msg);
    if (paired)
    {
      pair(paired);
    }
    else
    {
      // Its truth may still be on the way (the plant thread runs behind the bus thread).
      pending_.push_back(*msg);
      if (pending_.size() > kMaxPending)
      {
        pending_.pop_front();
        ++unpaired_;
      }
    }

    const double error = (p_ref - b_truth).norm();
    if (tau > ramp_s_)
    {
      sq_error_sum_ += error * error;
      max_error_m_ = std::max(max_error_m_, error);
      ++tracked_cycles_;
    }
    path_length_m_ += (b_truth - previous_b_).norm();
    previous_b_ = b_truth;

    cdpr_printer::WinchCommand command;
    command.header.stamp = msg->header.stamp;
    command.enable = true;
    if (!have_fk_state_ || !last_fk_ok_)
    {
      // No certified state: hold still rather than command from a doubtful Jacobian.
      ++skipped_;
      command_pub_.publish(command);
      return;
    }
    Eigen::Vector3d velocity = v_ref + gain_per_s_ * (p_ref - b_truth);
    if (velocity.norm() > 0.1)
    {
      velocity *= 0.1 / velocity.norm();
    }
    const Eigen::Matrix<double, core::kNumCables, 3> jinv =
        core::inverseJacobian(model_, fk_state_);
    const Eigen::Matrix<double, core::kNumCables, 1> l0_rate = jinv * velocity;
    for (int i = 0; i < core::kNumCables; ++i)
    {
      // Positive motor speed pays cable out; drum radius from the plant (ground truth).
      const double motor = l0_rate[i] / (truth_.drum_radius_m[i] * geometry_.winch.reduction);
      command.motor_velocity_rad_s[i] =
          std::max(-max_motor_rad_s_, std::min(max_motor_rad_s_, motor));
    }
    command_pub_.publish(command);
    ++commands_;
  }

  core::Geometry geometry_;
  core::KinematicsModel model_;
  double radius_m_, speed_m_s_, laps_, gain_per_s_, ramp_s_, max_motor_rad_s_;
  double encoder_tolerance_rad_ = 0.0;
  ::ros::Publisher command_pub_, result_pub_;
  ::ros::Subscriber truth_sub_, state_sub_;
  std::mutex mutex_;
  cdpr_printer::SimTruth truth_;
  bool have_truth_ = false;
  bool enable_requested_ = false;
  bool started_ = false;
  std::atomic<bool> finished_{false};
  double t0_ = 0.0;
  ::ros::WallTime wall0_;
  Eigen::Vector3d centre_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d previous_b_ = Eigen::Vector3d::Zero();
  core::RobotState fk_state_;
  bool have_fk_state_ = false;

  long cycles_ = 0, tracked_cycles_ = 0, commands_ = 0, skipped_ = 0, fk_certified_ = 0;
  double fk_cpu_sum_us_ = 0.0, fk_cpu_max_us_ = 0.0;
  double fk_time_sum_us_ = 0.0, fk_time_max_us_ = 0.0, fk_error_sum_ = 0.0, fk_error_max_ = 0.0;
  double fk_radius_max_ = 0.0, sq_error_sum_ = 0.0, max_error_m_ = 0.0, path_length_m_ = 0.0;
  double sim_elapsed_s_ = 0.0, wall_elapsed_s_ = 0.0;
  int slack_changes_ = 0;
  std::string stop_reason_;
  long slack_agree_ = 0, single_slack_states_ = 0, unpaired_ = 0, repeats_ = 0, states_ = 0;
  double payout_error_max_ = 0.0;
  bool last_fk_ok_ = false;
  // Truths of the last 0.64 s of simulated time; a state's own is at most a few steps old.
  static constexpr std::size_t kRecentTruths = 64;
  static constexpr double kPairWindow_s = 0.025;
  std::deque<cdpr_printer::SimTruth::ConstPtr> recent_truths_;
  static constexpr std::size_t kMaxPending = 8;
  std::deque<cdpr_printer::WinchState> pending_;
  ::ros::Time last_paired_stamp_;
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "sim_demo");
  ::ros::NodeHandle nh;
  ::ros::NodeHandle pnh("~");
  try
  {
    SimDemo demo(nh, pnh);
    ::ros::AsyncSpinner spinner(2);
    spinner.start();
    const double timeout_s = cros::doubleParam(pnh, "wall_timeout", 600.0, 1.0, 1e5);
    const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(timeout_s);
    while (::ros::ok() && !demo.finished() && ::ros::WallTime::now() < deadline)
    {
      ::ros::WallDuration(0.05).sleep();
    }
    demo.stop();
    demo.printSummary();
    std::fflush(stdout);
    demo.publishResult();
    // Let the latched result reach its subscribers before the node goes away.
    const double linger_s = cros::doubleParam(pnh, "linger", 0.5, 0.0, 60.0);
    ::ros::WallDuration(linger_s).sleep();
    spinner.stop();
    return demo.passed() ? 0 : 2;
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("sim_demo: %s", e.what());
    return 1;
  }
}
