// winch_driver: the four winch drives over CAN (CANopen CiA 402 profile velocity).
// Subscribes /winch/command, publishes /winch/state once per SYNC, diagnostics, and
// the std_srvs/Trigger services /winch/enable, /winch/disable, /winch/recover.
// All the work is in can::CanopenWinchMaster; this file only wires it to ROS.
#include <cdpr_printer/CdprState.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <std_srvs/Trigger.h>

#include <algorithm>
#include <atomic>
#include <memory>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/canopen_winch_master.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/ros/winch_conversions.h"

using namespace cdpr_printer;
namespace cros = cdpr_printer::ros_io;

namespace
{
using diagnostic_msgs::DiagnosticStatus;

class WinchDriverNode
{
public:
  WinchDriverNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh,
                  const can::WinchDriverConfig& config)
    : config_(config), master_(config, can::openBus(config.bus_url, config.node_ids))
  {
    state_pub_ = nh.advertise<cdpr_printer::WinchState>("winch/state", 20);
    command_sub_ = nh.subscribe("winch/command", 10, &WinchDriverNode::onCommand, this,
                                ::ros::TransportHints().tcpNoDelay());
    enable_srv_ = nh.advertiseService("winch/enable", &WinchDriverNode::onEnable, this);
    disable_srv_ = nh.advertiseService("winch/disable", &WinchDriverNode::onDisable, this);
    recover_srv_ = nh.advertiseService("winch/recover", &WinchDriverNode::onRecover, this);
    updater_.setHardwareID(config.bus_url);
    updater_.add("bus", this, &WinchDriverNode::diagnoseBus);
    updater_.add("sync", this, &WinchDriverNode::diagnoseSync);
    for (std::size_t i = 0; i < config.node_ids.size(); ++i)
    {
      updater_.add("drive " + std::to_string(config.node_ids[i]),
                   [this, i](diagnostic_updater::DiagnosticStatusWrapper& s)
                   { diagnoseDrive(s, i); });
    }
    state_msg_.drives.reserve(config.node_ids.size());
    master_.setCycleCallback([this](const can::CycleState& s) { publish(s); });
    if (::ros::Time::isSimTime())
    {
      // The simulator's /clock at the SYNC is the time its drives read the encoders.
      master_.setStampClock([this] { return simNow().toNSec(); });
    }
    if (can::SyncPacer* pacer = master_.pacer())
    {
      // The next SYNC waits for the simulator's step of this one (its /clock) and for the
      // kinematics state of the one before: the chain the machine-time watchdogs watch.
      clock_consumer_ = pacer->addConsumer("clock", 0);
      state_consumer_ = pacer->addConsumer("kinematics state", 1);
      const auto fast = ::ros::TransportHints().tcpNoDelay();
      clock_sub_ = nh.subscribe("/clock", 20, &WinchDriverNode::onClock, this, fast);
      state_sub_ = nh.subscribe("cdpr/state", 20, &WinchDriverNode::onState, this, fast);
      updater_.add("pace", this, &WinchDriverNode::diagnosePace);
    }
    diag_timer_ = pnh.createTimer(::ros::Duration(1.0),
                                  [this](const ::ros::TimerEvent&) { updater_.update(); });
    master_.start();
    ROS_INFO("winch_driver: %zu drives on %s, SYNC %.1f ms, command timeout %.0f ms, %s",
             config.node_ids.size(), config.bus_url.c_str(), config.sync_period_s * 1e3,
             config.command_timeout_s * 1e3,
             config.paced ? "paced (machine clock = SYNC count, at most time_scale x wall)"
                          : "SYNC on the monotonic clock");
  }

  ~WinchDriverNode() { master_.stop(); }

private:
  void publish(const can::CycleState& s)
  {
    // The SYNC's time: wall clock on the machine, the simulator's clock in simulation.
    cros::toMessage(s, ::ros::Time().fromNSec(static_cast<uint64_t>(std::max<int64_t>(0, s.sync_stamp_ns))),
                    state_msg_);
    state_pub_.publish(state_msg_);
    const auto previous = last_safety_.exchange(s.safety);
    if (previous != s.safety)
    {
      if (s.safety == can::SafetyState::kStopped)
        ROS_ERROR("winch_driver: all drives stopped: %s", s.stop_reason.data());
      else
        ROS_INFO("winch_driver: %s", can::toString(s.safety));
    }
  }

  void onCommand(const cdpr_printer::WinchCommand::ConstPtr& msg)
  {
    // The master validates (NaN, limits, stamp): a bad command zeroes the drives at once.
    cros::MotorCommand command;
    cros::fromMessage(*msg, simNow(), command);
    const can::CommandResult r = master_.setCommand(command.velocities_rad_s.data(), core::kNumCables,
                                                    command.enable, command.age_s);
    if (r != can::CommandResult::kAccepted)
    {
      ROS_WARN_THROTTLE(1.0, "winch_driver: command rejected (%s), drives hold zero",
                        can::toString(r));
    }
  }

  /// ROS time; paced, the newest /clock this node received (the one its pace waited for).
  ::ros::Time simNow() const
  {
    const int64_t c = clock_ns_.load();
    return c > 0 ? ::ros::Time().fromNSec(static_cast<uint64_t>(c)) : ::ros::Time::now();
  }

  void onClock(const rosgraph_msgs::Clock::ConstPtr& msg)
  {
    const int64_t ns = static_cast<int64_t>(msg->clock.toNSec());
    if (ns > clock_ns_.load())
    {
      clock_ns_.store(ns);
      // /clock moves only when the simulator has stepped: on the newest SYNC.
      master_.pacer()->report(clock_consumer_, master_.syncSequence());
    }
  }

  void onState(const cdpr_printer::CdprState::ConstPtr& msg)
  {
    master_.pacer()->report(state_consumer_, msg->sequence);
  }

  bool answer(const can::ServiceResult& r, std_srvs::Trigger::Response& res, const char* what)
  {
    res.success = r.success;
    res.message = r.message;
    if (r.success)
      ROS_INFO("winch_driver: %s: %s", what, r.message.c_str());
    else
      ROS_WARN("winch_driver: %s refused: %s", what, r.message.c_str());
    return true;
  }
  bool onEnable(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    return answer(master_.enable(), res, "enable");
  }
  bool onDisable(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    return answer(master_.disable(), res, "disable");
  }
  bool onRecover(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    return answer(master_.recover(), res, "recover");
  }

  void diagnoseBus(diagnostic_updater::DiagnosticStatusWrapper& d)
  {
    const can::CycleState s = master_.latest();
    if (s.bus_off)
      d.summary(DiagnosticStatus::ERROR, "bus-off");
    else if (s.safety == can::SafetyState::kStopped)
      d.summary(DiagnosticStatus::ERROR, std::string("stopped: ") + s.stop_reason.data());
    else if (s.bus_error_passive || s.tx_failures > 0)
      d.summary(DiagnosticStatus::WARN, s.bus_error_passive ? "error passive" : "send failures");
    else
      d.summary(DiagnosticStatus::OK, can::toString(s.safety));
    d.add("safety", can::toString(s.safety));
    d.add("stop reason", s.stop_reason.data());
    d.add("last bus error", s.bus_text.data());
    d.add("tx frames", s.tx_frames);
    d.add("rx frames", s.rx_frames);
    d.add("rx error frames", s.rx_error_frames);
    d.add("tx failures", s.tx_failures);
    d.add("command timeout", s.command_timeout);
    d.add("rejected commands", s.rejected_commands);
    d.add("last rejected command", s.last_rejection.data());
    d.add("malformed frames dropped", s.rx_malformed);
    d.add("master heartbeat", s.master_heartbeat ? "produced" : "stopped (a drive cannot be reached)");
  }

  void diagnoseSync(diagnostic_updater::DiagnosticStatusWrapper& d)
  {
    const can::CycleState s = master_.latest();
    const can::PeriodStatistics& j = s.sync_jitter;
    // Warn when a period is off by more than a fifth of its length.
    if (j.max_jitter_s > 0.2 * config_.sync_period_s)
      d.summary(DiagnosticStatus::WARN, "SYNC jitter above 20 % of the period");
    else
      d.summary(DiagnosticStatus::OK, "SYNC on time");
    d.add("scheduling", master_.realtimeStatus());
    d.add("periods", j.samples);
    d.addf("mean period (ms)", "%.4f", j.mean_period_s * 1e3);
    d.addf("period std (us)", "%.1f", j.std_period_s * 1e6);
    d.addf("max |period - nominal| (us)", "%.1f", j.max_jitter_s * 1e6);
    d.addf("max wake-up lateness (us)", "%.1f", j.max_lateness_s * 1e6);
    d.addf("last reply delay (us)", "%.1f", s.reply_delay_s * 1e6);
    d.add("cycle overruns", s.cycle_overruns);
  }

  /// The pace of the simulated machine (sim_score prints these values in its summary).
  void diagnosePace(diagnostic_updater::DiagnosticStatusWrapper& d)
  {
    const can::PaceStatistics p = master_.paceStatistics();
    d.summary(DiagnosticStatus::OK, "machine clock paced by its consumers");
    d.addf("machine time (s)", "%.3f", p.machine_s);
    d.addf("wall time (s)", "%.3f", p.wall_s);
    d.addf("real-time factor mean", "%.3f", p.rtf_mean);
    d.addf("real-time factor lowest (10 s)", "%.3f", p.rtf_lowest);
    d.addf("waited for consumers (s)", "%.3f", p.waited_s);
    d.addf("longest wait (s)", "%.3f", p.longest_wait_s);
    for (int i = 0; i < p.consumer_count; ++i)
    {
      d.addf(std::string("waited for ") + p.names[i] + " (s)", "%.3f", p.consumer_waited_s[i]);
      d.addf(std::string("given up ") + p.names[i], "%llu", static_cast<unsigned long long>(p.gone[i]));
    }
  }

  void diagnoseDrive(diagnostic_updater::DiagnosticStatusWrapper& d, std::size_t i)
  {
    const can::CycleState s = master_.latest();
    const can::DriveStatus& v = s.drives[i];
    if (v.fault)
      d.summary(DiagnosticStatus::ERROR, v.fault_text[0] ? v.fault_text.data() : "fault");
    else if (v.link != can::DriveLink::kOperational)
      d.summary(DiagnosticStatus::WARN, can::toString(v.link));
    else
      d.summary(DiagnosticStatus::OK, can::cia402::toString(v.state));
    d.add("link", can::toString(v.link));
    d.add("NMT", can::canopen::toString(v.nmt));
    d.add("CiA 402", can::cia402::toString(v.state));
    d.addf("statusword", "0x%04X", v.statusword);
    d.add("encoder count", v.encoder_count);
    d.addf("motor angle (rad)", "%.4f", v.motor_angle_rad);
    d.addf("velocity (rad/s)", "%.3f", v.velocity_rad_s);
    d.addf("commanded (rad/s)", "%.3f", v.commanded_rad_s);
    d.addf("EMCY", "0x%04X", v.emcy_code);
    d.add("rx frames", v.rx_frames);
    d.add("missed SYNCs", v.missed_syncs);
    d.add("rejected samples", v.rejected_samples);
    if (s.safety == can::SafetyState::kStopped)
      d.add("stop confirmed", v.stop_confirmed);
  }

  can::WinchDriverConfig config_;
  can::CanopenWinchMaster master_;
  ::ros::Publisher state_pub_;
  ::ros::Subscriber command_sub_;
  ::ros::ServiceServer enable_srv_, disable_srv_, recover_srv_;
  ::ros::Timer diag_timer_;
  ::ros::Subscriber clock_sub_, state_sub_;
  int clock_consumer_ = -1, state_consumer_ = -1;
  std::atomic<int64_t> clock_ns_{0};
  diagnostic_updater::Updater updater_;
  cdpr_printer::WinchState state_msg_;
  std::atomic<can::SafetyState> last_safety_{can::SafetyState::kStarting};
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "winch_driver");
  ::ros::NodeHandle nh;
  ::ros::NodeHandle pnh("~");
  can::WinchDriverConfig config;
  try
  {
    config = cros::loadWinchDriverParameters(pnh);
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("winch_driver: invalid parameters: %s", e.what());
    return 1;
  }
  try
  {
    WinchDriverNode node(nh, pnh, config);
    ::ros::AsyncSpinner spinner(2);  // services must not wait behind commands
    spinner.start();
    ::ros::waitForShutdown();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("winch_driver: %s", e.what());
    return 1;
  }
  return 0;
}
