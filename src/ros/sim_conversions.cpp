#include "cdpr_printer/ros/sim_conversions.h"

#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>

namespace cdpr_printer
{
namespace ros_io
{
namespace
{
void toVector3(const Eigen::Vector3d& v, geometry_msgs::Vector3* msg)
{
  msg->x = v.x();
  msg->y = v.y();
  msg->z = v.z();
}

void diagonalCovariance(double sigma, boost::array<double, 9>* covariance)
{
  covariance->fill(0.0);
  (*covariance)[0] = (*covariance)[4] = (*covariance)[8] = sigma * sigma;
}
}  // namespace

void toMsg(const sim::LaserScanData& scan, const std::string& frame_id, sensor_msgs::LaserScan* msg)
{
  msg->header.stamp = ::ros::Time(scan.stamp_s);
  msg->header.frame_id = frame_id;
  msg->header.seq = static_cast<uint32_t>(scan.sequence);
  msg->angle_min = scan.angle_min;
  msg->angle_max = scan.angle_max;
  msg->angle_increment = scan.angle_increment;
  msg->time_increment = scan.time_increment;
  msg->scan_time = scan.scan_time;
  msg->range_min = scan.range_min;
  msg->range_max = scan.range_max;
  msg->ranges = scan.ranges;
  msg->intensities = scan.intensities;
}

void toMsg(const sim::ImuSample& sample, const std::string& frame_id, sensor_msgs::Imu* msg)
{
  msg->header.stamp = ::ros::Time(sample.stamp_s);
  msg->header.frame_id = frame_id;
  msg->orientation.w = sample.orientation.w();
  msg->orientation.x = sample.orientation.x();
  msg->orientation.y = sample.orientation.y();
  msg->orientation.z = sample.orientation.z();
  toVector3(sample.angular_velocity, &msg->angular_velocity);
  toVector3(sample.linear_acceleration, &msg->linear_acceleration);
  diagonalCovariance(sample.orientation_sigma_rad, &msg->orientation_covariance);
  diagonalCovariance(sample.gyro_sigma, &msg->angular_velocity_covariance);
  diagonalCovariance(sample.accel_sigma, &msg->linear_acceleration_covariance);
}

void toMsg(const sim::CableAccelSample& sample, const std::string& frame_id,
           cdpr_printer::CableAccelerations* msg)
{
  msg->header.stamp = ::ros::Time(sample.stamp_s);
  msg->header.frame_id = frame_id;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    toVector3(sample.specific_force[i], &msg->specific_force[i]);
    msg->valid[i] = sample.valid[i];
  }
}

void toMsg(const sim::DistanceSample& sample, const std::string& frame_id, sensor_msgs::Range* msg)
{
  msg->header.stamp = ::ros::Time(sample.stamp_s);
  msg->header.frame_id = frame_id;
  msg->radiation_type = sensor_msgs::Range::INFRARED;
  msg->field_of_view = 0.05f;
  msg->min_range = static_cast<float>(sample.min_range_m);
  msg->max_range = static_cast<float>(sample.max_range_m);
  msg->range = static_cast<float>(sample.range_m);
}

void toMsg(const sim::EnvironmentSample& sample, const std::string& frame_id,
           sensor_msgs::Temperature* temperature, sensor_msgs::RelativeHumidity* humidity)
{
  temperature->header.stamp = humidity->header.stamp = ::ros::Time(sample.stamp_s);
  temperature->header.frame_id = humidity->header.frame_id = frame_id;
  temperature->temperature = sample.temperature_c;
  temperature->variance = 0.0;
  // sensor_msgs/RelativeHumidity is a fraction, 0..1.
  humidity->relative_humidity = sample.relative_humidity_percent / 100.0;
  humidity->variance = 0.0;
}

void toTruthMsg(const sim::MachineSimulator& machine, const std::string& frame_id,
                cdpr_printer::SimTruth* msg)
{
  const sim::Plant& plant = machine.plant();
  msg->header.stamp = ::ros::Time(machine.time());
  msg->header.frame_id = frame_id;
  msg->b.x = plant.position().x();
  msg->b.y = plant.position().y();
  msg->b.z = plant.position().z();
  toVector3(plant.velocity(), &msg->b_velocity);
  const Eigen::Quaterniond& q = plant.drumAttitude();
  msg->drum_orientation.w = q.w();
  msg->drum_orientation.x = q.x();
  msg->drum_orientation.y = q.y();
  msg->drum_orientation.z = q.z();
  toVector3(plant.angularVelocityWorld(), &msg->drum_angular_velocity);
  for (int i = 0; i < core::kNumCables; ++i)
  {
    msg->free_length_m[i] = plant.freeLength(i);
    msg->payout_m[i] = plant.payout(i);
    msg->drum_radius_m[i] = plant.effectiveDrumRadius(i);
    msg->motor_angle_rad[i] = plant.motorAngles()[i];
    msg->tension_n[i] = plant.tensionAtB(i);
    msg->slack[i] = plant.slack(i);
  }
  msg->slack_cable = static_cast<int8_t>(plant.slackestCable());
  msg->powder_mass_kg = plant.powderMass();
  msg->load_mass_kg = plant.loadMass();
  msg->valve_opening = plant.valveOpening();
  msg->deposited_mass_kg = machine.depositedMass();
  msg->light_barrier_interrupted = machine.lightBarrierInterrupted();
}

void toPointCloud(const sim::HeightMap& map, double min_height_m, double stamp_s,
                  const std::string& frame_id, sensor_msgs::PointCloud2* msg)
{
  std::size_t count = 0;
  for (double h : map.heights())
  {
    count += h > min_height_m ? 1 : 0;
  }
  msg->header.stamp = ::ros::Time(stamp_s);
  msg->header.frame_id = frame_id;
  sensor_msgs::PointCloud2Modifier modifier(*msg);
  modifier.setPointCloud2FieldsByString(1, "xyz");
  modifier.resize(count);
  msg->height = 1;
  msg->width = static_cast<uint32_t>(count);
  sensor_msgs::PointCloud2Iterator<float> x(*msg, "x"), y(*msg, "y"), z(*msg, "z");
  for (int j = 0; j < map.ny(); ++j)
  {
    for (int i = 0; i < map.nx(); ++i)
    {
      const double h = map.cellHeight(i, j);
      if (h > min_height_m)
      {
        const Eigen::Vector2d c = map.cellCentre(i, j);
        *x = static_cast<float>(c.x());
        *y = static_cast<float>(c.y());
        *z = static_cast<float>(h);
        ++x;
        ++y;
        ++z;
      }
    }
  }
}

}  // namespace ros_io
}  // namespace cdpr_printer
