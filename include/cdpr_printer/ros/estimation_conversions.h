// Lidar estimators' structs (estimation/) <-> ROS messages, in one place.
#ifndef CDPR_PRINTER_ROS_ESTIMATION_CONVERSIONS_H
#define CDPR_PRINTER_ROS_ESTIMATION_CONVERSIONS_H

#include "cdpr_printer/estimation/height_estimator.h"
#include "cdpr_printer/estimation/scan.h"
#include "cdpr_printer/estimation/wall_localizer.h"

#include <cdpr_printer/HeightEstimate.h>
#include <cdpr_printer/LocalizationCandidate.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>

#include <Eigen/Geometry>

#include <string>

namespace cdpr_printer
{
namespace ros_io
{
/// A LaserScan as rplidar_ros publishes it: stamp = the first ray measured; time_increment
/// between rays (scan_time / (N - 1) when it is 0); a clockwise head measures the last index
/// first. Non-finite and zero ranges stay as they are (the estimators drop them).
estimation::LaserScan fromMsg(const sensor_msgs::LaserScan& msg, estimation::LidarId lidar,
                              bool clockwise);

/// Gravity direction in the drum frame from the IMU's specific force (+g up at rest), the
/// IMU frame turned into the drum frame by imu_to_drum. False for a non-finite or zero one.
bool gravityFromImu(const sensor_msgs::Imu& msg, const Eigen::Quaterniond& imu_to_drum,
                    Eigen::Vector3d* gravity_drum);

void toMsg(const estimation::Candidate& candidate, cdpr_printer::LocalizationCandidate* msg);

/// x, y, yaw (and their 3x3 covariance) into a 6x6 pose covariance (x y z roll pitch yaw);
/// z = z_m with variance z_variance (a large one when z is not known); roll and pitch are not
/// estimated here (large variances).
void toPoseMsg(const estimation::PlanarPose& pose, const Eigen::Matrix3d& covariance, double z_m,
               double z_variance, double stamp_s, const std::string& frame_id,
               geometry_msgs::PoseWithCovarianceStamped* msg);
/// Inverse of toPoseMsg for x, y, yaw (the yaw about z of the orientation).
estimation::PlanarPose fromPoseMsg(const geometry_msgs::PoseWithCovarianceStamped& msg);

/// On /cdpr/lidar_height (fictive = false: z of B) or /cdpr/fictive_height (true).
void toMsg(const estimation::HeightResult& result, bool fictive, double stamp_s,
           cdpr_printer::HeightEstimate* msg);

void toMsg(const pcl::PointCloud<pcl::PointXYZ>& cloud, double stamp_s,
           const std::string& frame_id, sensor_msgs::PointCloud2* msg);

}  // namespace ros_io
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ROS_ESTIMATION_CONVERSIONS_H
