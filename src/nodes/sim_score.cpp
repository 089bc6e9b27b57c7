// sim_score: the main job's referee on the simulated machine. It scores the print against the
// simulator's ground truth (referee::RunScorer), ends the run when the controller has finished
// (or when machine time has stood still for stall_timeout wall seconds), prints the summary
// with the pace the winch driver reports (its "pace" diagnostics) and exits 0 on PASS. It
// steers nothing.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <cdpr_printer/HeightEstimate.h>
#include <cdpr_printer/SimTruth.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <ros/ros.h>

#include <atomic>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>

#include "cdpr_printer/referee/run_scorer.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"
#include "cdpr_printer/ros/control_conversions.h"
#include "cdpr_printer/ros/parameters.h"

using namespace cdpr_printer;
namespace cros = cdpr_printer::ros_io;

namespace
{
class SimScore
{
public:
  SimScore(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh)
    : geometry_(cros::loadGeometryParam(pnh))
    , trajectory_config_(control::loadTrajectoryFile(
          cros::stringParam(pnh, "trajectory", core::configPath("trajectories/default.yaml")),
          geometry_, relaxed(pnh)))
    , trajectory_(trajectory_config_.points)
    , scorer_(core::KinematicsModel::fromGeometry(geometry_), trajectory_,
              trajectory_config_.speed_m_s)
  {
    const auto fast = ::ros::TransportHints().tcpNoDelay();
    subs_.push_back(nh.subscribe("sim/truth", 200, &SimScore::onTruth, this, fast));
    subs_.push_back(nh.subscribe("cdpr/state", 200, &SimScore::onState, this, fast));
    subs_.push_back(nh.subscribe("cdpr/lidar_pose", 20, &SimScore::onPose, this));
    subs_.push_back(nh.subscribe("cdpr/lidar_height", 20, &SimScore::onHeight, this));
    subs_.push_back(nh.subscribe("cdpr/controller_status", 200, &SimScore::onStatus, this));
    subs_.push_back(nh.subscribe("/diagnostics", 50, &SimScore::onDiagnostics, this));
    result_pub_ = pnh.advertise<diagnostic_msgs::DiagnosticStatus>("result", 1, true);
    wall0_ = ::ros::WallTime::now();
    // The controller's count (its `layers`, else the file's) until its status says it.
    const int layers = static_cast<int>(cros::doubleParam(pnh, "layers", 0, 0, 100000));
    layers_ = layers > 0 ? layers : trajectory_config_.layers;
    scorer_.setLayers(0, layers_);
  }

  bool finished() const { return finished_; }

  void report()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const double sim_s = t0_ >= 0.0 ? last_s_ - t0_ : 0.0;
    std::printf("\n%s%s",
                referee::mainJobHeader(trajectory_config_.name, layers_, trajectory_config_.layers).c_str(),
                scorer_.summary(sim_s, (::ros::WallTime::now() - wall0_).toSec()).c_str());
    printPace();
    if (!finished_)
    {
      std::printf("run                         did not finish (%s)\n", last_state_.c_str());
    }
    std::fflush(stdout);
    diagnostic_msgs::DiagnosticStatus status;
    status.name = "sim_score";
    status.level = passed() ? diagnostic_msgs::DiagnosticStatus::OK : diagnostic_msgs::DiagnosticStatus::ERROR;
    status.message = passed() ? "PASS" : "FAIL";
    for (const auto& kv : scorer_.values())
    {
      diagnostic_msgs::KeyValue v;
      v.key = kv.first;
      v.value = std::to_string(kv.second);
      status.values.push_back(v);
    }
    result_pub_.publish(status);
  }
  bool passed() const { return finished_ && scorer_.passed(); }
  /// Wall seconds since machine time last moved (the simulator's truth stamps).
  double stalledS() const
  {
    std::lock_guard<std::mutex> lock(mutex_);
    return (::ros::WallTime::now() - last_progress_wall_).toSec();
  }
  void setLastState(const std::string& text)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    last_state_ = text;
  }

private:
  static control::TrajectoryChecks relaxed(const ::ros::NodeHandle& pnh)
  {
    control::TrajectoryChecks checks;
    checks.min_self_intersections = static_cast<int>(
        cros::doubleParam(pnh, "min_self_intersections", checks.min_self_intersections, 0, 1000));
    return checks;
  }
  void onTruth(const SimTruth::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    scorer_.addTruth(cros::toTruthSample(*msg));
    if (msg->header.stamp.toSec() > last_s_)
    {
      last_progress_wall_ = ::ros::WallTime::now();
    }
    last_s_ = msg->header.stamp.toSec();
    if (t0_ < 0.0)
    {
      t0_ = last_s_;
    }
  }
  /// The winch driver's pace of the simulated machine: two summary lines (none when the
  /// driver is not paced).
  void printPace() const
  {
    auto value = [this](const std::string& key) -> std::string
    {
      const auto it = pace_.find(key);
      return it == pace_.end() ? std::string("?") : it->second;
    };
    if (pace_.empty())
    {
      std::printf("real-time factor            not reported (the winch driver is not paced)\n");
      return;
    }
    const std::string lowest = value("real-time factor lowest (10 s)");
    std::printf("real-time factor            %sx mean, %s lowest over 10 s windows\n",
                value("real-time factor mean").c_str(),
                lowest.rfind('-', 0) == 0 ? "no window done:" : (lowest + "x").c_str());
    std::string each, gone;
    for (const auto& kv : pace_)
    {
      const std::string prefix = "waited for ";
      if (kv.first.rfind(prefix, 0) == 0 && kv.first != "waited for consumers (s)")
      {
        const std::string name = kv.first.substr(prefix.size(), kv.first.size() - prefix.size() - 4);
        each += (each.empty() ? "" : ", ") + name + " " + kv.second + " s";
        gone += (gone.empty() ? "" : ", ") + name + " " + value("given up " + name);
      }
    }
    std::printf("waited for consumers        %s s wall (longest %s s; %s); given up: %s\n",
                value("waited for consumers (s)").c_str(), value("longest wait (s)").c_str(),
                each.c_str(), gone.c_str());
  }
  void onDiagnostics(const diagnostic_msgs::DiagnosticArray::ConstPtr& msg)
  {
    for (const auto& status : msg->status)
    {
      const std::string suffix = ": pace";
      if (status.name.size() > suffix.size() &&
          status.name.compare(status.name.size() - suffix.size(), suffix.size(), suffix) == 0)
      {
        std::lock_guard<std::mutex> lock(mutex_);
        for (const auto& kv : status.values)
        {
          pace_[kv.key] = kv.value;
        }
      }
    }
  }
  void onState(const CdprState::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    scorer_.addEstimate(cros::toEstimateSample(*msg));
  }
  void onPose(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    scorer_.addLidarFix(msg->header.stamp.toSec(), msg->pose.pose.position.x,
                        msg->pose.pose.position.y, cros::drumYaw(msg->pose.pose.orientation));
  }
  void onHeight(const HeightEstimate::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (msg->valid)
    {
      scorer_.addHeightFix(msg->header.stamp.toSec(), msg->height_m);
    }
  }
  void onStatus(const ControllerStatus::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool printing = msg->phase == ControllerStatus::PHASE_PRINTING;
    scorer_.setPrinting(printing, printing && msg->speed_m_s >= trajectory_config_.speed_m_s * 0.999);
    if (!msg->stop_reason.empty() && msg->stop_reason != last_stop_)
    {
      scorer_.addStop(msg->stop_reason);
    }
    last_stop_ = msg->stop_reason;
    layers_ = msg->layers;
    scorer_.setLayer(msg->layer);
    const int done = msg->phase == ControllerStatus::PHASE_FINISHED ? msg->layers : std::max(0, msg->layer - 1);
    scorer_.setLayers(done, msg->layers);
    last_state_ = msg->state;
    if (msg->phase == ControllerStatus::PHASE_FINISHED)
    {
      finished_ = true;
    }
  }

  core::Geometry geometry_;
  control::TrajectoryConfig trajectory_config_;
  control::Trajectory trajectory_;
  referee::RunScorer scorer_;
  mutable std::mutex mutex_;
  std::vector<::ros::Subscriber> subs_;
  std::map<std::string, std::string> pace_;
  ::ros::WallTime last_progress_wall_ = ::ros::WallTime::now();
  ::ros::Publisher result_pub_;
  ::ros::WallTime wall0_;
  double t0_ = -1.0, last_s_ = 0.0;
  std::string last_stop_, last_state_ = "no controller status";
  int layers_ = 0;
  std::atomic<bool> finished_{false};
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "sim_score");
  ::ros::NodeHandle nh, pnh("~");
  try
  {
    SimScore score(nh, pnh);
    ::ros::AsyncSpinner spinner(2);
    spinner.start();
    // A slow but healthy run goes on; one whose machine time stands still does not.
    const double stall_s = cros::doubleParam(pnh, "stall_timeout", 120.0, 1.0, 1e6);
    const double timeout_s = cros::doubleParam(pnh, "wall_timeout", 0.0, 0.0, 1e6);  // 0: none
    const ::ros::WallTime start = ::ros::WallTime::now();
    while (::ros::ok() && !score.finished())
    {
      if (score.stalledS() > stall_s)
      {
        score.setLastState("machine time stood still for " + core::formatNumber(stall_s) + " s of wall clock");
        break;
      }
      if (timeout_s > 0.0 && (::ros::WallTime::now() - start).toSec() > timeout_s)
      {
        score.setLastState("wall-clock limit of " + core::formatNumber(timeout_s) + " s");
        break;
      }
      ::ros::WallDuration(0.1).sleep();
    }
    score.report();
    ::ros::WallDuration(cros::doubleParam(pnh, "linger", 0.5, 0.0, 60.0)).sleep();
    return score.passed() ? 0 : 2;
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("sim_score: %s", e.what());
    return 1;
  }
}
