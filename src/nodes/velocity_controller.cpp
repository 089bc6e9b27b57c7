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

#include <functional>
#include <mutex>

#include "cdpr_printer/ros/single_publisher.h"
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
    , controller_(cros::loadControllerParams(pnh), geometry_,
                  control::loadTrajectoryFile(cros::stringParam(pnh, "trajectory",
                                                                core::configPath("trajectories/default.yaml")),
                                              geometry_, cros::trajectoryChecksParams(pnh)))
    , timing_(cros::controllerTimingParams(pnh))
  {
    refill_service_ = cros::stringParam(pnh, "refill_service", "");
    state_guard_.expect(cros::stringParam(pnh, "state_publisher", ""));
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
    control::PrintSupervisor& sup = controller_.supervisor();
    operate(pnh, "start", [&sup](std::string* why) { return sup.start(why); });
    operate(pnh, "pause", [&sup](std::string* why) { return sup.pause(why); });
    operate(pnh, "resume", [&sup](std::string* why) { return sup.resume(why); });
    operate(pnh, "stop", [&sup](std::string*) { return sup.stop(), true; });
    operate(pnh, "refilled", [&sup](std::string*) { return sup.refilled(50.0), true; });
    // Twice per state period: a missing state is noticed within the 50 ms limit.
    timer_ = nh.createTimer(::ros::Duration(0.005), &VelocityControllerNode::onTimer, this);
    diagnostics_.setHardwareID("cdpr velocity controller");
    diagnostics_.add("controller", this, &VelocityControllerNode::diagnose);
    if (std::string why; cros::boolParam(pnh, "auto_start", true) && !sup.start(&why))
    {
      ROS_WARN("velocity_controller: auto start: %s", why.c_str());
    }
    ROS_INFO("velocity_controller: trajectory \"%s\", %.2f m, %d layers at %.1f cm/s",
             controller_.trajectoryConfig().name.c_str(), controller_.trajectory().length_m(),
             controller_.supervisor().layersToPrint(), 100.0 * controller_.trajectoryConfig().speed_m_s);
  }

private:
  /// `sequence`: the /winch/state SYNC of the state the command comes from (-1: none).
  void publish(const control::ControllerCommand& command, int64_t sequence = -1)
  {
    if (command.publish)
    {
      WinchCommand msg;
      cros::toMessage(command, msg);
      command_pub_.publish(msg);
      if (command.enable && sequence >= 0)
      {
        timing_.commandSent(static_cast<uint64_t>(sequence), ::ros::WallTime::now().toSec());
      }
      else
      {
        timing_.motionInterrupted();
      }
    }
    if (command.valve_opening != last_valve_)
    {
      std_msgs::Float64 valve;
      valve.data = command.valve_opening;
      valve_pub_.publish(valve);
      last_valve_ = command.valve_opening;
    }
    const control::SupervisorOutput& s = command.status;
    if (command.new_stop)
    {
      ROS_WARN("velocity_controller: stop: %s (%s)", control::toString(s.stop_reason),
               controller_.supervisor().stopText().c_str());
    }
    if (s.request_refill)
    {
      requestRefill();
    }
    ControllerStatus status;
    status.header.stamp = ::ros::Time::now();
    cros::toMessage(command, controller_.supervisor().layersToPrint(),
                    controller_.trajectory().length_m(), controller_.supervisor().stopText(), status);
    status.stops = command.stops;
    status.state_to_command_latency_s = timing_.lastLatency_s();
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
    auto done = [this](bool ok, const std::string& message)
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (ok)
      {
        controller_.supervisor().refilled(50.0);
      }
      ROS_INFO("velocity_controller: refill %s: %s", ok ? "done" : "failed", message.c_str());
    };
    cros::callTriggerAsync(refill_service_, done);
  }

  void onState(const ::ros::MessageEvent<const CdprState>& event)
  {
    if (!state_guard_.accept(event.getPublisherName()))
    {
      return;  // another node's /cdpr/state never steers (diagnostics report it)
    }
    const CdprState::ConstPtr& msg = event.getMessage();
    std::lock_guard<std::mutex> lock(mutex_);
    publish(controller_.onState(cros::fromMessage(*msg), ::ros::Time::now().toSec()),
            static_cast<int64_t>(msg->sequence));
  }
  void onWinch(const WinchState::ConstPtr& msg)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    timing_.winchStateReceived(msg->sync_sequence, ::ros::WallTime::now().toSec());
    controller_.setDriver(msg->safety == WinchState::SAFETY_STOPPED, msg->safety == WinchState::SAFETY_ENABLED);
    if (msg->safety == WinchState::SAFETY_READY && !enable_sent_)
    {
      enable_sent_ = true;
      cros::callTriggerAsync("winch/enable");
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
    controller_.setLightBarrier(msg->data, ::ros::Time::now().toSec());
    if (msg->data)
    {
      publish(controller_.onTick(::ros::Time::now().toSec()));  // zero speed now
    }
  }
  void onTimer(const ::ros::TimerEvent&)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const control::ControllerCommand command = controller_.onTick(::ros::Time::now().toSec());
    // At rest the zero command and the status repeat at 20 Hz; a change goes out at once.
    const bool changed = command.status.phase != last_.status.phase || command.new_stop;
    if (changed || (!command.status.move && ++idle_ticks_ % 10 == 0))
    {
      publish(command);
    }
    diagnostics_.update();
  }

  /// An operator service ~name: `action` says whether it applies now, and why not.
  void operate(::ros::NodeHandle& pnh, const std::string& name, std::function<bool(std::string*)> action)
  {
    using Trigger = std_srvs::Trigger;
    services_.push_back(pnh.advertiseService<Trigger::Request, Trigger::Response>(
        name, [this, name, action](Trigger::Request&, Trigger::Response& res)
        {
          std::lock_guard<std::mutex> lock(mutex_);
          std::string why;
          res.success = action(&why);
          // Applied at the next period: the answer says what was asked, from which phase.
          res.message = res.success ? "ok: " + name + " requested (phase " +
                                          control::toString(controller_.supervisor().phase()) + ")"
                                    : why;
          return true;
        }));
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    const control::SupervisorOutput& s = last_.status;
    const bool stopped = s.phase == control::PrintPhase::kStopped;
    stat.summaryf(stopped ? diagnostic_msgs::DiagnosticStatus::WARN : diagnostic_msgs::DiagnosticStatus::OK,
                  "%s%s%s", control::toString(s.phase), stopped ? ": " : "",
                  stopped ? controller_.supervisor().stopText().c_str() : "");
    stat.add("layer", s.layer);
    stat.add("stops, last", std::to_string(last_.stops) + ", " + control::toString(s.last_stop_reason));
    cros::addTimingDiagnostics(timing_, stat);  // wall clock, over the last timing_window
    cros::addPublisherDiagnostics(state_guard_, "/cdpr/state", stat);
  }

  core::Geometry geometry_;
  control::PrintController controller_;
  std::mutex mutex_;
  ::ros::Publisher command_pub_, valve_pub_, status_pub_;
  std::vector<::ros::Subscriber> subs_;
  std::vector<::ros::ServiceServer> services_;
  ::ros::Timer timer_;
  diagnostic_updater::Updater diagnostics_;
  cros::SinglePublisher state_guard_;
  std::string refill_service_;
  control::ControllerCommand last_;
  double last_valve_ = -1.0;
  bool enable_sent_ = false;
  unsigned idle_ticks_ = 0;
  control::ControllerTiming timing_;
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
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("velocity_controller: %s", e.what());
    return 1;
  }
  return 0;
}
