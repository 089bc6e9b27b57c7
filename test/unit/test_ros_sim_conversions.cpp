// Simulated sensor structs -> ROS messages, field by field against the structs they come
// from; ground truth against a running simulated machine; the structure cloud read back
// with the standard PointCloud2 iterators. No master needed.
#include "cdpr_printer/ros/sim_conversions.h"
#include "cdpr_printer/sim/sensors_config.h"

#include <gtest/gtest.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>
#include <limits>
#include <map>
#include <utility>

#include "test_support.h"

namespace cdpr_printer
{
namespace ros_io
{
namespace
{
TEST(RosSimConversions, LaserScanIsCopiedAsRplidarPublishesIt)
{
  sim::LaserScanData scan;
  scan.stamp_s = 12.25;
  scan.angle_min = -static_cast<float>(M_PI);
  scan.angle_max = static_cast<float>(M_PI);
  scan.angle_increment = static_cast<float>(2.0 * M_PI / 4.0);
  scan.time_increment = 0.25f;
  scan.scan_time = 1.0f;
  scan.range_min = 0.15f;
  scan.range_max = 12.0f;
  scan.ranges = {1.0f, std::numeric_limits<float>::infinity(), 3.5f, 0.2f, 11.9f};
  scan.intensities = {47.0f, 0.0f, 10.0f, 20.0f, 30.0f};
  scan.sequence = 4242;
  sensor_msgs::LaserScan msg;
  toMsg(scan, "lidar_north", &msg);
  EXPECT_EQ(msg.header.stamp, ::ros::Time(12.25));
  EXPECT_EQ(msg.header.frame_id, "lidar_north");
  EXPECT_EQ(msg.header.seq, 4242u);
  EXPECT_EQ(msg.angle_min, scan.angle_min);
  EXPECT_EQ(msg.angle_max, scan.angle_max);
  EXPECT_EQ(msg.angle_increment, scan.angle_increment);
  EXPECT_EQ(msg.time_increment, scan.time_increment);
  EXPECT_EQ(msg.scan_time, scan.scan_time);
  EXPECT_EQ(msg.range_min, scan.range_min);
  EXPECT_EQ(msg.range_max, scan.range_max);
  EXPECT_EQ(msg.ranges, scan.ranges);
  EXPECT_EQ(msg.intensities, scan.intensities);
  // Reused for a shorter scan: no stale points remain.
  scan.ranges.resize(2);
  scan.intensities.resize(2);
  toMsg(scan, "lidar_north", &msg);
  EXPECT_EQ(msg.ranges.size(), 2u);
  EXPECT_EQ(msg.intensities.size(), 2u);
}

TEST(RosSimConversions, ImuKeepsQuaternionRatesAndDiagonalCovariances)
{
  sim::ImuSample s;
  s.stamp_s = 3.5;
  s.linear_acceleration = Eigen::Vector3d(0.1, -0.2, 9.81);
  s.angular_velocity = Eigen::Vector3d(0.01, 0.02, -0.03);
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()));
  s.accel_sigma = 0.02;
  s.gyro_sigma = 0.003;
  s.orientation_sigma_rad = 0.01;
  sensor_msgs::Imu msg;
  toMsg(s, "drum_imu", &msg);
  EXPECT_EQ(msg.header.stamp, ::ros::Time(3.5));
  EXPECT_EQ(msg.header.frame_id, "drum_imu");
  const Eigen::Quaterniond back(msg.orientation.w, msg.orientation.x, msg.orientation.y,
                                msg.orientation.z);
  EXPECT_EQ(back.coeffs(), s.orientation.coeffs());
  EXPECT_EQ(Eigen::Vector3d(msg.linear_acceleration.x, msg.linear_acceleration.y,
                            msg.linear_acceleration.z),
            s.linear_acceleration);
  EXPECT_EQ(Eigen::Vector3d(msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z),
            s.angular_velocity);
  const std::pair<const boost::array<double, 9>*, double> covariances[] = {
      {&msg.orientation_covariance, s.orientation_sigma_rad},
      {&msg.angular_velocity_covariance, s.gyro_sigma},
      {&msg.linear_acceleration_covariance, s.accel_sigma}};
  for (const auto& c : covariances)
  {
    for (int r = 0; r < 3; ++r)
    {
      for (int k = 0; k < 3; ++k)
      {
        EXPECT_DOUBLE_EQ((*c.first)[3 * r + k], r == k ? c.second * c.second : 0.0);
      }
    }
  }
}

TEST(RosSimConversions, CableAccelerationsPerCable)
{
  sim::CableAccelSample s;
  s.stamp_s = 7.0;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    s.specific_force[i] = Eigen::Vector3d(i + 0.5, -i - 0.25, 9.0 + i);
    s.valid[i] = i != 2;
  }
  cdpr_printer::CableAccelerations msg;
  toMsg(s, "drum", &msg);
  EXPECT_EQ(msg.header.stamp, ::ros::Time(7.0));
  EXPECT_EQ(msg.header.frame_id, "drum");
  for (int i = 0; i < core::kNumCables; ++i)
  {
    EXPECT_EQ(Eigen::Vector3d(msg.specific_force[i].x, msg.specific_force[i].y,
                              msg.specific_force[i].z),
              s.specific_force[i])
        << "cable " << i;
    EXPECT_EQ(static_cast<bool>(msg.valid[i]), s.valid[i]) << "cable " << i;
  }
}

TEST(RosSimConversions, DistanceAndEnvironment)
{
  sim::DistanceSample d;
  d.stamp_s = 1.5;
  d.range_m = 0.4375;
  d.min_range_m = 0.03;
  d.max_range_m = 2.0;
  sensor_msgs::Range range;
  toMsg(d, "valve", &range);
  EXPECT_EQ(range.header.stamp, ::ros::Time(1.5));
  EXPECT_EQ(range.header.frame_id, "valve");
  EXPECT_EQ(range.radiation_type, sensor_msgs::Range::INFRARED);
  EXPECT_FLOAT_EQ(range.range, 0.4375f);
  EXPECT_FLOAT_EQ(range.min_range, 0.03f);
  EXPECT_FLOAT_EQ(range.max_range, 2.0f);
  // Out of range is +inf in both (REP 117).
  d.range_m = std::numeric_limits<double>::infinity();
  toMsg(d, "valve", &range);
  EXPECT_TRUE(std::isinf(range.range) && range.range > 0);

  sim::EnvironmentSample e;
  e.stamp_s = 2.0;
  e.temperature_c = 23.5;
  e.relative_humidity_percent = 41.0;
  sensor_msgs::Temperature temperature;
  sensor_msgs::RelativeHumidity humidity;
  toMsg(e, "drum", &temperature, &humidity);
  EXPECT_EQ(temperature.header.stamp, ::ros::Time(2.0));
  EXPECT_EQ(humidity.header.stamp, ::ros::Time(2.0));
  EXPECT_EQ(temperature.header.frame_id, "drum");
  EXPECT_EQ(humidity.header.frame_id, "drum");
  EXPECT_DOUBLE_EQ(temperature.temperature, 23.5);
  // sensor_msgs/RelativeHumidity is a fraction.
  EXPECT_DOUBLE_EQ(humidity.relative_humidity, 0.41);
}

TEST(RosSimConversions, TruthIsThePlantsStateAfterSteps)
{
  const core::Geometry& geometry = test::referenceGeometry();
  sim::MachineSimulator machine(
      geometry, test::shippedPlantConfig(),
      sim::loadSensorsConfigFile(test::shippedConfig("sim/sensors.yaml"), geometry),
      sim::loadMachineConfigFile(test::shippedConfig("sim/machine.yaml"), geometry));
  const can::FrameSink sink = [](const can::Frame&) {};
  machine.start(sink);
  machine.setValveOpening(0.5);
  for (int k = 0; k < 20; ++k)
  {
    ASSERT_TRUE(machine.step(sink).plant.ok);
  }
  cdpr_printer::SimTruth msg;
  toTruthMsg(machine, "world", &msg);
  const sim::Plant& plant = machine.plant();
  EXPECT_EQ(msg.header.stamp, ::ros::Time(machine.time()));
  EXPECT_EQ(msg.header.frame_id, "world");
  EXPECT_EQ(Eigen::Vector3d(msg.b.x, msg.b.y, msg.b.z), plant.position());
  EXPECT_EQ(Eigen::Vector3d(msg.b_velocity.x, msg.b_velocity.y, msg.b_velocity.z),
            plant.velocity());
  const Eigen::Quaterniond q(msg.drum_orientation.w, msg.drum_orientation.x,
                             msg.drum_orientation.y, msg.drum_orientation.z);
  EXPECT_EQ(q.coeffs(), plant.drumAttitude().coeffs());
  EXPECT_EQ(Eigen::Vector3d(msg.drum_angular_velocity.x, msg.drum_angular_velocity.y,
                            msg.drum_angular_velocity.z),
            plant.angularVelocityWorld());
  int slack_count = 0;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    EXPECT_EQ(msg.free_length_m[i], plant.freeLength(i)) << i;
    EXPECT_EQ(msg.payout_m[i], plant.payout(i)) << i;
    EXPECT_EQ(msg.drum_radius_m[i], plant.effectiveDrumRadius(i)) << i;
    EXPECT_EQ(msg.motor_angle_rad[i], plant.motorAngles()[i]) << i;
    EXPECT_EQ(msg.tension_n[i], plant.tensionAtB(i)) << i;
    EXPECT_EQ(static_cast<bool>(msg.slack[i]), plant.slack(i)) << i;
    slack_count += msg.slack[i] ? 1 : 0;
  }
  EXPECT_EQ(msg.slack_cable, plant.slackestCable());
  EXPECT_EQ(slack_count, 1);
  EXPECT_TRUE(msg.slack[msg.slack_cable]);
  EXPECT_EQ(msg.powder_mass_kg, plant.powderMass());
  EXPECT_EQ(msg.load_mass_kg, plant.loadMass());
  EXPECT_EQ(msg.valve_opening, plant.valveOpening());
  EXPECT_DOUBLE_EQ(msg.valve_opening, 0.5);
  EXPECT_EQ(msg.deposited_mass_kg, machine.depositedMass());
  EXPECT_GT(msg.deposited_mass_kg, 0.0);
  EXPECT_EQ(static_cast<bool>(msg.light_barrier_interrupted), machine.lightBarrierInterrupted());
}

TEST(RosSimConversions, StructureCloudHoldsExactlyTheCellsAboveTheThreshold)
{
  sim::HeightMap map(-1.0, -1.0, 1.0, 1.0, 0.1, 30.0);
  // Three columns of known volume; no relaxation, so the heights stay as deposited.
  ASSERT_TRUE(map.addVolume(0.05, 0.05, 0.1 * 0.1 * 0.02));
  ASSERT_TRUE(map.addVolume(-0.55, 0.35, 0.1 * 0.1 * 0.005));
  ASSERT_TRUE(map.addVolume(0.75, -0.95, 0.1 * 0.1 * 0.0001));
  std::map<std::pair<int, int>, double> expected;
  for (int j = 0; j < map.ny(); ++j)
  {
    for (int i = 0; i < map.nx(); ++i)
    {
      if (map.cellHeight(i, j) > 0.001)
      {
        expected[{i, j}] = map.cellHeight(i, j);
      }
    }
  }
  ASSERT_EQ(expected.size(), 2u);

  sensor_msgs::PointCloud2 msg;
  toPointCloud(map, 0.001, 42.5, "world", &msg);
  EXPECT_EQ(msg.header.stamp, ::ros::Time(42.5));
  EXPECT_EQ(msg.header.frame_id, "world");
  EXPECT_EQ(msg.height, 1u);
  ASSERT_EQ(msg.width, expected.size());
  EXPECT_EQ(msg.data.size(), static_cast<std::size_t>(msg.row_step) * msg.height);
  sensor_msgs::PointCloud2ConstIterator<float> x(msg, "x"), y(msg, "y"), z(msg, "z");
  std::size_t found = 0;
  for (; x != x.end(); ++x, ++y, ++z)
  {
    int i = -1, j = -1;
    ASSERT_TRUE(map.cellOf(*x, *y, &i, &j)) << *x << " " << *y;
    const Eigen::Vector2d c = map.cellCentre(i, j);
    EXPECT_NEAR(*x, c.x(), 1e-6);
    EXPECT_NEAR(*y, c.y(), 1e-6);
    ASSERT_EQ(expected.count({i, j}), 1u) << i << " " << j;
    EXPECT_FLOAT_EQ(*z, static_cast<float>(expected[{i, j}]));
    ++found;
  }
  EXPECT_EQ(found, expected.size());

  // An empty floor: a valid, empty cloud.
  sim::HeightMap empty(-1.0, -1.0, 1.0, 1.0, 0.1, 30.0);
  toPointCloud(empty, 0.001, 1.0, "world", &msg);
  EXPECT_EQ(msg.width, 0u);
  EXPECT_TRUE(msg.data.empty());
}

}  // namespace
}  // namespace ros_io
}  // namespace cdpr_printer
