// wall_localizer: x, y and yaw of B from the two horizontal lidars and the wall planes.
// Start-up: ranked candidates (latched on /cdpr/lidar_candidates, logged) from 3 scans per
// lidar; no /cdpr/lidar_pose before one is confirmed through ~confirm (or ~unattended).
// Then a pose with covariance after every scan, de-skewed with /cdpr/state when present.
// The work is in estimation::LocalizationSession; this file wires it to ROS.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ConfirmPose.h>
#include <cdpr_printer/HeightEstimate.h>
#include <cdpr_printer/LocalizationCandidates.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>

#include "cdpr_printer/ros/single_publisher.h"
#include "cdpr_printer/estimation/localization_session.h"
#include "cdpr_printer/ros/estimation_conversions.h"
#include "cdpr_printer/ros/parameters.h"

using namespace cdpr_printer;
namespace est = cdpr_printer::estimation;
namespace cros = cdpr_printer::ros_io;
using diagnostic_msgs::DiagnosticStatus;
using Event = est::LocalizationSession::Event;

namespace
{
constexpr double kRadToDeg = 180.0 / M_PI;

est::LidarEstimationConfig loadConfig(const ::ros::NodeHandle& pnh)
{
  return est::loadLidarEstimationConfigFile(
      cros::stringParam(pnh, "estimation_config", est::defaultEstimationConfigPath()));
}

class WallLocalizerNode
{
public:
  WallLocalizerNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh, const est::LidarEstimationConfig& c)
    : session_(cros::loadGeometryParam(pnh), c.lidar, c.wall_localizer)
  {
    clockwise_ = cros::boolParam(pnh, "clockwise", true);
    if (cros::boolParam(pnh, "unattended", false))
    {
      session_.setUnattended(pnh.hasParam("unattended_x"),
                             cros::doubleParam(pnh, "unattended_x", 0.0, -100.0, 100.0),
                             pnh.hasParam("unattended_y"),
                             cros::doubleParam(pnh, "unattended_y", 0.0, -100.0, 100.0));
    }
    pose_pub_ = nh.advertise<geometry_msgs::PoseWithCovarianceStamped>("cdpr/lidar_pose", 10);
    candidates_pub_ =
        nh.advertise<cdpr_printer::LocalizationCandidates>("cdpr/lidar_candidates", 1, true);
    subs_.push_back(nh.subscribe<sensor_msgs::LaserScan>(
        "lidar_north/scan", 5, [this](const auto& m) { onScan(*m, est::LidarId::kNorth); }));
    subs_.push_back(nh.subscribe<sensor_msgs::LaserScan>(
        "lidar_south/scan", 5, [this](const auto& m) { onScan(*m, est::LidarId::kSouth); }));
    subs_.push_back(nh.subscribe<sensor_msgs::Imu>("drum/imu", 1000, [this](const auto& m) {
      Eigen::Vector3d g;
      if (cros::gravityFromImu(*m, Eigen::Quaterniond::Identity(), &g))
      {
        session_.addGravity(m->header.stamp.toSec(), g);
      }
    }));
    state_guard_.expect(cros::stringParam(pnh, "state_publisher", ""));
    using StateEvent = ::ros::MessageEvent<const cdpr_printer::CdprState>;
    subs_.push_back(nh.subscribe<const StateEvent&>(
        "cdpr/state", 1000, boost::function<void(const StateEvent&)>([this](const StateEvent& e) {
      const cdpr_printer::CdprState::ConstPtr& m = e.getMessage();
      if (state_guard_.accept(e.getPublisherName()) && m->valid)
      {
        session_.addState(m->header.stamp.toSec(), Eigen::Vector3d(m->b.x, m->b.y, m->b.z),
                          Eigen::Vector3d(m->anchor_offset.x, m->anchor_offset.y,
                                          m->anchor_offset.z));
      }
    })));
    subs_.push_back(nh.subscribe<cdpr_printer::HeightEstimate>(
        "cdpr/lidar_height", 5, [this](const auto& m) {
          if (m->valid)
          {
            session_.setBHeight(m->height_m, m->variance_m2);
          }
        }));
    confirm_srv_ = pnh.advertiseService("confirm", &WallLocalizerNode::onConfirm, this);
    updater_.setHardwareID("lidar_north+lidar_south");
    updater_.add("localisation", this, &WallLocalizerNode::diagnose);
    diag_timer_ = pnh.createTimer(::ros::Duration(1.0),
                                  [this](const ::ros::TimerEvent&) { updater_.update(); });
    ROS_INFO("wall_localizer: %d scans per lidar, yaw range [%.1f, %.1f] deg, %s",
             c.wall_localizer.scans_per_fix, c.wall_localizer.yaw_range_rad[0] * kRadToDeg,
             c.wall_localizer.yaw_range_rad[1] * kRadToDeg,
             cros::boolParam(pnh, "unattended", false) ? "unattended start" : "waiting for ~confirm");
  }

private:
  void onScan(const sensor_msgs::LaserScan& msg, est::LidarId id)
  {
    const Event e = session_.addScan(cros::fromMsg(msg, id, clockwise_), msg.scan_time);
    if (!session_.tiltCorrected())
    {
      ROS_WARN_THROTTLE(10.0, "wall_localizer: no /drum/imu: the tilt is not corrected");
    }
    switch (e)
    {
      case Event::kCandidates:
        publishCandidates();
        if (session_.candidates().empty())
        {
          ROS_WARN_THROTTLE(5.0, "wall_localizer: no candidate: %s", session_.message().c_str());
        }
        else if (++lists_ == 1 || lists_ % 30 == 0)
        {
          logCandidates();
        }
        break;
      case Event::kConfirmed:
        logCandidates();
        publishCandidates();
        publishPose();
        ROS_INFO("wall_localizer: %s", session_.message().c_str());
        break;
      case Event::kFix:
        publishPose();
        break;
      case Event::kNoFix:
        ROS_WARN_THROTTLE(5.0, "wall_localizer: no fix: %s", session_.message().c_str());
        break;
      case Event::kNone:
        break;
    }
  }

  bool onConfirm(cdpr_printer::ConfirmPose::Request& req, cdpr_printer::ConfirmPose::Response& res)
  {
    res.success = session_.confirm(req.x, req.y, req.has_x, req.has_y, &res.message);
    if (res.success)
    {
      res.x = session_.lastFix().x;
      res.y = session_.lastFix().y;
      res.yaw_rad = session_.lastFix().yaw;
      publishCandidates();
      publishPose();
    }
    ROS_INFO("wall_localizer: confirm (x %s%.3f, y %s%.3f): %s", req.has_x ? "" : "not given ",
             req.x, req.has_y ? "" : "not given ", req.y, res.message.c_str());
    return true;
  }

  void logCandidates() const
  {
    const auto& list = session_.candidates();
    for (std::size_t k = 0; k < list.size(); ++k)
    {
      const est::Candidate& c = list[k];
      ROS_INFO("wall_localizer: candidate %zu: x %.4f y %.4f yaw %.3f deg (%s by the %s lidar, "
               "%s by the %s lidar, variances %.2g %.2g m^2)%s",
               k, c.pose.x, c.pose.y, c.pose.yaw * kRadToDeg, est::wallName(c.c.wall),
               est::lidarName(c.c.lidar), est::wallName(c.d.wall), est::lidarName(c.d.lidar),
               c.c.variance, c.d.variance, c.plausible ? "" : " (implausible)");
    }
  }

  void publishCandidates()
  {
    cdpr_printer::LocalizationCandidates msg;
    msg.header.stamp = ::ros::Time(std::max(0.0, session_.candidatesTime()));
    msg.header.frame_id = "world";
    for (const est::Candidate& c : session_.candidates())
    {
      msg.candidates.emplace_back();
      cros::toMsg(c, &msg.candidates.back());
    }
    msg.confirmed = session_.confirmed();
    msg.chosen = session_.chosen();
    msg.text = session_.message();
    candidates_pub_.publish(msg);
  }

  void publishPose()
  {
    geometry_msgs::PoseWithCovarianceStamped msg;
    const bool z_known = std::isfinite(session_.bHeight());
    cros::toPoseMsg(session_.lastFix(), session_.lastCovariance(),
                    z_known ? session_.bHeight() : 0.0, z_known ? session_.bHeightVariance() : 1e6,
                    session_.lastFixTime(), "world", &msg);
    pose_pub_.publish(msg);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& d)
  {
    const double age = ::ros::Time::now().toSec() - session_.lastFixTime();
    if (!session_.confirmed())
    {
      d.summary(DiagnosticStatus::WARN, session_.candidates().empty()
                                            ? "start-up: no candidate yet"
                                            : "start-up: waiting for confirmation");
    }
    else if (session_.consecutiveFailures() > 0)
    {
      d.summaryf(DiagnosticStatus::WARN, "no fix for %.1f s: %s", age, session_.message().c_str());
    }
    else
    {
      d.summary(DiagnosticStatus::OK, "tracking");
    }
    const est::ScanStatistics& s = session_.statistics();
    d.add("candidates", session_.candidates().size());
    d.add("fixes", session_.fixes());
    d.add("dark scans", session_.darkScans());
    d.add("consecutive failures", session_.consecutiveFailures());
    d.add("last fix age (s)", session_.confirmed() ? age : -1.0);
    d.add("last message", session_.message());
    d.add("tilt corrected", session_.tiltCorrected());
    d.add("IMU levelled at rest: tilt removed (deg)",
          session_.gravity().levelled() ? session_.gravity().levelledTilt() * 180.0 / M_PI : 0.0);
    d.add("rays", s.rays);
    d.add("dropped: no return", s.drops.no_return);
    d.add("dropped: below range_min", s.drops.below_min);
    d.add("dropped: above range_max", s.drops.above_max);
    d.add("dropped: on the drum", s.drops.on_drum);
    d.add("scans rejected", s.scans_rejected);
    d.add("rays not de-skewed", s.rays_not_deskewed);
    d.add("re-localisations", session_.relocalisations());
    cros::addPublisherDiagnostics(state_guard_, "/cdpr/state", d);
  }

  est::LocalizationSession session_;
  cros::SinglePublisher state_guard_;
  bool clockwise_ = true;
  long lists_ = 0;
  ::ros::Publisher pose_pub_, candidates_pub_;
  std::vector<::ros::Subscriber> subs_;
  ::ros::ServiceServer confirm_srv_;
  diagnostic_updater::Updater updater_;
  ::ros::Timer diag_timer_;
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "wall_localizer");
  ::ros::NodeHandle nh, pnh("~");
  try
  {
    WallLocalizerNode node(nh, pnh, loadConfig(pnh));
    ::ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("wall_localizer: %s", e.what());
    return 1;
  }
  return 0;
}
