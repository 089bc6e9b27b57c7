// The machine's rviz markers from a state computed by the core IK.
#include "cdpr_printer/ros/visualization.h"

#include "cdpr_printer/core/ik.h"
#include "test_support.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <array>
#include <cmath>

using namespace cdpr_printer;
namespace test = cdpr_printer::test;

namespace
{
const visualization_msgs::Marker* find(const visualization_msgs::MarkerArray& a,
                                       const std::string& ns, int id)
{
  for (const auto& m : a.markers)
  {
    if (m.ns == ns && m.id == id)
    {
      return &m;
    }
  }
  return nullptr;
}
}  // namespace

TEST(MachineMarkers, CablesEndAtBAndTheSlackOneHasItsOwnColour)
{
  const core::Geometry& g = test::referenceGeometry();
  const control::Trajectory curve(
      control::loadTrajectoryFile(test::shippedConfig("trajectories/default.yaml"), g).points);
  ros_io::MachineMarkers markers(g, curve, 1.0, "world", "drum", 100, 0.005);
  const core::KinematicsModel model = core::KinematicsModel::fromGeometry(g);
  const Eigen::Vector3d b(0.2, 0.5, 1.0);
  const core::IkResult ik = core::solveIk(model, b, 40.0);
  ASSERT_TRUE(ik.ok());
  CdprState state;
  state.valid = true;
  state.b.x = b.x();
  state.b.y = b.y();
  state.b.z = b.z();
  int slack = 6;
  for (int k = 0; k < 3; ++k)
  {
    const int i = ik.solutions[0].taut[k];
    state.fx_n[i] = ik.solutions[0].cables[k].fx_n;
    state.fz_n[i] = ik.solutions[0].cables[k].fz_n;
    state.free_length_m[i] = ik.solutions[0].cables[k].l0_m;
    slack -= i;
  }
  state.slack_cable = slack;  // no force: drawn without points
  // Two states for a trail of two points; the cables are drawn from the last one.
  CdprState earlier = state;
  earlier.b.x -= 0.01;
  markers.setState(earlier);
  markers.setState(state);
  const visualization_msgs::MarkerArray& a = markers.markers(::ros::Time(5.0));
  for (int k = 0; k < 3; ++k)
  {
    const int i = ik.solutions[0].taut[k];
    const visualization_msgs::Marker* cable = find(a, "cables", i);
    ASSERT_NE(cable, nullptr);
    ASSERT_GE(cable->points.size(), 3u);
    EXPECT_NEAR(cable->points.back().x, b.x(), 1e-9);
    EXPECT_NEAR(cable->points.back().z, b.z(), 1e-9);
    // The vertical run starts at the winch.
    EXPECT_NEAR(cable->points.front().z, g.cables[i].winch_point.z(), 1e-12);
    EXPECT_EQ(cable->header.stamp, ::ros::Time(5.0));
  }
  const visualization_msgs::Marker* slack_marker = find(a, "cables", slack);
  ASSERT_NE(slack_marker, nullptr);
  EXPECT_NE(slack_marker->color.g, find(a, "cables", ik.solutions[0].taut[0])->color.g);
  const visualization_msgs::Marker* trail = find(a, "trail", 0);
  ASSERT_NE(trail, nullptr);
  EXPECT_EQ(trail->points.size(), 2u);
  EXPECT_EQ(trail->colors.size(), 2u);
  ASSERT_NE(find(a, "walls", 3), nullptr);  // the window
  ASSERT_NE(find(a, "trajectory", 0), nullptr);
  EXPECT_EQ(find(a, "drum", 0)->header.frame_id, "drum");
}

TEST(MachineMarkers, LongTrailIsDrawnAsStripsRvizCanHoldWithoutGaps)
{
  // rviz aborted on the single trail strip once B had made 16384 moves.
  const core::Geometry& g = test::referenceGeometry();
  const control::Trajectory curve(
      control::loadTrajectoryFile(test::shippedConfig("trajectories/default.yaml"), g).points);
  const std::size_t kept = 20000;
  ros_io::MachineMarkers markers(g, curve, 1.0, "world", "drum", kept, 0.005);
  CdprState state;
  state.valid = true;
  state.b.z = 1.0;
  // 3 cm/s at 100 Hz: 0.3 mm per state, a trail point every 17 states.
  const int states = 500000;
  for (int k = 0; k < states; ++k)
  {
    const double s = 3e-4 * k;
    state.b.x = 1.2 * std::cos(s / 1.2);
    state.b.y = 0.3 + 1.2 * std::sin(s / 1.2);
    markers.setState(state);
  }
  const visualization_msgs::MarkerArray& a = markers.markers(::ros::Time(1.0));
  std::vector<const visualization_msgs::Marker*> strips;
  for (int id = 0; find(a, "trail", id) != nullptr; ++id)
  {
    strips.push_back(find(a, "trail", id));
  }
  ASSERT_GE(strips.size(), 2u);
  std::size_t points = 0;
  for (std::size_t i = 0; i < strips.size(); ++i)
  {
    const visualization_msgs::Marker& m = *strips[i];
    EXPECT_GE(m.points.size(), 2u);
    EXPECT_LE(m.points.size(), ros_io::MachineMarkers::kTrailStripPoints);
    EXPECT_EQ(m.colors.size(), m.points.size());
    points += m.points.size() - (i > 0 ? 1 : 0);
    if (i > 0)
    {
      EXPECT_EQ(m.points.front().x, strips[i - 1]->points.back().x);
      EXPECT_EQ(m.points.front().y, strips[i - 1]->points.back().y);
    }
    for (std::size_t j = 1; j < m.points.size(); ++j)
    {
      const double step = std::hypot(m.points[j].x - m.points[j - 1].x,
                                     m.points[j].y - m.points[j - 1].y);
      EXPECT_GE(step, 0.005 - 1e-12);
      EXPECT_LT(step, 0.0055);
    }
  }
  EXPECT_EQ(points, kept);
  // The newest point is B's latest position to within the spacing.
  EXPECT_NEAR(strips.back()->points.back().x, state.b.x, 0.005);
  EXPECT_NEAR(strips.back()->points.back().y, state.b.y, 0.005);
}

TEST(MachineMarkers, TrailColouredByTheControllersDistanceToTheCurveWhilePrinting)
{
  // What the controller measured, not a second tracker of the visualizer's own: started
  // wherever B was first seen, that one drew a print of the simulator in red.
  const core::Geometry& g = test::referenceGeometry();
  const control::Trajectory curve(
      control::loadTrajectoryFile(test::shippedConfig("trajectories/default.yaml"), g).points);
  ros_io::MachineMarkers markers(g, curve, 1.0, "world", "drum", 100, 0.005);
  CdprState state;
  state.valid = true;
  state.b.z = 1.0;
  ControllerStatus status;
  const auto step = [&](double x, std::uint8_t phase, double distance_m)
  {
    status.phase = phase;
    status.distance_to_curve_m = distance_m;
    markers.setStatus(status);
    state.b.x = x;
    markers.setState(state);
  };
  step(0.00, ControllerStatus::PHASE_MOVING_TO_START, 0.0);
  step(0.01, ControllerStatus::PHASE_PRINTING, 0.001);
  step(0.02, ControllerStatus::PHASE_PRINTING, -0.03);
  step(0.03, ControllerStatus::PHASE_PAUSED, 0.0);
  const visualization_msgs::Marker* trail = find(markers.markers(::ros::Time(1.0)), "trail", 0);
  ASSERT_NE(trail, nullptr);
  ASSERT_EQ(trail->colors.size(), 4u);
  EXPECT_EQ(trail->colors[0].r, trail->colors[0].g);  // grey
  EXPECT_GT(trail->colors[1].g, 0.9f);                 // 1 mm: green
  EXPECT_LT(trail->colors[1].r, 0.1f);
  EXPECT_EQ(trail->colors[2].r, 1.0f);                 // 3 cm: red
  EXPECT_EQ(trail->colors[2].g, 0.0f);
  EXPECT_EQ(trail->colors[3].r, trail->colors[3].g);
}

TEST(MachineMarkers, WallsLieOnTheirPlanesAndSpanTheRoom)
{
  const core::Geometry& g = test::referenceGeometry();
  const control::Trajectory curve(
      control::loadTrajectoryFile(test::shippedConfig("trajectories/default.yaml"), g).points);
  ros_io::MachineMarkers markers(g, curve, 1.0, "world", "drum", 100, 0.005);
  const visualization_msgs::MarkerArray& a = markers.markers(::ros::Time(1.0));
  const std::array<const core::WallPlane*, 3> planes{{&g.walls.west, &g.walls.east, &g.walls.north}};
  for (int k = 0; k < 3; ++k)
  {
    const visualization_msgs::Marker* wall = find(a, "walls", k);
    ASSERT_NE(wall, nullptr);
    const Eigen::Vector3d centre(wall->pose.position.x, wall->pose.position.y, wall->pose.position.z);
    const Eigen::Quaterniond q(wall->pose.orientation.w, wall->pose.orientation.x,
                               wall->pose.orientation.y, wall->pose.orientation.z);
    // The room-side face is on the plane, the box's thin axis along the normal.
    const Eigen::Vector3d face = centre + 0.5 * wall->scale.x * (q * Eigen::Vector3d::UnitX());
    EXPECT_NEAR(planes[k]->signedDistance(face), 0.0, 1e-9) << k;
    // From the floor to above the pulleys.
    EXPECT_NEAR(centre.z() - 0.5 * wall->scale.z, 0.0, 1e-9) << k;
    EXPECT_GT(centre.z() + 0.5 * wall->scale.z, g.cables[0].pulley_axis_point.z());
  }
  // NORTH between WEST and EAST (x = -2.60 and 2.62); WEST reaches the NORTH wall (y = 3.15).
  const visualization_msgs::Marker& north = *find(a, "walls", 2);
  EXPECT_NEAR(north.scale.y, 5.22, 0.01);
  EXPECT_NEAR(north.pose.position.x, 0.01, 0.01);
  const visualization_msgs::Marker& west = *find(a, "walls", 0);
  EXPECT_NEAR(west.pose.position.y + 0.5 * west.scale.y, 3.15, 0.01);
}

TEST(DrumSensorFrames, VerticalLidarRaysLieInTheDrumXZPlane)
{
  const auto frames = ros_io::drumSensorFrames(test::referenceGeometry(), "drum");
  ASSERT_EQ(frames.size(), 4u);
  const auto& v = frames[2];
  EXPECT_EQ(v.child_frame_id, "lidar_vertical");
  const Eigen::Quaterniond q(v.transform.rotation.w, v.transform.rotation.x,
                             v.transform.rotation.y, v.transform.rotation.z);
  // Ray at theta = -90 deg in the lidar frame looks down the drum axis.
  const Eigen::Vector3d down = q * Eigen::Vector3d(0.0, -1.0, 0.0);
  EXPECT_NEAR(down.z(), -1.0, 1e-12);
  const Eigen::Vector3d ray = q * Eigen::Vector3d(std::cos(0.3), std::sin(0.3), 0.0);
  EXPECT_NEAR(ray.x(), std::cos(0.3), 1e-12);
  EXPECT_NEAR(ray.y(), 0.0, 1e-12);
  EXPECT_NEAR(ray.z(), std::sin(0.3), 1e-12);
  EXPECT_NEAR(v.transform.translation.x, 0.22, 1e-12);
}
