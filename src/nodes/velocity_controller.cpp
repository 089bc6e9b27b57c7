// velocity_controller: the 10 ms controller of the printer. Event-driven by /cdpr/state; a
// timer catches a stale state; the light barrier acts at once. Logic: control::PrintController.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <cdpr_printer/HeightEstimate.h>
#include <cdpr_printer/LocalizationCandidates.h>
#include <cdpr_printer/SlackState.h>
#include <cdpr_printer/WinchCommand.h>
#include <cdpr_printer/WinchState.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <std_srvs/Trigger.h>

#include <algorithm>
#include <array>
#include <mutex>
#include <thread>

#include "cdpr_printer/control/print_controller.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/ros/control_conversions.h"
#include "cdpr_printer/ros/parameters.h"

using namespace cdpr_printer;
namespace cros = cdpr_printer::ros_io;

namespace
{
class VelocityControllerNode
{
public:
  VelocityControllerNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh)
    : geometry_(cros::loadGeometryParam(pnh))
    , controller_(loadConfig(pnh), geometry_,
                  control::loadTrajectoryFile(cros::stringParam(pnh, "trajectory",
                                                                core::configPath("trajectories/default.yaml")),
                                              geometry_, trajectoryChecks(pnh)))
  {
    refill_service_ = cros::stringParam(pnh, "refill_service", "");
    const bool auto_start = cros::boolParam(pnh, "auto_start", true);
    const auto fast = ::ros::TransportHints().tcpNoDelay();
    command_pub_ = nh.advertise<WinchCommand>("winch/command", 10);
    valve_pub_ = nh.advertise<std_msgs::Float64>("drum/valve/command", 10, true);
    status_pub_ = nh.advertise<ControllerStatus>("cdpr/controller_status", 10);
    subs_.push_back(nh.subscribe("cdpr/state", 1, &VelocityControllerNode::onState, this, fast));
    subs_.push_back(nh.subscribe("winch/state", 5, &VelocityControllerNode::onWinch, this, fast));
    subs_.push_back(nh.subscribe("cdpr/slack", 5, &VelocityControllerNode::onSlack, this));
    subs_.push_back(nh.subscribe("cdpr/fictive_height", 5, &VelocityControllerNode::onHeight, this));
    subs_.push_back(nh.subscribe("cdpr/lidar_candidates", 1, &VelocityControllerNode::onPose, this));
    subs_.push_back(nh.subscribe("safety/light_barrier", 5, &VelocityControllerNode::onBarrier, this, fast));
    services_.push_back(pnh.advertiseService("start", &VelocityControllerNode::onStart, this));
    services_.push_back(pnh.advertiseService("pause", &VelocityControllerNode::onPause, this));
    services_.push_back(pnh.advertiseService("resume", &VelocityControllerNode::onResume, this));
    services_.push_back(pnh.advertiseService("stop", &VelocityControllerNode::onStop, this));
    services_.push_back(pnh.advertiseService("refilled", &VelocityControllerNode::onRefilled, this));
    // Twice per state period: a missing state is noticed within the 50 ms limit.
    timer_ = nh.createTimer(::ros::Duration(0.005), &VelocityControllerNode::onTimer, this);
    diagnostics_.setHardwareID("cdpr velocity controller");
    diagnostics_.add("controller", this, &VelocityControllerNode::diagnose);
    if (auto_start)
    {
      std::string why;
      controller_.supervisor().start(&why);
    }
    ROS_INFO("velocity_controller: trajectory \"%s\", %.2f m, %d layers at %.1f cm/s",
             controller_.trajectoryConfig().name.c_str(), controller_.trajectory().length_m(),
             controller_.supervisor().layersToPrint(), 100.0 * controller_.trajectoryConfig().speed_m_s);
  }

private:
  static control::ControllerConfig loadConfig(const ::ros::NodeHandle& pnh)
  {
    control::ControllerConfig c = control::loadControllerConfigFile(
        cros::stringParam(pnh, "config", core::configPath("controller.yaml")));
    // ~layers (0: the trajectory's) overrides the file, as the launch argument does.
    c.supervisor.layers =
        static_cast<int>(cros::doubleParam(pnh, "layers", c.supervisor.layers, 0, 100000));
    // Time-scaled simulation: the stale-state limit keeps its wall-clock length, as the winch
    // driver's loss detection does.
    const double time_scale = cros::doubleParam(pnh, "time_scale", 1.0, 1.0, 100.0);
    c.supervisor.stale_state_s *= time_scale;
    return c;
  }
  static control::TrajectoryChecks trajectoryChecks(const ::ros::NodeHandle& pnh)
  {
    control::TrajectoryChecks checks;
    checks.min_self_intersections = static_cast<int>(
        cros::doubleParam(pnh, "min_self_intersections", checks.min_self_intersections, 0, 1000));
    return checks;
  }

  void publish(const control::ControllerCommand& command)
  {
    if (command.publish)
    {
      WinchCommand msg;
      cros::toMessage(command, msg);
      command_pub_.publish(msg);
    }
    if (command.valve_opening != last_valve_)
    {
      std_msgs::Float64 valve;
      valve.data = command.valve_opening;
      valve_pub_.publish(valve);
      last_valve_ = command.valve_opening;
    }
    const control::SupervisorOutput& s = command.status;
    if (s.stop_reason != control::StopReason::kNone && s.stop_reason != last_stop_)
    {
      ++stops_;
      ROS_WARN("velocity_controller: stop: %s (%s)", control::toString(s.stop_reason),
               controller_.supervisor().stopText().c_str());
    }
    last_stop_ = s.stop_reason;
    if (s.request_refill)
    {
      requestRefill();
    }
    ControllerStatus status;
    status.header.stamp = ::ros::Time::now();
    cros::toMessage(command, controller_.supervisor().layersToPrint(),
                    controller_.trajectory().length_m(), controller_.supervisor().stopText(), status);
    status.stops = stops_;
    status.state_to_command_latency_s = latency_s_;
    status_pub_.publish(status);
    last_ = command;
  }

  void requestRefill()
  {
    if (refill_service_.empty())
    {
      ROS_WARN("velocity_controller: the drum needs a refill: call ~refilled when done");
      return;
    }
    std::thread(
        [this]
        {
          std_srvs::Trigger refill;
          const bool ok = ::ros::service::call(refill_service_, refill) && refill.response.success;
          std::lock_guard<std::mutex> lock(mutex_);
          if (ok)
          {
            controller_.supervisor().refilled(controller_.trajectoryConfig().layers > 0 ? 50.0 : 0.0);
          }
          ROS_INFO("velocity_controller: refill %s: %s", ok ? "done" : "failed",
                   refill.response.message.c_str());
        })
        .detach();
  }

  void onState(const CdprState::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const control::ControllerCommand command =
        controller_.onState(cros::fromMessage(*msg), ::ros::Time::now().toSec());
    publish(command);
    const auto it = std::find(sequences_.begin(), sequences_.end(), msg->sequence);
    if (it != sequences_.end())
    {
      latency_s_ = (::ros::WallTime::now() - received_[it - sequences_.begin()]).toSec();
      latency_max_s_ = std::max(latency_max_s_, latency_s_);
    }
  }
  void onWinch(const WinchState::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    next_ = (next_ + 1) % sequences_.size();
    sequences_[next_] = msg->sync_sequence;
    received_[next_] = ::ros::WallTime::now();
    controller_.setDriverStopped(msg->safety == WinchState::SAFETY_STOPPED);
    if (msg->safety == WinchState::SAFETY_READY && !enable_sent_)
    {
      enable_sent_ = true;
      std::thread([] { std_srvs::Trigger t; ::ros::service::call("winch/enable", t); }).detach();
    }
  }
  void onSlack(const SlackState::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const int k = msg->slack_cable;
    controller_.setSlack(k, k >= 0 && k < 4 ? msg->gamma_error_rad[k] : 0.0, msg->confident);
  }
  void onHeight(const HeightEstimate::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.setFictiveHeight(msg->height_m, msg->valid);
  }
  void onPose(const LocalizationCandidates::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.setPoseConfirmed(msg->confirmed);
  }
  void onBarrier(const std_msgs::Bool::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    controller_.setLightBarrier(msg->data);
    if (msg->data)
    {
      publish(controller_.onTick(::ros::Time::now().toSec()));  // zero speed now
    }
  }
  void onTimer(const ::ros::TimerEvent&)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const control::ControllerCommand command = controller_.onTick(::ros::Time::now().toSec());
    if (command.status.phase != last_.status.phase || !command.status.move)
    {
      publish(command);
    }
    diagnostics_.update();
  }

  using Service = std_srvs::Trigger;
  template <typename F>
  bool operate(Service::Response& res, F action)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    std::string why;
    res.success = action(&why);
    res.message = res.success ? std::string("ok: ") + control::toString(controller_.supervisor().phase()) : why;
    return true;
  }
  bool onStart(Service::Request&, Service::Response& r) { return operate(r, [this](std::string* w) { return controller_.supervisor().start(w); }); }
  bool onPause(Service::Request&, Service::Response& r) { return operate(r, [this](std::string* w) { return controller_.supervisor().pause(w); }); }
  bool onResume(Service::Request&, Service::Response& r) { return operate(r, [this](std::string* w) { return controller_.supervisor().resume(w); }); }
  bool onStop(Service::Request&, Service::Response& r) { return operate(r, [this](std::string*) { controller_.supervisor().stop(); return true; }); }
  bool onRefilled(Service::Request&, Service::Response& r)
  {
    return operate(r, [this](std::string*) { controller_.supervisor().refilled(50.0); return true; });
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    const control::SupervisorOutput& s = last_.status;
    const bool stopped = s.phase == control::PrintPhase::kStopped;
    stat.summaryf(stopped ? diagnostic_msgs::DiagnosticStatus::WARN : diagnostic_msgs::DiagnosticStatus::OK,
                  "%s%s%s", control::toString(s.phase), stopped ? ": " : "",
                  stopped ? controller_.supervisor().stopText().c_str() : "");
    stat.add("layer", s.layer);
    stat.add("stops", stops_);
    stat.add("state -> command latency (s)", latency_s_);
    stat.add("state -> command latency max (s)", latency_max_s_);
    stat.add("last stop", control::toString(s.last_stop_reason));
  }

  core::Geometry geometry_;
  control::PrintController controller_;
  std::mutex mutex_;
  ::ros::Publisher command_pub_, valve_pub_, status_pub_;
  std::vector<::ros::Subscriber> subs_;
  std::vector<::ros::ServiceServer> services_;
  ::ros::Timer timer_;
  diagnostic_updater::Updater diagnostics_;
  std::string refill_service_;
  control::ControllerCommand last_;
  control::StopReason last_stop_ = control::StopReason::kNone;
  double last_valve_ = -1.0;
  uint32_t stops_ = 0;
  bool enable_sent_ = false;
  std::array<uint64_t, 16> sequences_{};
  std::array<::ros::WallTime, 16> received_{};
  std::size_t next_ = 0;
  double latency_s_ = 0.0, latency_max_s_ = 0.0;
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "velocity_controller");
  ::ros::NodeHandle nh, pnh("~");
  try
  {
    VelocityControllerNode node(nh, pnh);
    ::ros::AsyncSpinner spinner(2);
    spinner.start();
    ::ros::waitForShutdown();
    return 0;
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("velocity_controller: %s", e.what());
    return 1;
  }
}
