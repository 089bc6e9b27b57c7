#include "cdpr_printer/ros/visualization.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

namespace cdpr_printer
{
namespace ros_io
{
namespace
{
constexpr int kCablePoints = 40;

std_msgs::ColorRGBA colour(float r, float g, float b, float a = 1.0f)
{
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

geometry_msgs::Point point(const Eigen::Vector3d& p)
{
  geometry_msgs::Point q;
  q.x = p.x();
  q.y = p.y();
  q.z = p.z();
  return q;
}

/// Green at zero error, red at `full_m` and beyond.
std_msgs::ColorRGBA errorColour(double error_m, double full_m)
{
  const float t = static_cast<float>(std::min(1.0, std::abs(error_m) / full_m));
  return colour(t, 1.0f - t, 0.0f);
}
}  // namespace

std::vector<geometry_msgs::TransformStamped> drumSensorFrames(const core::Geometry& geometry,
                                                              const std::string& drum_frame)
{
  std::vector<geometry_msgs::TransformStamped> frames;
  auto add = [&](const std::string& child, const Eigen::Vector3d& p, const Eigen::Quaterniond& q)
  {
    geometry_msgs::TransformStamped t;
    t.header.frame_id = drum_frame;
    t.child_frame_id = child;
    t.transform.translation.x = p.x();
    t.transform.translation.y = p.y();
    t.transform.translation.z = p.z();
    t.transform.rotation.x = q.x();
    t.transform.rotation.y = q.y();
    t.transform.rotation.z = q.z();
    t.transform.rotation.w = q.w();
    frames.push_back(t);
  };
  const core::PlatformConfig& p = geometry.platform;
  add("lidar_north", p.lidar_north.position_m, Eigen::Quaterniond::Identity());
  add("lidar_south", p.lidar_south.position_m, Eigen::Quaterniond::Identity());
  // Lidar y along the drum's z: a quarter turn about x.
  add("lidar_vertical", p.lidar_vertical.position_m,
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2.0, Eigen::Vector3d::UnitX())));
  add("valve", Eigen::Vector3d(0.0, 0.0, -p.valve_below_b_m), Eigen::Quaterniond::Identity());
  return frames;
}

MachineMarkers::MachineMarkers(const core::Geometry& geometry,
                               const control::Trajectory& trajectory, double path_height_m,
                               std::string world_frame, std::string drum_frame,
                               std::size_t trail_points, double trail_spacing_m)
  : geometry_(geometry)
  , model_(core::KinematicsModel::fromGeometry(geometry))
  , trajectory_(trajectory)
  , path_height_m_(path_height_m)
  , world_frame_(std::move(world_frame))
  , drum_frame_(std::move(drum_frame))
  , trail_points_(trail_points)
  , trail_spacing_m_(trail_spacing_m)
  , trail_error_m_(std::numeric_limits<double>::quiet_NaN())
{
}

void MachineMarkers::setState(const CdprState& state)
{
  state_ = state;
  have_state_ = true;
  if (!state.valid)
  {
    return;
  }
  if (!trail_.empty())
  {
    const geometry_msgs::Point& last = trail_.back().first;
    if (std::hypot(state.b.x - last.x, state.b.y - last.y, state.b.z - last.z) < trail_spacing_m_)
    {
      return;
    }
  }
  trail_.emplace_back(state.b, trail_error_m_);
  while (trail_.size() > trail_points_)
  {
    trail_.pop_front();
  }
}

void MachineMarkers::setStatus(const ControllerStatus& s)
{
  trail_error_m_ = s.phase == ControllerStatus::PHASE_PRINTING
                       ? s.distance_to_curve_m
                       : std::numeric_limits<double>::quiet_NaN();
  char text[256];
  std::snprintf(text, sizeof(text), "%s | layer %d/%d | %.2f of %.2f m | %+.1f mm%s%s",
                s.state.c_str(), s.layer, s.layers, s.arc_length_m, s.curve_length_m,
                1e3 * s.distance_to_curve_m, s.stop_reason.empty() ? "" : " | STOP: ",
                s.stop_reason.empty() ? "" : s.stop_text.c_str());
  status_text_ = text;
}

visualization_msgs::Marker& MachineMarkers::add(const std::string& ns, int id, int type)
{
  array_.markers.emplace_back();
  visualization_msgs::Marker& m = array_.markers.back();
  m.header.frame_id = world_frame_;
  m.ns = ns;
  m.id = id;
  m.type = type;
  m.action = visualization_msgs::Marker::ADD;
  m.pose.orientation.w = 1.0;
  m.scale.x = m.scale.y = m.scale.z = 1.0;
  m.color = colour(0.7f, 0.7f, 0.7f);
  return m;
}

void MachineMarkers::addStatic()
{
  using visualization_msgs::Marker;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    Marker& p = add("pulleys", i, Marker::CYLINDER);
    p.pose.position = point(geometry_.cables[i].pulley_axis_point);
    p.scale.x = p.scale.y = 2.0 * geometry_.pulley_radius_m;
    p.scale.z = 0.02;
    p.color = colour(0.3f, 0.3f, 0.3f);
    Marker& w = add("winches", i, Marker::CYLINDER);
    w.pose.position = point(geometry_.cables[i].winch_point);
    w.scale.x = w.scale.y = 0.1;
    w.scale.z = geometry_.winch.drum_width_m;
    w.color = colour(0.3f, 0.3f, 0.3f);
  }
  // Walls: thin boxes on their planes, from the floor to above the pulleys, each as long as
  // the room (NORTH between WEST and EAST; these two from NORTH to beyond the winches on the
  // open SOUTH side); the EAST window a darker box behind it.
  const core::WallsConfig& room = geometry_.walls;
  double y_south = 0.0, top = 0.0;
  for (const core::CableAnchor& c : geometry_.cables)
  {
    y_south = std::min(y_south, std::min(c.pulley_axis_point.y(), c.winch_point.y()) - 0.5);
    top = std::max(top, c.pulley_axis_point.z() + 0.3);
  }
  const double x_west = room.west.offset_m / room.west.normal.x();
  const double x_east = room.east.offset_m / room.east.normal.x();
  const double y_north = room.north.offset_m / room.north.normal.y();
  const std::array<const core::WallPlane*, 3> walls{{&room.west, &room.east, &room.north}};
  const std::array<Eigen::Vector3d, 3> middles{
      {Eigen::Vector3d(x_west, 0.5 * (y_south + y_north), 0.5 * top),
       Eigen::Vector3d(x_east, 0.5 * (y_south + y_north), 0.5 * top),
       Eigen::Vector3d(0.5 * (x_west + x_east), y_north, 0.5 * top)}};
  const std::array<double, 3> lengths{{y_north - y_south, y_north - y_south, x_east - x_west}};
  for (int k = 0; k < 3; ++k)
  {
    const core::WallPlane& plane = *walls[k];
    Marker& m = add("walls", k, Marker::CUBE);
    // On the plane, then behind it by half the thickness, so that the face is the plane.
    Eigen::Vector3d centre = middles[k] - plane.signedDistance(middles[k]) * plane.normal;
    const Eigen::Quaterniond q =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), plane.normal);
    centre -= 0.01 * plane.normal;
    m.pose.position = point(centre);
    m.pose.orientation.x = q.x();
    m.pose.orientation.y = q.y();
    m.pose.orientation.z = q.z();
    m.pose.orientation.w = q.w();
    m.scale.x = 0.02;
    m.scale.y = lengths[k];
    m.scale.z = top;
    m.color = colour(0.8f, 0.8f, 0.75f, 0.25f);
  }
  const core::WallWindow& win = geometry_.walls.east_window;
  const core::WallPlane& east = geometry_.walls.east;
  Marker& window = add("walls", 3, Marker::CUBE);
  const double x = (east.offset_m - east.normal.y() * 0.5 * (win.y_min_m + win.y_max_m)) / east.normal.x();
  window.pose.position = point(Eigen::Vector3d(x - east.normal.x() * 0.5 * win.depth_m,
                                               0.5 * (win.y_min_m + win.y_max_m),
                                               0.5 * (win.z_min_m + win.z_max_m)));
  window.scale.x = win.depth_m;
  window.scale.y = win.y_max_m - win.y_min_m;
  window.scale.z = win.z_max_m - win.z_min_m;
  window.color = colour(0.4f, 0.6f, 0.9f, 0.6f);

  Marker& path = add("trajectory", 0, Marker::LINE_STRIP);
  path.scale.x = 0.01;
  path.color = colour(0.2f, 0.4f, 1.0f);
  for (const Eigen::Vector2d& p : trajectory_.sample(0.02))
  {
    path.points.push_back(point(Eigen::Vector3d(p.x(), p.y(), path_height_m_)));
  }
  path.points.push_back(path.points.front());
}

const visualization_msgs::MarkerArray& MachineMarkers::markers(const ::ros::Time& stamp)
{
  using visualization_msgs::Marker;
  array_.markers.clear();
  addStatic();
  if (have_state_)
  {
    const Eigen::Vector3d b(state_.b.x, state_.b.y, state_.b.z);
    for (int i = 0; i < core::kNumCables; ++i)
    {
      Marker& m = add("cables", i, Marker::LINE_STRIP);
      m.scale.x = 0.006;
      const bool slack = i == state_.slack_cable;
      m.color = slack ? colour(1.0f, 0.55f, 0.0f) : colour(0.1f, 0.1f, 0.9f);
      if (state_.fx_n[i] > 0.0 && state_.free_length_m[i] > 0.0)
      {
        std::array<Eigen::Vector3d, kCablePoints> points;
        core::cablePoints(model_, i, b, state_.fx_n[i], state_.fz_n[i], state_.free_length_m[i],
                          kCablePoints, points.data());
        // The vertical run from the winch up to the wheel, then the free span.
        m.points.push_back(point(geometry_.cables[i].winch_point));
        for (const Eigen::Vector3d& p : points)
        {
          m.points.push_back(point(p));
        }
      }
    }
    Marker& drum = add("drum", 0, Marker::CYLINDER);
    drum.header.frame_id = drum_frame_;
    drum.pose.position.z = -0.5 * geometry_.platform.drum_height_m;
    drum.scale.x = drum.scale.y = 2.0 * geometry_.platform.drum_radius_m;
    drum.scale.z = geometry_.platform.drum_height_m;
    drum.color = state_.valid ? colour(0.85f, 0.85f, 0.9f, 0.8f) : colour(1.0f, 0.2f, 0.2f, 0.8f);
    // Consecutive strips share their end point: the trail has no gap.
    for (std::size_t first = 0, id = 0; first + 1 < trail_.size();
         first += kTrailStripPoints - 1, ++id)
    {
      Marker& trail = add("trail", static_cast<int>(id), Marker::LINE_STRIP);
      trail.scale.x = 0.025;  // wider than the trajectory line it lies on
      const std::size_t end = std::min(trail_.size(), first + kTrailStripPoints);
      for (std::size_t k = first; k < end; ++k)
      {
        trail.points.push_back(trail_[k].first);
        trail.colors.push_back(std::isnan(trail_[k].second) ? colour(0.6f, 0.6f, 0.6f)
                                                            : errorColour(trail_[k].second, 0.02));
      }
    }
  }
  Marker& text = add("status", 0, Marker::TEXT_VIEW_FACING);
  text.pose.position.z = geometry_.workspace.max_m.z() + 1.0;
  text.scale.z = 0.15;
  text.color = colour(1.0f, 1.0f, 1.0f);
  text.text = status_text_;
  for (Marker& m : array_.markers)
  {
    m.header.stamp = stamp;
  }
  return array_;
}

}  // namespace ros_io
}  // namespace cdpr_printer
