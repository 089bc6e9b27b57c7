// rviz markers of the machine: cables drawn as their catenaries (the slack one in another
// colour), pulleys, drum, walls with the EAST window, the trajectory, B's trail coloured by
// the tracking error, and a status text.
#ifndef CDPR_PRINTER_ROS_VISUALIZATION_H
#define CDPR_PRINTER_ROS_VISUALIZATION_H

#include <cdpr_printer/CdprState.h>
#include <cdpr_printer/ControllerStatus.h>
#include <geometry_msgs/TransformStamped.h>
#include <visualization_msgs/MarkerArray.h>

#include <deque>
#include <string>
#include <vector>

#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/kinematics.h"

namespace cdpr_printer
{
namespace ros_io
{
/// Fixed transforms from the drum frame to the lidar frames (lidar_north, lidar_south,
/// lidar_vertical: the vertical lidar's scan plane is the drum's x-z plane, its ray at angle
/// theta along (cos theta, 0, sin theta)) and to the valve, from the geometry.
std::vector<geometry_msgs::TransformStamped> drumSensorFrames(const core::Geometry& geometry,
                                                              const std::string& drum_frame);

class MachineMarkers
{
public:
  /// rviz draws one LINE_STRIP with one Ogre billboard chain, and aborts on a strip longer
  /// than a chain holds (16384 points): the trail is drawn as strips of at most this many.
  static constexpr std::size_t kTrailStripPoints = 4096;

  /// The trail keeps the last `trail_points` positions of B, one every `trail_spacing_m`
  /// of travel.
  MachineMarkers(const core::Geometry& geometry, const control::Trajectory& trajectory,
                 double path_height_m, std::string world_frame, std::string drum_frame,
                 std::size_t trail_points, double trail_spacing_m);

  /// A new estimated state: cables and the trail.
  void setState(const CdprState& state);
  /// The status text, and the colour of the next trail points: the controller's distance
  /// to the curve while it prints, grey otherwise.
  void setStatus(const ControllerStatus& status);
  /// Every marker, stamped `stamp`.
  const visualization_msgs::MarkerArray& markers(const ::ros::Time& stamp);

private:
  visualization_msgs::Marker& add(const std::string& ns, int id, int type);
  void addStatic();

  core::Geometry geometry_;
  core::KinematicsModel model_;
  const control::Trajectory& trajectory_;
  double path_height_m_;
  std::string world_frame_, drum_frame_;
  std::size_t trail_points_;
  double trail_spacing_m_;
  double trail_error_m_;  // NaN: not printing
  CdprState state_;
  bool have_state_ = false;
  std::string status_text_ = "no controller status";
  std::deque<std::pair<geometry_msgs::Point, double>> trail_;
  visualization_msgs::MarkerArray array_;
};

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_VISUALIZATION_H
