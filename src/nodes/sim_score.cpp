// sim_score: the main job's referee on the simulated machine. It scores the print against the
// simulator's ground truth (referee::RunScorer), ends the run when the controller has finished
// (or at the wall-clock limit), prints the summary and exits 0 on PASS. It steers nothing.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <cdpr_printer/HeightEstimate.h>
#include <cdpr_printer/SimTruth.h>
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <ros/ros.h>

#include <atomic>
#include <cstdio>
#include <mutex>

#include "cdpr_printer/referee/run_scorer.h"
#include "cdpr_printer/core/config.h"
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
    last_s_ = msg->header.stamp.toSec();
    if (t0_ < 0.0)
    {
      t0_ = last_s_;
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
  std::mutex mutex_;
  std::vector<::ros::Subscriber> subs_;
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
    const double timeout_s = cros::doubleParam(pnh, "wall_timeout", 900.0, 1.0, 1e6);
    const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(timeout_s);
    while (::ros::ok() && !score.finished() && ::ros::WallTime::now() < deadline)
    {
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
