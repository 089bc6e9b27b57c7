// The sensors configuration: the shipped file loads with its values, bad values are
// rejected with file, key, value and reason; the whole sensor suite is deterministic.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/drum_sensors.h"
#include "cdpr_printer/sim/sensors_config.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

using namespace cdpr_printer;
using namespace cdpr_printer::sim;

namespace
{
core::Geometry geometry()
{
  return core::loadGeometryFile(std::string(CDPR_CONFIG_DIR) + "/geometry/reference.yaml");
}

std::string shipped()
{
  std::ifstream in(std::string(CDPR_CONFIG_DIR) + "/sim/sensors.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string replaced(const std::string& text, const std::string& from, const std::string& to)
{
  std::string s = text;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}
}  // namespace

TEST(SensorsConfig, ShippedFileLoads)
{
  const core::Geometry g = geometry();
  const SensorsConfig c =
      loadSensorsConfigFile(std::string(CDPR_CONFIG_DIR) + "/sim/sensors.yaml", g);
  EXPECT_EQ(c.seed, 42u);
  EXPECT_EQ(c.lidar_north.points_per_revolution, 720);
  EXPECT_DOUBLE_EQ(c.lidar_south.range_max_m, 12.0);
  EXPECT_DOUBLE_EQ(c.lidar_vertical.range_sigma_rel, 0.01);
  EXPECT_DOUBLE_EQ(c.lidar_south.phase_s, 0.333);
  EXPECT_EQ(c.lidar_vertical.position_drum, g.platform.lidar_vertical.position_m);
  EXPECT_EQ(c.room.people_count, 4);
  EXPECT_DOUBLE_EQ(c.room.barrier_y_m, -2.3);
  EXPECT_DOUBLE_EQ(c.deposition.repose_angle_deg, 22.0);
  EXPECT_DOUBLE_EQ(c.deposition.bulk_density_kg_per_m3, 1500.0);
  EXPECT_DOUBLE_EQ(c.distance.below_b_m, g.platform.valve_below_b_m);
  EXPECT_DOUBLE_EQ(c.imu.accel_bias.z(), 0.05);
  // Vertical lidar: its y axis is the drum's z.
  EXPECT_TRUE((c.lidar_vertical.lidar_to_drum * Eigen::Vector3d::UnitY())
                  .isApprox(Eigen::Vector3d::UnitZ(), 1e-12));
}

TEST(SensorsConfig, BadValueNamesFileKeyValueReason)
{
  const core::Geometry g = geometry();
  const std::string bad =
      replaced(shipped(), "dropout_probability: 0.01", "dropout_probability: 1.5");
  try
  {
    loadSensorsConfigString(bad, "bad_sensors.yaml", g);
    FAIL() << "accepted a dropout probability of 1.5";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.file(), "bad_sensors.yaml");
    EXPECT_EQ(e.key(), "sensors.lidar.dropout_probability");
    EXPECT_EQ(e.value(), "1.5");
    EXPECT_FALSE(e.reason().empty());
  }
  // A misspelt key, a barrier inside the drum's reach, a NaN, visitors across the barrier.
  EXPECT_THROW(
      loadSensorsConfigString(replaced(shipped(), "range_quantum:", "range_quantun:"), "x.yaml", g),
      core::ConfigError);
  EXPECT_THROW(loadSensorsConfigString(replaced(shipped(), "y: -2.3", "y: -1.9"), "x.yaml", g),
               core::ConfigError);
  EXPECT_THROW(loadSensorsConfigString(
                   replaced(shipped(), "bulk_density: 1500.0", "bulk_density: .nan"), "x.yaml", g),
               core::ConfigError);
  EXPECT_THROW(
      loadSensorsConfigString(replaced(shipped(), "zone_y: [-6.5, -2.9]", "zone_y: [-6.5, -2.0]"),
                              "x.yaml", g),
      core::ConfigError);
  EXPECT_THROW(loadSensorsConfigFile("/nonexistent/sensors.yaml", g), core::ConfigError);
}

TEST(SensorsConfig, UnknownKeysAnywhereAndDuplicatesAreRejected)
{
  const core::Geometry g = geometry();
  try
  {
    loadSensorsConfigString(replaced(shipped(), "range_quantum:", "range_quantun:"), "x.yaml", g);
    FAIL() << "misspelt key accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.key(), "sensors.lidar.range_quantun");
    EXPECT_NE(e.reason().find("did you mean \"range_quantum\""), std::string::npos) << e.what();
  }
  try
  {
    loadSensorsConfigString(shipped() + "extra_top_level: 1\n", "x.yaml", g);
    FAIL() << "unknown top-level key accepted";
  }
  catch (const core::ConfigError& e)
  {
    EXPECT_EQ(e.key(), "extra_top_level");
  }
  EXPECT_THROW(loadSensorsConfigString(shipped() + "sensors: {}\n", "x.yaml", g),
               core::ConfigError);
}

TEST(DrumSensorsSuite, DeterministicForASeedAndEverySensorAtItsRate)
{
  const core::Geometry g = geometry();
  SensorsConfig c = loadSensorsConfigFile(defaultSensorsConfigPath(), g);
  DrumSensors a(g, c), b(g, c);
  DrumKinematics kin;
  kin.pose.b_world = Eigen::Vector3d(0.1, 0.2, 1.0);
  for (auto& cs : kin.cables)
  {
    cs.tangent_world = Eigen::Vector3d(0.5, 0.5, 0.7).normalized();
    cs.tension_n = 300.0;
    cs.free_length_m = 3.0;
  }
  int imu = 0, cable = 0, dist = 0, env = 0;
  std::array<int, 3> scans = {0, 0, 0};
  double powder = 0.0;
  for (int k = 0; k <= 300; ++k)
  {
    kin.time_s = k * 0.01;
    kin.pose.b_world.x() = 0.1 + 0.03 * kin.time_s;  // 3 cm/s
    const SensorStepResult ra = a.step(kin, 1.0, 0.01);
    const SensorStepResult rb = b.step(kin, 1.0, 0.01);
    imu += ra.imu;
    cable += ra.cable_accel;
    dist += ra.distance;
    env += ra.environment;
    for (int l = 0; l < 3; ++l)
    {
      scans[l] += ra.scan[l];
    }
    powder += ra.deposited_kg;
    ASSERT_EQ(ra.imu, rb.imu);
    ASSERT_EQ(a.imuSample().linear_acceleration, b.imuSample().linear_acceleration);
    ASSERT_EQ(a.cableAccelSample().specific_force[2], b.cableAccelSample().specific_force[2]);
    ASSERT_EQ(a.distanceSample().range_m, b.distanceSample().range_m);
  }
  EXPECT_EQ(imu, 301);
  EXPECT_EQ(cable, 301);
  EXPECT_EQ(dist, 151);
  EXPECT_EQ(env, 4);
  // 3 s: the first revolutions start at 0, 1/3 and 2/3 s; two complete each (at +1 s, +2 s).
  EXPECT_EQ(scans[0], 3);  // revolutions ending at 1, 2, 3 s
  EXPECT_EQ(scans[1], 2);
  EXPECT_EQ(scans[2], 2);
  for (int l = 0; l < 3; ++l)
  {
    const LaserScanData& sa = a.scan(static_cast<LidarId>(l));
    const LaserScanData& sb = b.scan(static_cast<LidarId>(l));
    for (std::size_t i = 0; i < sa.ranges.size(); ++i)
    {
      ASSERT_TRUE(sa.ranges[i] == sb.ranges[i] ||
                  (std::isinf(sa.ranges[i]) && std::isinf(sb.ranges[i])));
    }
  }
  EXPECT_NEAR(powder, 0.0056 * 3.01, 1e-9);
  EXPECT_NEAR(a.deposition().totalMass(), powder, 1e-9 * powder);
  // Distance sensor: valve tip 0.25 m above the floor (B at 1.0, tip 0.75 below), heap below.
  const double heap = a.deposition().heightAt(a.valveTip(kin.pose).x(), a.valveTip(kin.pose).y());
  EXPECT_NEAR(a.distance().trueRange(kin.pose, a.room()), 0.25 - heap, 1e-9);
}
