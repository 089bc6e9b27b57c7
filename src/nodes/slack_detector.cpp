// slack_detector: which cable is slack, and by how much, from the cable accelerometers
// (estimation::SlackDetector). On each /drum/cable_accel sample it publishes /cdpr/slack with
// the B of the latest /cdpr/state, the vibration features, the taut-time shares and the drum's
// temperature and humidity; diagnostics per sensor.
#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>
#include <sensor_msgs/RelativeHumidity.h>
#include <sensor_msgs/Temperature.h>

#include <cmath>
#include <limits>
#include <string>

#include "cdpr_printer/ros/single_publisher.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/ros/parameters.h"
#include "cdpr_printer/ros/state_conversions.h"

using namespace cdpr_printer;
namespace cros = cdpr_printer::ros_io;
namespace est = cdpr_printer::estimation;

namespace
{
class SlackDetectorNode
{
public:
  SlackDetectorNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh)
    : geometry_(cros::loadGeometryParam(pnh))
    , detector_(core::KinematicsModel::fromGeometry(geometry_),
                est::loadSlackDetectorConfigFile(
                    cros::stringParam(pnh, "config", core::configPath("estimation.yaml"))))
  {
    slack_pub_ = nh.advertise<cdpr_printer::SlackState>("cdpr/slack", 20);
    const auto fast = ::ros::TransportHints().tcpNoDelay();
    accel_sub_ = nh.subscribe("drum/cable_accel", 20, &SlackDetectorNode::onAccel, this, fast);
    state_guard_.expect(cros::stringParam(pnh, "state_publisher", ""));
    state_sub_ = nh.subscribe("cdpr/state", 5, &SlackDetectorNode::onState, this, fast);
    temperature_sub_ = nh.subscribe("drum/temperature", 2, &SlackDetectorNode::onTemperature, this);
    humidity_sub_ = nh.subscribe("drum/humidity", 2, &SlackDetectorNode::onHumidity, this);
    updater_.setHardwareID("cable accelerometers");
    updater_.add("slack", this, &SlackDetectorNode::diagnose);
    diag_timer_ = pnh.createTimer(::ros::Duration(1.0),
                                  [this](const ::ros::TimerEvent&) { updater_.update(); });
    ROS_INFO("slack_detector: thresholds %.1f / %.1f deg",
             detector_.config().enter_threshold_rad * 180.0 / M_PI,
             detector_.config().exit_threshold_rad * 180.0 / M_PI);
  }

private:
  void onAccel(const cdpr_printer::CableAccelerations::ConstPtr& msg)
  {
    std::array<Eigen::Vector3d, core::kNumCables> force;
    est::CableFlags valid;
    cros::fromMsg(*msg, &force, &valid);
    const double t = msg->header.stamp.toSec();
    detector_.addSample(t, force, valid);
    const est::SlackEstimate& e = detector_.evaluate(t);
    cros::toMsg(e, temperature_c_, humidity_percent_, &slack_msg_);
    slack_msg_.header.frame_id = msg->header.frame_id;
    slack_pub_.publish(slack_msg_);
    if (e.source != last_source_ || e.confident != last_confident_)
    {
      if (e.confident)
        ROS_INFO("slack_detector: %s", e.text);
      else
        ROS_WARN("slack_detector: %s", e.text);
      last_source_ = e.source;
      last_confident_ = e.confident;
    }
  }

  void onState(const ::ros::MessageEvent<const cdpr_printer::CdprState>& event)
  {
    if (!state_guard_.accept(event.getPublisherName()))
    {
      return;
    }
    const cdpr_printer::CdprState::ConstPtr& msg = event.getMessage();
    const cros::RobotStateForSlack s = cros::fromMsg(*msg);
    detector_.setRobotState(s.stamp_s, s.b, s.mass_kg, s.tension_n, s.valid);
  }
  void onTemperature(const sensor_msgs::Temperature::ConstPtr& msg)
  {
    temperature_c_ = msg->temperature;
  }
  void onHumidity(const sensor_msgs::RelativeHumidity::ConstPtr& msg)
  {
    // sensor_msgs/RelativeHumidity is a fraction in [0, 1].
    humidity_percent_ = 100.0 * msg->relative_humidity;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& d)
  {
    const est::SlackEstimate& e = detector_.estimate();
    using diagnostic_msgs::DiagnosticStatus;
    bool all_ok = true;
    for (int k = 0; k < core::kNumCables; ++k)
    {
      all_ok = all_ok && e.sensor_ok[k];
    }
    d.summary(e.confident && all_ok ? DiagnosticStatus::OK
              : e.confident         ? DiagnosticStatus::WARN
                                    : DiagnosticStatus::ERROR,
              e.text);
    d.add("slack cable", e.slack_cable);
    d.add("extra length (m)", e.extra_length_m);
    for (int k = 0; k < core::kNumCables; ++k)
    {
      const std::string c = "cable " + std::to_string(k) + " ";
      d.add(c + "sensor", est::toString(e.sensor_status[k]));
      d.add(c + "gamma_t - gamma_m (deg)", e.gamma_error_rad[k] * 180.0 / M_PI);
      d.add(c + "vibration RMS (m/s^2)", e.vibration[k].rms_m_s2);
      d.add(c + "vibration frequency (Hz)", e.vibration[k].dominant_frequency_hz);
      d.add(c + "taut time (%)", 100.0 * e.taut_fraction[k]);
    }
    d.add("temperature (C)", temperature_c_);
    d.add("humidity (%)", humidity_percent_);
    cros::addPublisherDiagnostics(state_guard_, "/cdpr/state", d);
  }

  core::Geometry geometry_;
  est::SlackDetector detector_;
  ::ros::Publisher slack_pub_;
  ::ros::Subscriber accel_sub_, state_sub_, temperature_sub_, humidity_sub_;
  diagnostic_updater::Updater updater_;
  cros::SinglePublisher state_guard_;
  ::ros::Timer diag_timer_;
  cdpr_printer::SlackState slack_msg_;
  double temperature_c_ = std::numeric_limits<double>::quiet_NaN();
  double humidity_percent_ = std::numeric_limits<double>::quiet_NaN();
  est::SlackSource last_source_ = est::SlackSource::kNone;
  bool last_confident_ = false;
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "slack_detector");
  ::ros::NodeHandle nh;
  ::ros::NodeHandle pnh("~");
  try
  {
    SlackDetectorNode node(nh, pnh);
    ::ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("slack_detector: %s", e.what());
    return 1;
  }
  return 0;
}
