#include "simulate_bag.h"

#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <cdpr_printer/HeightEstimate.h>
#include <cdpr_printer/LocalizationCandidates.h>
#include <cdpr_printer/SimTruth.h>
#include <cdpr_printer/SlackState.h>
#include <cdpr_printer/WinchCommand.h>
#include <cdpr_printer/WinchState.h>
#include <rosbag/bag.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <tf2_msgs/TFMessage.h>

#include "cdpr_printer/ros/control_conversions.h"
#include "cdpr_printer/ros/estimation_conversions.h"
#include "cdpr_printer/ros/sim_conversions.h"
#include "cdpr_printer/ros/state_conversions.h"
#include "cdpr_printer/ros/winch_conversions.h"

namespace cdpr_printer
{
namespace tools
{
namespace
{
namespace cros = ros_io;
namespace est = estimation;

const char* const kScanTopics[sim::kNumLidars] = {"/lidar_north/scan", "/lidar_south/scan",
                                                  "/lidar_vertical/scan"};
const char* const kScanFrames[sim::kNumLidars] = {"lidar_north", "lidar_south", "lidar_vertical"};

class BagRecorder : public closed_loop::ClosedLoopObserver
{
public:
  BagRecorder(const std::string& path, double structure_period_s)
    : structure_period_s_(structure_period_s)
  {
    bag_.open(path, rosbag::bagmode::Write);
    bag_.setCompression(rosbag::compression::LZ4);
  }
  ~BagRecorder() override { bag_.close(); }

  void onScan(int lidar, const sim::LaserScanData& scan, double stamp_s) override
  {
    cros::toMsg(scan, kScanFrames[lidar], &scan_);
    scan_.header.stamp = ::ros::Time(stamp_s);
    write(kScanTopics[lidar], stamp_s, scan_);
  }
  void onImu(const sim::ImuSample& sample, double stamp_s) override
  {
    cros::toMsg(sample, "drum_imu", &imu_);
    imu_.header.stamp = ::ros::Time(stamp_s);
    write("/drum/imu", stamp_s, imu_);
  }
  void onCableAccel(const sim::CableAccelSample& sample, double stamp_s) override
  {
    cros::toMsg(sample, "drum", &cable_);
    cable_.header.stamp = ::ros::Time(stamp_s);
    write("/drum/cable_accel", stamp_s, cable_);
  }
  void onDistance(const sim::DistanceSample& sample, double stamp_s) override
  {
    cros::toMsg(sample, "valve", &range_);
    range_.header.stamp = ::ros::Time(stamp_s);
    write("/drum/valve_distance", stamp_s, range_);
  }
  void onEnvironment(const sim::EnvironmentSample& sample, double stamp_s) override
  {
    cros::toMsg(sample, "drum", &temperature_, &humidity_);
    temperature_.header.stamp = humidity_.header.stamp = ::ros::Time(stamp_s);
    write("/drum/temperature", stamp_s, temperature_);
    write("/drum/humidity", stamp_s, humidity_);
  }
  void onLightBarrier(bool interrupted, double stamp_s) override
  {
    std_msgs::Bool msg;
    msg.data = interrupted;
    write("/safety/light_barrier", stamp_s, msg);
  }
  void onTruth(const sim::MachineSimulator& machine, double stamp_s) override
  {
    cros::toTruthMsg(machine, "world", &truth_);
    truth_.header.stamp = ::ros::Time(stamp_s);
    write("/sim/truth", stamp_s, truth_);
  }
  void onWinchState(const can::CycleState& cycle, double stamp_s) override
  {
    cros::toMessage(cycle, ::ros::Time(stamp_s), winch_);
    write("/winch/state", stamp_s, winch_);
  }
  void onState(const est::EstimatedState& s) override
  {
    cros::toMsg(s, "world", &state_);
    write("/cdpr/state", s.stamp_s, state_);
    if (s.valid())
    {
      tf2_msgs::TFMessage tf;
      tf.transforms.emplace_back();
      cros::toTransform(s, "world", "drum", &tf.transforms.back());
      write("/tf", s.stamp_s, tf);
    }
  }
  void onCandidates(const est::LocalizationSession& session) override
  {
    cdpr_printer::LocalizationCandidates msg;
    const double t = std::max(0.0, session.candidatesTime());
    msg.header.stamp = ::ros::Time(t);
    msg.header.frame_id = "world";
    for (const est::Candidate& c : session.candidates())
    {
      msg.candidates.emplace_back();
      cros::toMsg(c, &msg.candidates.back());
    }
    msg.confirmed = session.confirmed();
    msg.chosen = session.chosen();
    msg.text = session.message();
    write("/cdpr/lidar_candidates", std::max(t, last_s_), msg);
  }
  void onLidarPose(const est::LocalizationSession& session) override
  {
    geometry_msgs::PoseWithCovarianceStamped msg;
    const bool z_known = std::isfinite(session.bHeight());
    cros::toPoseMsg(session.lastFix(), session.lastCovariance(), z_known ? session.bHeight() : 0.0,
                    z_known ? session.bHeightVariance() : 1e6, session.lastFixTime(), "world", &msg);
    write("/cdpr/lidar_pose", std::max(session.lastFixTime(), last_s_), msg);
  }
  void onHeight(const est::HeightResult& r, double stamp_s) override
  {
    cdpr_printer::HeightEstimate h, f;
    cros::toMsg(r, false, stamp_s, &h);
    cros::toMsg(r, true, stamp_s, &f);
    write("/cdpr/lidar_height", std::max(stamp_s, last_s_), h);
    write("/cdpr/fictive_height", std::max(stamp_s, last_s_), f);
  }
  void onStructure(const est::StructureModel& model, double stamp_s) override
  {
    if (stamp_s < next_structure_s_)
    {
      return;
    }
    next_structure_s_ = stamp_s + structure_period_s_;
    sensor_msgs::PointCloud2 cloud;
    cros::toMsg(model.cloud(), stamp_s, "world", &cloud);
    write("/cdpr/structure", std::max(stamp_s, last_s_), cloud);
  }
  void onSlack(const est::SlackEstimate& e, double temperature_c, double humidity_percent) override
  {
    cros::toMsg(e, temperature_c, humidity_percent, &slack_);
    slack_.header.frame_id = "drum";
    write("/cdpr/slack", e.stamp_s, slack_);
  }
  void onWinchCommand(const control::ControllerCommand& command) override
  {
    cdpr_printer::WinchCommand msg;
    cros::toMessage(command, msg);
    write("/winch/command", last_s_, msg);
  }
  void onValve(double opening, double stamp_s) override
  {
    std_msgs::Float64 msg;
    msg.data = opening;
    write("/drum/valve/command", stamp_s, msg);
  }
  void onControllerStatus(const control::ControllerCommand& command,
                          const control::PrintController& controller, double stamp_s) override
  {
    cdpr_printer::ControllerStatus status;
    status.header.stamp = ::ros::Time(stamp_s);
    cros::toMessage(command, controller.supervisor().layersToPrint(),
                    controller.trajectory().length_m(), controller.supervisor().stopText(), status);
    status.stops = command.stops;
    write("/cdpr/controller_status", stamp_s, status);
  }

private:
  template <class M>
  void write(const char* topic, double t_s, const M& msg)
  {
    // A bag's record time never goes back: late-stamped messages (a fix refers to its scans)
    // are recorded when they were made, their header keeps the measurement time.
    last_s_ = std::max(last_s_, t_s);
    bag_.write(topic, ::ros::Time(last_s_), msg);
  }

  rosbag::Bag bag_;
  double structure_period_s_;
  double next_structure_s_ = 0.0;
  double last_s_ = 0.0;
  sensor_msgs::LaserScan scan_;
  sensor_msgs::Imu imu_;
  cdpr_printer::CableAccelerations cable_;
  sensor_msgs::Range range_;
  sensor_msgs::Temperature temperature_;
  sensor_msgs::RelativeHumidity humidity_;
  cdpr_printer::SimTruth truth_;
  cdpr_printer::WinchState winch_;
  cdpr_printer::CdprState state_;
  cdpr_printer::SlackState slack_;
};
}  // namespace

std::unique_ptr<closed_loop::ClosedLoopObserver> makeBagRecorder(const std::string& path,
                                                                 double structure_period_s)
{
  return std::make_unique<BagRecorder>(path, structure_period_s);
}

}  // namespace tools
}  // namespace cdpr_printer
