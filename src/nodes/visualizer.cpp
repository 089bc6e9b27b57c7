// visualizer: rviz markers of the machine on /cdpr/markers (ros_io::MachineMarkers), at 10 Hz.
#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <geometry_msgs/TransformStamped.h>
#include <ros/ros.h>
#include <tf2_ros/static_transform_broadcaster.h>
#include <visualization_msgs/MarkerArray.h>

#include <mutex>

#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/ros/parameters.h"
#include "cdpr_printer/ros/visualization.h"

using namespace cdpr_printer;
namespace cros = cdpr_printer::ros_io;

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "visualizer");
  ::ros::NodeHandle nh, pnh("~");
  try
  {
    const core::Geometry geometry = cros::loadGeometryParam(pnh);
    control::TrajectoryChecks checks;
    checks.min_self_intersections = 0;  // drawing only: any valid curve
    const control::TrajectoryConfig config = control::loadTrajectoryFile(
        cros::stringParam(pnh, "trajectory", core::configPath("trajectories/default.yaml")),
        geometry, checks);
    const control::Trajectory trajectory(config.points);
    cros::MachineMarkers markers(geometry, trajectory, config.first_layer_height_m,
                                 cros::stringParam(pnh, "world_frame", "world"),
                                 cros::stringParam(pnh, "drum_frame", "drum"),
                                 static_cast<std::size_t>(cros::doubleParam(pnh, "trail_points", 20000, 2, 1e6)),
                                 cros::doubleParam(pnh, "trail_spacing", 0.005, 0.0, 1.0));
    // The drum's sensor frames (fixed on the drum): where rviz draws the scans.
    tf2_ros::StaticTransformBroadcaster static_tf;
    static_tf.sendTransform(cros::drumSensorFrames(geometry, cros::stringParam(pnh, "drum_frame", "drum")));
    std::mutex mutex;
    const ::ros::Publisher pub = nh.advertise<visualization_msgs::MarkerArray>("cdpr/markers", 2);
    const ::ros::Subscriber state_sub = nh.subscribe<CdprState>(
        "cdpr/state", 10, [&](const CdprState::ConstPtr& msg) {
          std::lock_guard<std::mutex> lock(mutex);
          markers.setState(*msg);
        });
    const ::ros::Subscriber status_sub = nh.subscribe<ControllerStatus>(
        "cdpr/controller_status", 10, [&](const ControllerStatus::ConstPtr& msg) {
          std::lock_guard<std::mutex> lock(mutex);
          markers.setStatus(*msg);
        });
    const ::ros::Timer timer = nh.createTimer(
        ::ros::Duration(1.0 / cros::doubleParam(pnh, "rate", 10.0, 0.1, 100.0)),
        [&](const ::ros::TimerEvent&) {
          std::lock_guard<std::mutex> lock(mutex);
          pub.publish(markers.markers(::ros::Time::now()));
        });
    ::ros::spin();
    return 0;
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("visualizer: %s", e.what());
    return 1;
  }
}
