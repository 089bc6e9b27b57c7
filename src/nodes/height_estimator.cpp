// height_estimator: z of B and the fictive height of the structure under the drum from the
// vertical lidar, and the 3D model of the structure (a full scan every few seconds placed in
// the world with /cdpr/state and the drum yaw of /cdpr/lidar_pose), published as
// PointCloud2 and saved as PCD at the end of each layer (~end_layer). The work is in
// estimation::HeightEstimator and estimation::StructureModel.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/HeightEstimate.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <filesystem>

#include "cdpr_printer/estimation/height_estimator.h"
#include "cdpr_printer/estimation/scan_history.h"
#include "cdpr_printer/estimation/structure_model.h"
#include "cdpr_printer/ros/estimation_conversions.h"
#include "cdpr_printer/ros/parameters.h"

using namespace cdpr_printer;
namespace est = cdpr_printer::estimation;
namespace cros = cdpr_printer::ros_io;
using diagnostic_msgs::DiagnosticStatus;

namespace
{
class HeightEstimatorNode
{
public:
  HeightEstimatorNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh, const core::Geometry& g,
                      const est::LidarEstimationConfig& c)
    : height_(g, c.lidar, c.height_estimator), model_(g, c.structure)
  {
    clockwise_ = cros::boolParam(pnh, "clockwise", true);
    directory_ = cros::stringParam(pnh, "pcd_directory", "/tmp/cdpr_structure");
    height_pub_ = nh.advertise<cdpr_printer::HeightEstimate>("cdpr/lidar_height", 10);
    fictive_pub_ = nh.advertise<cdpr_printer::HeightEstimate>("cdpr/fictive_height", 10);
    cloud_pub_ = nh.advertise<sensor_msgs::PointCloud2>("cdpr/structure", 1, true);
    subs_.push_back(nh.subscribe("lidar_vertical/scan", 5, &HeightEstimatorNode::onScan, this));
    subs_.push_back(nh.subscribe<sensor_msgs::Imu>("drum/imu", 1000, [this](const auto& m) {
      Eigen::Vector3d gd;
      if (cros::gravityFromImu(*m, Eigen::Quaterniond::Identity(), &gd))
      {
        gravity_.add(m->header.stamp.toSec(), gd);
      }
    }));
    subs_.push_back(nh.subscribe<cdpr_printer::CdprState>("cdpr/state", 1000, [this](const auto& m) {
      if (m->valid)
      {
        motion_.add(m->header.stamp.toSec(), Eigen::Vector3d(m->b.x, m->b.y, m->b.z));
      }
    }));
    subs_.push_back(nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
        "cdpr/lidar_pose", 5, [this](const auto& m) { yaw_ = cros::fromPoseMsg(*m).yaw; }));
    end_layer_srv_ = pnh.advertiseService("end_layer", &HeightEstimatorNode::onEndLayer, this);
    updater_.setHardwareID("lidar_vertical");
    updater_.add("height", this, &HeightEstimatorNode::diagnose);
    diag_timer_ = pnh.createTimer(::ros::Duration(1.0),
                                  [this](const ::ros::TimerEvent&) { updater_.update(); });
    ROS_INFO("height_estimator: cone +-%.0f deg, structure every %.1f s, PCD files in %s",
             c.height_estimator.cone_half_angle_rad * 180.0 / M_PI, c.structure.period_s,
             directory_.c_str());
  }

private:
  void onScan(const sensor_msgs::LaserScan& msg)
  {
    const est::LaserScan scan = cros::fromMsg(msg, est::LidarId::kVertical, clockwise_);
    Eigen::Vector3d g(0.0, 0.0, -1.0);
    tilt_corrected_ = gravity_.mean(scan.stamp_s, scan.stamp_s + msg.scan_time, &g);
    if (!tilt_corrected_)
    {
      ROS_WARN_THROTTLE(10.0, "height_estimator: no /drum/imu: the tilt is not corrected");
    }
    last_ = height_.estimate(scan, g);
    // z refers to the time its floor points were measured.
    const double t_mid = last_.ok ? last_.time_s : scan.stamp_s + 0.5 * msg.scan_time;
    ++scans_;
    if (!last_.ok)
    {
      ++failures_;
      ROS_WARN_THROTTLE(5.0, "height_estimator: %s", last_.message.c_str());
    }
    cdpr_printer::HeightEstimate h, f;
    cros::toMsg(last_, false, t_mid, &h);
    cros::toMsg(last_, true, t_mid, &f);
    height_pub_.publish(h);
    fictive_pub_.publish(f);
    addToModel(scan, g, t_mid);
  }

  void addToModel(const est::LaserScan& scan, const Eigen::Vector3d& g, double t_mid)
  {
    if (!model_.due(t_mid))
    {
      return;
    }
    if (motion_.size() == 0)
    {
      ROS_WARN_THROTTLE(30.0, "height_estimator: no /cdpr/state: the structure is not built");
      return;
    }
    est::DropCounts drops;
    std::string why;
    if (!height_.levelledPoints(scan, g, &points_, &drops, &why))
    {
      return;
    }
    const est::MotionAtTime motion = [this](double t, est::DrumMotionSample* m)
    { return motion_.at(t, m); };
    est::placeInWorld(points_, motion, yaw_, t_mid, &world_);
    if (world_.empty())
    {
      return;
    }
    model_.addScan(world_, t_mid);
    sensor_msgs::PointCloud2 cloud;
    cros::toMsg(model_.cloud(), t_mid, "world", &cloud);
    cloud_pub_.publish(cloud);
  }

  bool onEndLayer(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    std::error_code ec;
    std::filesystem::create_directories(directory_, ec);
    std::string path, error;
    const std::size_t points = model_.cloud().size();
    res.success = model_.endLayer(directory_, &path, &error);
    res.message = res.success ? "layer saved to " + path + " (" + std::to_string(points) + " points)"
                              : error;
    ROS_INFO("height_estimator: end of layer: %s", res.message.c_str());
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& d)
  {
    if (scans_ == 0)
    {
      d.summary(DiagnosticStatus::WARN, "no vertical scan yet");
    }
    else if (!last_.ok)
    {
      d.summary(DiagnosticStatus::WARN, last_.message);
    }
    else
    {
      d.summary(DiagnosticStatus::OK, "ok");
    }
    d.add("scans", scans_);
    d.add("failures", failures_);
    d.add("z of B (m)", last_.z_m);
    d.add("fictive height (m)", last_.fictive_height_m);
    d.add("floor points", last_.floor_points);
    d.add("tilt corrected", tilt_corrected_);
    d.add("dropped: no return", last_.drops.no_return);
    d.add("dropped: below range_min", last_.drops.below_min);
    d.add("dropped: above range_max", last_.drops.above_max);
    d.add("dropped: on the drum", last_.drops.on_drum);
    d.add("layer", model_.layer());
    d.add("structure points", model_.cloud().size());
  }

  est::HeightEstimator height_;
  est::StructureModel model_;
  est::GravityHistory gravity_{1024};
  est::MotionHistory motion_{2048};
  std::vector<est::SpacePoint> points_;
  std::vector<Eigen::Vector3d> world_;
  est::HeightResult last_;
  bool clockwise_ = true, tilt_corrected_ = false;
  double yaw_ = 0.0;
  long scans_ = 0, failures_ = 0;
  std::string directory_;
  ::ros::Publisher height_pub_, fictive_pub_, cloud_pub_;
  std::vector<::ros::Subscriber> subs_;
  ::ros::ServiceServer end_layer_srv_;
  diagnostic_updater::Updater updater_;
  ::ros::Timer diag_timer_;
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "height_estimator");
  ::ros::NodeHandle nh, pnh("~");
  try
  {
    const est::LidarEstimationConfig config = est::loadLidarEstimationConfigFile(
        cros::stringParam(pnh, "estimation_config", est::defaultEstimationConfigPath()));
    HeightEstimatorNode node(nh, pnh, cros::loadGeometryParam(pnh), config);
    ::ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("height_estimator: %s", e.what());
    return 1;
  }
  return 0;
}
