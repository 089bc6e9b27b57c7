#include "cdpr_printer/ros/estimation_conversions.h"

#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>

namespace cdpr_printer
{
namespace ros_io
{
namespace
{
// Variance given to what a message carries but the estimator does not know (m^2, rad^2).
constexpr double kUnknownVariance = 1e6;
}  // namespace

estimation::LaserScan fromMsg(const sensor_msgs::LaserScan& msg, estimation::LidarId lidar,
                              bool clockwise)
{
  return estimation::scanFromDriver(lidar, msg.header.stamp.toSec(), msg.angle_min,
                                    msg.angle_increment, msg.time_increment, msg.scan_time,
                                    msg.range_min, msg.range_max, msg.ranges, clockwise);
}

bool gravityFromImu(const sensor_msgs::Imu& msg, const Eigen::Quaterniond& imu_to_drum,
                    Eigen::Vector3d* gravity_drum)
{
  const Eigen::Vector3d f(msg.linear_acceleration.x, msg.linear_acceleration.y,
                          msg.linear_acceleration.z);
  return estimation::gravityFromSpecificForce(imu_to_drum * f, gravity_drum);
}

void toMsg(const estimation::Candidate& c, cdpr_printer::LocalizationCandidate* msg)
{
  msg->x = c.pose.x;
  msg->y = c.pose.y;
  msg->yaw_rad = c.pose.yaw;
  msg->wall_c = estimation::wallName(c.c.wall);
  msg->wall_d = estimation::wallName(c.d.wall);
  msg->lidar_c = estimation::lidarName(c.c.lidar);
  msg->lidar_d = estimation::lidarName(c.d.lidar);
  msg->variance_c_m2 = c.c.variance;
  msg->variance_d_m2 = c.d.variance;
}

void toPoseMsg(const estimation::PlanarPose& pose, const Eigen::Matrix3d& covariance, double z_m,
               double z_variance, double stamp_s, const std::string& frame_id,
               geometry_msgs::PoseWithCovarianceStamped* msg)
{
  msg->header.stamp = ::ros::Time(stamp_s);
  msg->header.frame_id = frame_id;
  msg->pose.pose.position.x = pose.x;
  msg->pose.pose.position.y = pose.y;
  msg->pose.pose.position.z = z_m;
  msg->pose.pose.orientation.w = std::cos(0.5 * pose.yaw);
  msg->pose.pose.orientation.x = 0.0;
  msg->pose.pose.orientation.y = 0.0;
  msg->pose.pose.orientation.z = std::sin(0.5 * pose.yaw);
  auto& c = msg->pose.covariance;
  c.fill(0.0);
  const int index[3] = {0, 1, 5};  // x, y, yaw in the 6x6 (x y z roll pitch yaw)
  for (int i = 0; i < 3; ++i)
  {
    for (int j = 0; j < 3; ++j)
    {
      c[6 * index[i] + index[j]] = covariance(i, j);
    }
  }
  c[6 * 2 + 2] = z_variance;
  c[6 * 3 + 3] = c[6 * 4 + 4] = kUnknownVariance;
}

estimation::PlanarPose fromPoseMsg(const geometry_msgs::PoseWithCovarianceStamped& msg)
{
  const auto& q = msg.pose.pose.orientation;
  estimation::PlanarPose p;
  p.x = msg.pose.pose.position.x;
  p.y = msg.pose.pose.position.y;
  p.yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
  return p;
}

void toMsg(const estimation::HeightResult& r, bool fictive, double stamp_s,
           cdpr_printer::HeightEstimate* msg)
{
  msg->header.stamp = ::ros::Time(stamp_s);
  msg->header.frame_id = "world";
  msg->valid = r.ok;
  msg->height_m = fictive ? r.fictive_height_m : r.z_m;
  msg->variance_m2 = fictive ? r.fictive_variance_m2 : r.variance_m2;
  msg->points_used = static_cast<uint32_t>(fictive ? r.structure_points : r.floor_points);
  msg->text = r.message;
}

void toMsg(const pcl::PointCloud<pcl::PointXYZ>& cloud, double stamp_s,
           const std::string& frame_id, sensor_msgs::PointCloud2* msg)
{
  msg->header.stamp = ::ros::Time(stamp_s);
  msg->header.frame_id = frame_id;
  sensor_msgs::PointCloud2Modifier modifier(*msg);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(cloud.size());
  msg->height = 1;
  msg->width = static_cast<uint32_t>(cloud.size());
  sensor_msgs::PointCloud2Iterator<float> x(*msg, "x"), y(*msg, "y"), z(*msg, "z");
  for (const pcl::PointXYZ& p : cloud.points)
  {
    *x = p.x;
    *y = p.y;
    *z = p.z;
    ++x;
    ++y;
    ++z;
  }
}

}  // namespace ros_io
}  // namespace cdpr_printer
