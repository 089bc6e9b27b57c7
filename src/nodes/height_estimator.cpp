// height_estimator: z of B and the fictive height of the structure under the drum from the
// vertical lidar, and the 3D model of the structure (a full scan every few seconds placed in
// the world with /cdpr/state and the drum yaw of /cdpr/lidar_pose), published as
// PointCloud2 and saved as PCD at the end of each layer (~end_layer). The work is in
// estimation::HeightSession.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <cdpr_printer/HeightEstimate.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>

#include <filesystem>

#include "cdpr_printer/ros/single_publisher.h"
#include "cdpr_printer/estimation/height_session.h"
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
    : session_(g, c)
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
        session_.addGravity(m->header.stamp.toSec(), gd);
      }
    }));
    state_guard_.expect(cros::stringParam(pnh, "state_publisher", ""));
    using StateEvent = ::ros::MessageEvent<const cdpr_printer::CdprState>;
    subs_.push_back(nh.subscribe<const StateEvent&>(
        "cdpr/state", 1000, boost::function<void(const StateEvent&)>([this](const StateEvent& e) {
      const cdpr_printer::CdprState::ConstPtr& m = e.getMessage();
      if (state_guard_.accept(e.getPublisherName()) && m->valid)
      {
        session_.addState(m->header.stamp.toSec(), Eigen::Vector3d(m->b.x, m->b.y, m->b.z));
      }
    })));
    subs_.push_back(nh.subscribe<geometry_msgs::PoseWithCovarianceStamped>(
        "cdpr/lidar_pose", 5, [this](const auto& m) { session_.setYaw(cros::fromPoseMsg(*m).yaw); }));
    // The controller says when a layer is done; ~end_layer does it by hand.
    subs_.push_back(nh.subscribe<cdpr_printer::ControllerStatus>(
        "cdpr/controller_status", 10, [this](const auto& m) {
          const bool finished = m->phase == cdpr_printer::ControllerStatus::PHASE_FINISHED;
          for (int k = session_.layersToEnd(m->layer, finished); k > 0; --k)
          {
            endLayer();
          }
        }));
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
    const est::HeightResult& r =
        session_.addScan(cros::fromMsg(msg, est::LidarId::kVertical, clockwise_), msg.scan_time);
    if (!session_.tiltCorrected())
    {
      ROS_WARN_THROTTLE(10.0, "height_estimator: no /drum/imu: the tilt is not corrected");
    }
    if (!r.ok)
    {
      ROS_WARN_THROTTLE(5.0, "height_estimator: %s", r.message.c_str());
    }
    const double t_mid = session_.resultStamp();
    cdpr_printer::HeightEstimate h, f;
    cros::toMsg(r, false, t_mid, &h);
    cros::toMsg(r, true, t_mid, &f);
    height_pub_.publish(h);
    fictive_pub_.publish(f);
    switch (session_.structureEvent())
    {
      case est::HeightSession::StructureEvent::kNoState:
        ROS_WARN_THROTTLE(30.0, "height_estimator: no /cdpr/state: the structure is not built");
        break;
      case est::HeightSession::StructureEvent::kAdded:
      {
        sensor_msgs::PointCloud2 cloud;
        cros::toMsg(session_.model().cloud(), t_mid, "world", &cloud);
        cloud_pub_.publish(cloud);
        break;
      }
      default:
        break;
    }
  }

  bool onEndLayer(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    res.success = endLayer(&res.message);
    return true;
  }

  bool endLayer(std::string* message = nullptr)
  {
    std::error_code ec;
    std::filesystem::create_directories(directory_, ec);
    std::string path, error;
    const std::size_t points = session_.model().cloud().size();
    const bool ok = session_.model().endLayer(directory_, &path, &error);
    const std::string text =
        ok ? "layer saved to " + path + " (" + std::to_string(points) + " points)" : error;
    ROS_INFO("height_estimator: end of layer: %s", text.c_str());
    if (message != nullptr)
    {
      *message = text;
    }
    return ok;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& d)
  {
    const est::HeightResult& last = session_.last();
    if (session_.scans() == 0)
    {
      d.summary(DiagnosticStatus::WARN, "no vertical scan yet");
    }
    else if (!last.ok)
    {
      d.summary(DiagnosticStatus::WARN, last.message);
    }
    else
    {
      d.summary(DiagnosticStatus::OK, "ok");
    }
    d.add("scans", session_.scans());
    d.add("failures", session_.failures());
    d.add("z of B (m)", last.z_m);
    d.add("fictive height (m)", last.fictive_height_m);
    d.add("floor points", last.floor_points);
    d.add("tilt corrected", session_.tiltCorrected());
    d.add("IMU levelled at rest: tilt removed (deg)",
          session_.gravity().levelled() ? session_.gravity().levelledTilt() * 180.0 / M_PI : 0.0);
    d.add("dropped: no return", last.drops.no_return);
    d.add("dropped: below range_min", last.drops.below_min);
    d.add("dropped: above range_max", last.drops.above_max);
    d.add("dropped: on the drum", last.drops.on_drum);
    d.add("layer", session_.model().layer());
    d.add("structure points", session_.model().cloud().size());
    cros::addPublisherDiagnostics(state_guard_, "/cdpr/state", d);
  }

  est::HeightSession session_;
  bool clockwise_ = true;
  std::string directory_;
  ::ros::Publisher height_pub_, fictive_pub_, cloud_pub_;
  std::vector<::ros::Subscriber> subs_;
  ::ros::ServiceServer end_layer_srv_;
  diagnostic_updater::Updater updater_;
  cros::SinglePublisher state_guard_;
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
