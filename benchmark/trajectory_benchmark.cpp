// Cost of loading a trajectory file of n points as every node that prints does at start-up:
// the YAML parse, the periodic spline (a cyclic tridiagonal solve) and the file's checks
// (workspace, curvature, self-intersections). The curve is the epitrochoid
// (0.4 cos t + 1.2 cos 6t, 0.2 + 0.4 sin t + 1.2 sin 6t), 45 m long, inside the reference
// workspace: every n here is a valid file (30000 points are 1.5 mm apart).
#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

using namespace cdpr_printer;

namespace
{
std::vector<Eigen::Vector2d> curvePoints(int n)
{
  std::vector<Eigen::Vector2d> points;
  for (int i = 0; i < n; ++i)
  {
    const double t = 2.0 * M_PI * i / n;
    points.emplace_back(0.4 * std::cos(t) + 1.2 * std::cos(6.0 * t),
                        0.2 + 0.4 * std::sin(t) + 1.2 * std::sin(6.0 * t));
  }
  return points;
}

std::string fileText(int n)
{
  std::string text = "trajectory:\n  name: \"epitrochoid 6:1\"\n  points:\n";
  char line[64];
  for (const Eigen::Vector2d& p : curvePoints(n))
  {
    std::snprintf(line, sizeof(line), "    - [%.6f, %.6f]\n", p.x(), p.y());
    text += line;
  }
  return text + "  speed: 0.03\n  layers: 146\n  first_layer_height: 1.0\n  layer_rise: 0.0\n";
}

const core::Geometry& geometry()
{
  static const core::Geometry g =
      core::loadGeometryFile(std::string(CDPR_CONFIG_DIR) + "/geometry/reference.yaml");
  return g;
}

void BM_LoadTrajectoryFile(benchmark::State& state)
{
  const std::string text = fileText(static_cast<int>(state.range(0)));
  for (auto _ : state)
  {
    benchmark::DoNotOptimize(control::loadTrajectoryString(text, "bench.yaml", geometry()));
  }
  state.SetLabel(std::to_string(text.size() / 1024) + " KiB");
}
BENCHMARK(BM_LoadTrajectoryFile)
    ->Arg(48)->Arg(2000)->Arg(4000)->Arg(8000)->Arg(30000)
    ->Unit(benchmark::kMillisecond);

// The parts: the YAML parse alone, and the curve (spline + arc-length table) alone.
void BM_ParseTrajectoryYaml(benchmark::State& state)
{
  const std::string text = fileText(static_cast<int>(state.range(0)));
  for (auto _ : state)
  {
    benchmark::DoNotOptimize(core::YamlReader::fromString(text, "bench.yaml"));
  }
}
BENCHMARK(BM_ParseTrajectoryYaml)->Arg(30000)->Unit(benchmark::kMillisecond);

void BM_Trajectory(benchmark::State& state)
{
  const std::vector<Eigen::Vector2d> points = curvePoints(static_cast<int>(state.range(0)));
  for (auto _ : state)
  {
    benchmark::DoNotOptimize(control::Trajectory(points));
  }
}
BENCHMARK(BM_Trajectory)->Arg(2000)->Arg(30000)->Unit(benchmark::kMillisecond);

void BM_PeriodicSpline(benchmark::State& state)
{
  const std::vector<Eigen::Vector2d> points = curvePoints(static_cast<int>(state.range(0)));
  for (auto _ : state)
  {
    benchmark::DoNotOptimize(control::PeriodicSpline(points));
  }
}
BENCHMARK(BM_PeriodicSpline)->Arg(2000)->Arg(30000)->Unit(benchmark::kMillisecond);
}  // namespace

BENCHMARK_MAIN();
