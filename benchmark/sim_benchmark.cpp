// Cost of the simulated plant: one 100 Hz plant step (winches, warm-started equilibrium,
// pendulum) while B moves at printing speed, and a cold equilibrium solve.
//   rosrun cdpr_printer sim_benchmark
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/plant.h"
#include "cdpr_printer/sim/plant_config.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

namespace
{
using cdpr_printer::sim::CableArray;

struct Setup
{
  cdpr_printer::core::Geometry geometry = cdpr_printer::core::loadGeometryFile(
      std::string(CDPR_CONFIG_DIR) + "/geometry/reference.yaml");
  cdpr_printer::sim::PlantConfig config = cdpr_printer::sim::loadPlantConfigFile(
      std::string(CDPR_CONFIG_DIR) + "/sim/plant.yaml", geometry);
};

// One plant step at 100 Hz; the winches turn so that B moves by a few cm/s (realistic warm
// start), with the valve half open.
void BM_PlantStep100Hz(benchmark::State& state)
{
  Setup s;
  s.config.chain.segments = static_cast<int>(state.range(0));
  cdpr_printer::sim::Plant plant(s.geometry, s.config);
  const CableArray zero{0.0, 0.0, 0.0, 0.0};
  if (!plant.resetAtPose(Eigen::Vector3d(0.8, 0.5, 1.0), 3, 0.02, zero).ok())
  {
    state.SkipWithError("reset failed");
    return;
  }
  CableArray motors = zero;
  const double red = s.geometry.winch.reduction;
  long k = 0;
  long failures = 0;
  long evaluations = 0;
  long rounds = 0;
  for (auto _ : state)
  {
    // +-2 cm/s of cable, in opposition on the cable pairs, slowly varying.
    const double rate = 0.02 * std::sin(0.002 * k);
    for (int i = 0; i < 4; ++i)
    {
      const double sign = (i % 2 == 0) ? 1.0 : -1.0;
      motors[i] += sign * rate * 0.01 / (red * 0.045);
    }
    const auto st = plant.step(0.01, motors, 0.5);
    failures += st.ok ? 0 : 1;
    evaluations += plant.lastEquilibrium().evaluations;
    rounds += plant.lastEquilibrium().pulley_iterations;
    ++k;
    benchmark::DoNotOptimize(plant.position());
  }
  state.counters["failed_steps"] = static_cast<double>(failures);
  // Energy evaluations (each: four chains, their pay-out splits) and pulley rounds per step.
  state.counters["evals_per_step"] = k > 0 ? static_cast<double>(evaluations) / k : 0.0;
  state.counters["rounds_per_step"] = k > 0 ? static_cast<double>(rounds) / k : 0.0;
}
BENCHMARK(BM_PlantStep100Hz)->Arg(10)->Arg(20)->Arg(40)->Unit(benchmark::kMicrosecond);

// Equilibrium from a 3 cm-off guess without warm start (what the CLI does per line).
void BM_ColdEquilibrium(benchmark::State& state)
{
  Setup s;
  cdpr_printer::sim::EquilibriumSolver solver(s.geometry, s.config.chain);
  const CableArray l0{3.4862246263520795, 5.2794275237743715, 7.272612792789716,
                      5.7265371492854005};
  const Eigen::Vector3d guess(-1.6648389849610346, 2.069085349783244, 0.9109419031427196);
  for (auto _ : state)
  {
    solver.resetWarmStart();
    auto r = solver.solveFreeSpans(l0, 46.706075725126965, guess);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ColdEquilibrium)->Unit(benchmark::kMicrosecond);
}  // namespace

BENCHMARK_MAIN();
