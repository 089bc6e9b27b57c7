// Cost of the lidar estimators on simulated scans of the reference room: `localize` of
// 3 scans x 2 lidars (start-up identification and refinement), tracking, the height.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/height_estimator.h"
#include "cdpr_printer/estimation/wall_localizer.h"
#include "cdpr_printer/sim/lidar_sim.h"
#include "cdpr_printer/sim/room.h"
#include "cdpr_printer/sim/sensors_config.h"

#include <benchmark/benchmark.h>

#include <Eigen/Geometry>

#include <vector>

using namespace cdpr_printer;
using estimation::LidarId;

namespace
{
struct Fixture
{
  core::Geometry geometry = core::loadGeometryFile(std::string(CDPR_CONFIG_DIR) +
                                                   "/geometry/reference.yaml");
  estimation::LidarEstimationConfig config = estimation::loadLidarEstimationConfigFile(
      std::string(CDPR_CONFIG_DIR) + "/estimation.yaml");
  std::vector<estimation::LaserScan> scans;
  std::vector<estimation::ScanInput> inputs;
  estimation::LaserScan vertical;
  Eigen::Vector3d gravity;

  Fixture()
  {
    sim::RoomConfig room_config;
    room_config.people_count = 0;
    const sim::Room room(geometry, room_config, 1);
    const sim::SensorsConfig sc = sim::defaultSensorsConfig(geometry);
    sim::DrumPose pose;
    pose.b_world = Eigen::Vector3d(0.3, 0.4, 1.1);
    pose.drum_to_world = Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitZ()) *
                         Eigen::AngleAxisd(0.005, Eigen::Vector3d::UnitX());
    gravity = pose.drum_to_world.conjugate() * Eigen::Vector3d(0, 0, -1);
    auto make = [&](const sim::LidarConfig& c, LidarId id, double t0, std::uint64_t seed)
    {
      sim::LidarSim lidar(c, seed);
      sim::LaserScanData d;
      lidar.generateScan(t0, [&](double) { return pose; }, room, &d);
      estimation::LaserScan s;
      s.lidar = id;
      s.stamp_s = d.stamp_s;
      s.angle_min = d.angle_min;
      s.angle_increment = d.angle_increment;
      s.range_min = d.range_min;
      s.range_max = d.range_max;
      s.ranges = d.ranges;
      s.time_offset_s = d.time_offset_s;
      return s;
    };
    for (int k = 0; k < 3; ++k)
    {
      scans.push_back(make(sc.lidar_north, LidarId::kNorth, k, 10 + k));
      scans.push_back(make(sc.lidar_south, LidarId::kSouth, k + 0.33, 20 + k));
    }
    for (const estimation::LaserScan& s : scans)
    {
      inputs.push_back(estimation::ScanInput{&s, gravity});
    }
    vertical = make(sc.lidar_vertical, LidarId::kVertical, 0.67, 30);
  }
};

Fixture& fixture()
{
  static Fixture f;
  return f;
}

void BM_Localize3x2(benchmark::State& state)
{
  Fixture& f = fixture();
  estimation::WallLocalizer loc(f.geometry, f.config.lidar, f.config.wall_localizer);
  for (auto _ : state)
  {
    estimation::LocalizeResult r = loc.localize(f.inputs, estimation::LocalizeOptions());
    benchmark::DoNotOptimize(r);
    if (!r.ok)
    {
      state.SkipWithError(r.message.c_str());
      break;
    }
  }
}
BENCHMARK(BM_Localize3x2)->Unit(benchmark::kMicrosecond);

void BM_Track3x2(benchmark::State& state)
{
  Fixture& f = fixture();
  estimation::WallLocalizer loc(f.geometry, f.config.lidar, f.config.wall_localizer);
  estimation::DrumMotionSample still;
  still.b_world = Eigen::Vector3d(0.3, 0.4, 1.1);
  const estimation::MotionAtTime motion = [&](double, estimation::DrumMotionSample* s)
  {
    *s = still;
    return true;
  };
  estimation::LocalizeOptions options;
  options.motion = &motion;
  for (auto _ : state)
  {
    estimation::Fix fix = loc.track(f.inputs, estimation::PlanarPose{0.31, 0.39, 0.0}, options);
    benchmark::DoNotOptimize(fix);
  }
}
BENCHMARK(BM_Track3x2)->Unit(benchmark::kMicrosecond);

void BM_Height(benchmark::State& state)
{
  Fixture& f = fixture();
  estimation::HeightEstimator h(f.geometry, f.config.lidar, f.config.height_estimator);
  for (auto _ : state)
  {
    estimation::HeightResult r = h.estimate(f.vertical, f.gravity);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_Height)->Unit(benchmark::kMicrosecond);
}  // namespace

BENCHMARK_MAIN();
