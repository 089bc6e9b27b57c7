// Cost of the simulated drum sensors: one full lidar revolution, and one 10 ms step of the
// whole suite (3 lidar slices, IMU, cable accelerometers, distance, environment, people,
// deposition with relaxation). Target: << 10 ms per simulated 10 ms.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/drum_sensors.h"
#include "cdpr_printer/sim/sensors_config.h"

#include <benchmark/benchmark.h>

#include <cmath>

using namespace cdpr_printer;
using namespace cdpr_printer::sim;

namespace
{
const core::Geometry& geometry()
{
  static const core::Geometry g =
      core::loadGeometryFile(std::string(CDPR_CONFIG_DIR) + "/geometry/reference.yaml");
  return g;
}

DrumKinematics kinematicsAt(double t)
{
  DrumKinematics kin;
  kin.time_s = t;
  // B on a circle at 3 cm/s, drum swinging 1 deg and turning slowly.
  const double w = 0.03 / 1.0;
  kin.pose.b_world = Eigen::Vector3d(std::cos(w * t), std::sin(w * t), 1.0);
  kin.pose.drum_to_world = Eigen::AngleAxisd(0.05 * std::sin(0.1 * t), Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(0.0175 * std::sin(1.5 * t), Eigen::Vector3d::UnitX());
  for (auto& c : kin.cables)
  {
    c.tangent_world = Eigen::Vector3d(0.5, 0.4, 0.76).normalized();
    c.tension_n = 370.0;
    c.free_length_m = 2.5;
  }
  return kin;
}

// A printed structure under the path, so the vertical lidar and ray marching have work.
void preparePrint(DrumSensors& s)
{
  for (int k = 0; k < 20000; ++k)
  {
    const double t = k * 0.01;
    s.deposition().step(0.01, s.valveTip(kinematicsAt(t).pose), 1.0);
  }
  s.deposition().settle();
}
}  // namespace

static void BM_FullLidarScan(benchmark::State& state)
{
  const core::Geometry& g = geometry();
  DrumSensors s(g, loadSensorsConfigFile(defaultSensorsConfigPath(), g));
  preparePrint(s);
  LaserScanData scan;
  const LidarId id = static_cast<LidarId>(state.range(0));
  const auto pose_at = [](double t) { return kinematicsAt(t).pose; };
  s.lidar(id).generateScan(0.0, pose_at, s.room(), &scan);
  for (auto _ : state)
  {
    s.lidar(id).generateScan(0.0, pose_at, s.room(), &scan);
    benchmark::DoNotOptimize(scan.ranges.data());
  }
  state.SetLabel(s.lidar(id).config().name);
}
BENCHMARK(BM_FullLidarScan)
    ->Arg(kLidarNorth)
    ->Arg(kLidarSouth)
    ->Arg(kLidarVertical)
    ->Unit(benchmark::kMicrosecond);

static void BM_SensorStep10ms(benchmark::State& state)
{
  const core::Geometry& g = geometry();
  DrumSensors s(g, loadSensorsConfigFile(defaultSensorsConfigPath(), g));
  preparePrint(s);
  double t = 200.0;
  for (auto _ : state)
  {
    t += 0.01;
    const SensorStepResult r = s.step(kinematicsAt(t), 1.0, 0.01);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_SensorStep10ms)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
