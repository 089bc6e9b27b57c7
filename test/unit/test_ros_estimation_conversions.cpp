// Lidar estimators <-> ROS messages: LaserScan ray times (clockwise head), gravity from the
// IMU, candidates, poses with covariance (round trip), heights, clouds.
#include "cdpr_printer/ros/estimation_conversions.h"

#include <gtest/gtest.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>
#include <limits>

using namespace cdpr_printer;
namespace est = cdpr_printer::estimation;

TEST(EstimationConversions, LaserScanOfAClockwiseHead)
{
  sensor_msgs::LaserScan msg;
  msg.header.stamp = ::ros::Time(12.5);
  msg.angle_min = -M_PI;
  msg.angle_increment = 2.0 * M_PI / 719.0;
  msg.time_increment = 1.0 / 719.0;
  msg.scan_time = 1.0;
  msg.range_min = 0.15f;
  msg.range_max = 12.0f;
  msg.ranges.assign(720, 2.0f);
  msg.ranges[3] = std::numeric_limits<float>::infinity();
  const est::LaserScan s = ros_io::fromMsg(msg, est::LidarId::kSouth, true);
  EXPECT_EQ(s.lidar, est::LidarId::kSouth);
  EXPECT_EQ(s.size(), 720);
  EXPECT_DOUBLE_EQ(s.stamp_s, 12.5);
  EXPECT_NEAR(s.angle(719), M_PI, 1e-6);
  EXPECT_DOUBLE_EQ(s.range_min, 0.15f);
  EXPECT_TRUE(std::isinf(s.ranges[3]));
  // The last index is measured first, at the stamp; index 0 one revolution later.
  EXPECT_NEAR(s.rayTime(719), 12.5, 1e-9);
  EXPECT_NEAR(s.rayTime(0), 13.5, 1e-6);
  const est::LaserScan ccw = ros_io::fromMsg(msg, est::LidarId::kSouth, false);
  EXPECT_NEAR(ccw.rayTime(0), 12.5, 1e-9);
  // No time_increment: from scan_time.
  msg.time_increment = 0.0f;
  EXPECT_NEAR(ros_io::fromMsg(msg, est::LidarId::kNorth, true).rayTime(0), 13.5, 1e-6);
  // Neither: all rays at the stamp.
  msg.scan_time = 0.0f;
  EXPECT_TRUE(ros_io::fromMsg(msg, est::LidarId::kNorth, true).time_offset_s.empty());
}

TEST(EstimationConversions, GravityFromTheImu)
{
  sensor_msgs::Imu msg;
  msg.linear_acceleration.x = 0.1;
  msg.linear_acceleration.y = 0.0;
  msg.linear_acceleration.z = 9.8;
  Eigen::Vector3d g;
  ASSERT_TRUE(ros_io::gravityFromImu(msg, Eigen::Quaterniond::Identity(), &g));
  EXPECT_NEAR((g - Eigen::Vector3d(-0.1, 0.0, -9.8).normalized()).norm(), 0.0, 1e-12);
  // An IMU mounted upside down about x.
  const Eigen::Quaterniond flip(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  msg.linear_acceleration.z = -9.8;
  ASSERT_TRUE(ros_io::gravityFromImu(msg, flip, &g));
  EXPECT_NEAR((g - Eigen::Vector3d(-0.1, 0.0, -9.8).normalized()).norm(), 0.0, 1e-12);
  msg.linear_acceleration.x = std::nan("");
  EXPECT_FALSE(ros_io::gravityFromImu(msg, flip, &g));
  msg.linear_acceleration.x = msg.linear_acceleration.y = msg.linear_acceleration.z = 0.0;
  EXPECT_FALSE(ros_io::gravityFromImu(msg, flip, &g));
}

TEST(EstimationConversions, PoseRoundTripAndCovarianceLayout)
{
  est::PlanarPose p{0.3, -1.2, -0.07};
  Eigen::Matrix3d cov;
  cov << 4e-6, 1e-7, 2e-8, 1e-7, 9e-6, 3e-8, 2e-8, 3e-8, 1e-6;
  geometry_msgs::PoseWithCovarianceStamped msg;
  ros_io::toPoseMsg(p, cov, 1.05, 2.5e-5, 7.25, "world", &msg);
  EXPECT_DOUBLE_EQ(msg.header.stamp.toSec(), 7.25);
  EXPECT_EQ(msg.header.frame_id, "world");
  EXPECT_DOUBLE_EQ(msg.pose.pose.position.z, 1.05);
  const est::PlanarPose back = ros_io::fromPoseMsg(msg);
  EXPECT_DOUBLE_EQ(back.x, p.x);
  EXPECT_DOUBLE_EQ(back.y, p.y);
  EXPECT_NEAR(back.yaw, p.yaw, 1e-15);
  const auto& c = msg.pose.covariance;
  EXPECT_DOUBLE_EQ(c[0], 4e-6);
  EXPECT_DOUBLE_EQ(c[1], 1e-7);
  EXPECT_DOUBLE_EQ(c[5], 2e-8);
  EXPECT_DOUBLE_EQ(c[7], 9e-6);
  EXPECT_DOUBLE_EQ(c[11], 3e-8);
  EXPECT_DOUBLE_EQ(c[30], 2e-8);
  EXPECT_DOUBLE_EQ(c[35], 1e-6);
  EXPECT_DOUBLE_EQ(c[14], 2.5e-5);
  EXPECT_GT(c[21], 1.0);  // roll, pitch: not estimated here
  EXPECT_GT(c[28], 1.0);
  const double n = msg.pose.pose.orientation.w * msg.pose.pose.orientation.w +
                   msg.pose.pose.orientation.z * msg.pose.pose.orientation.z;
  EXPECT_NEAR(n, 1.0, 1e-15);
}

TEST(EstimationConversions, CandidateHeightAndCloud)
{
  est::Candidate c;
  c.pose = est::PlanarPose{1.0, 2.0, 0.01};
  c.c.wall = est::Wall::kNorth;
  c.d.wall = est::Wall::kEast;
  c.d.lidar = est::LidarId::kSouth;
  c.c.variance = 1e-4;
  c.d.variance = 2e-4;
  cdpr_printer::LocalizationCandidate m;
  ros_io::toMsg(c, &m);
  EXPECT_EQ(m.wall_c, "NORTH");
  EXPECT_EQ(m.wall_d, "EAST");
  EXPECT_EQ(m.lidar_c, "north");
  EXPECT_EQ(m.lidar_d, "south");
  EXPECT_DOUBLE_EQ(m.x, 1.0);
  EXPECT_DOUBLE_EQ(m.yaw_rad, 0.01);
  EXPECT_DOUBLE_EQ(m.variance_d_m2, 2e-4);

  est::HeightResult r;
  r.ok = true;
  r.z_m = 1.2;
  r.variance_m2 = 1e-6;
  r.floor_points = 40;
  r.fictive_height_m = 0.3;
  r.fictive_variance_m2 = 4e-6;
  r.structure_points = 7;
  cdpr_printer::HeightEstimate h, f;
  ros_io::toMsg(r, false, 3.0, &h);
  ros_io::toMsg(r, true, 3.0, &f);
  EXPECT_TRUE(h.valid);
  EXPECT_DOUBLE_EQ(h.height_m, 1.2);
  EXPECT_EQ(h.points_used, 40u);
  EXPECT_DOUBLE_EQ(f.height_m, 0.3);
  EXPECT_DOUBLE_EQ(f.variance_m2, 4e-6);
  EXPECT_EQ(f.points_used, 7u);

  pcl::PointCloud<pcl::PointXYZ> cloud;
  cloud.push_back(pcl::PointXYZ(1.0f, 2.0f, 3.0f));
  cloud.push_back(pcl::PointXYZ(-1.0f, 0.5f, 0.25f));
  sensor_msgs::PointCloud2 pc;
  ros_io::toMsg(cloud, 4.0, "world", &pc);
  ASSERT_EQ(pc.width, 2u);
  sensor_msgs::PointCloud2ConstIterator<float> x(pc, "x"), y(pc, "y"), z(pc, "z");
  EXPECT_FLOAT_EQ(*x, 1.0f);
  ++x;
  ++y;
  ++z;
  EXPECT_FLOAT_EQ(*x, -1.0f);
  EXPECT_FLOAT_EQ(*y, 0.5f);
  EXPECT_FLOAT_EQ(*z, 0.25f);
}
