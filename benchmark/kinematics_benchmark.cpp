// Google Benchmark of the kinematics core on the reference geometry.
//   kinematics_benchmark [--benchmark_repetitions=N ...]
// Goals: certified FK warm-started from the previous 10 ms state <= 30 us mean,
// IK of all triplets <= 100 us.
#include "cdpr_printer/core/catenary.h"
#include "cdpr_printer/core/certificate.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace cdpr_printer::core;

namespace
{
constexpr double kMass = 35.0;

const KinematicsModel& model()
{
  static const KinematicsModel m =
      KinematicsModel::fromGeometry(loadGeometryFile(defaultGeometryPath()));
  return m;
}

/// Lengths of a state where `triplet` is taut at b and the fourth cable has `slack` m more
/// than its length in the other triplet's IK (or than straight when there is none).
struct Sample
{
  Eigen::Vector3d b;
  CableArray l0;
  RobotState state;  // certified FK solution
};

Sample makeSample(const Eigen::Vector3d& b, double slack)
{
  const IkResult ik = solveIk(model(), b, kMass);
  if (!ik.ok() || ik.count < 2)
  {
    std::fprintf(stderr, "benchmark setup: IK failed at (%g %g %g)\n", b.x(), b.y(), b.z());
    std::abort();
  }
  Sample s;
  s.b = b;
  const TripletIkSolution& a = ik.solutions[0];
  for (int k = 0; k < 3; ++k)
  {
    s.l0[a.taut[k]] = a.cables[k].l0_m;
  }
  for (int k = 0; k < 3; ++k)
  {
    const int c = ik.solutions[1].taut[k];
    if (c != a.taut[0] && c != a.taut[1] && c != a.taut[2])
    {
      s.l0[c] = ik.solutions[1].cables[k].l0_m + slack;
    }
  }
  const FkResult fk = solveFkFromPose(model(), s.l0, kMass, b);
  if (!fk.ok())
  {
    std::fprintf(stderr, "benchmark setup: FK failed: %s\n", fk.message);
    std::abort();
  }
  s.state = fk.state;
  return s;
}

/// A straight path at 3 cm/s sampled every 10 ms: 0.3 mm between successive states.
const std::vector<Sample>& path()
{
  static const std::vector<Sample> p = []
  {
    std::vector<Sample> out;
    const Eigen::Vector3d start(0.2, 0.4, 1.0);
    const Eigen::Vector3d step = Eigen::Vector3d(0.3e-3, 0.0, 0.0);
    for (int k = 0; k < 64; ++k)
    {
      out.push_back(makeSample(start + k * step, 0.05));
    }
    return out;
  }();
  return p;
}

void BM_ForwardKinematicsCertified(benchmark::State& st)
{
  const std::vector<Sample>& p = path();
  size_t k = 1;
  int not_certified = 0;
  for (auto _ : st)
  {
    const FkResult r = solveFk(model(), p[k].l0, kMass, p[k - 1].state);
    benchmark::DoNotOptimize(r.state.b_m);
    not_certified += r.ok() ? 0 : 1;
    k = k + 1 < p.size() ? k + 1 : 1;
  }
  st.counters["not_certified"] = not_certified;
}
BENCHMARK(BM_ForwardKinematicsCertified);

void BM_ForwardKinematicsUncertified(benchmark::State& st)
{
  const std::vector<Sample>& p = path();
  FkOptions options;
  options.certify = false;
  size_t k = 1;
  for (auto _ : st)
  {
    const FkResult r = solveFk(model(), p[k].l0, kMass, p[k - 1].state, options);
    benchmark::DoNotOptimize(r.state.b_m);
    k = k + 1 < p.size() ? k + 1 : 1;
  }
}
BENCHMARK(BM_ForwardKinematicsUncertified);

void BM_Certificate(benchmark::State& st)
{
  const Sample& s = path()[5];
  for (auto _ : st)
  {
    const KantorovichCertificate c = certifyFk(model(), s.l0, kMass, s.state);
    benchmark::DoNotOptimize(c.h);
  }
}
BENCHMARK(BM_Certificate);

void BM_ForwardKinematicsCold(benchmark::State& st)
{
  const Sample& s = path()[0];
  const Eigen::Vector3d guess = s.state.b_m + Eigen::Vector3d(0.03, -0.03, 0.028);  // 5.1 cm
  int failures = 0;
  for (auto _ : st)
  {
    const FkResult r = solveFkFromPose(model(), s.l0, kMass, guess);
    benchmark::DoNotOptimize(r.state.b_m);
    failures += r.ok() ? 0 : 1;
  }
  st.counters["failures"] = failures;
}
BENCHMARK(BM_ForwardKinematicsCold);

void BM_InverseKinematicsAllTriplets(benchmark::State& st)
{
  const Eigen::Vector3d b(0.2, 0.4, 1.0);
  for (auto _ : st)
  {
    const IkResult r = solveIk(model(), b, kMass);
    benchmark::DoNotOptimize(r.count);
  }
}
BENCHMARK(BM_InverseKinematicsAllTriplets);

void BM_CatenaryTwoPointTaut(benchmark::State& st)
{
  const CableParameters& c = model().cable;
  for (auto _ : st)
  {
    const CatenarySolution s = solveCatenaryTwoPoint(2.7, -3.2, 4.18, c);
    benchmark::DoNotOptimize(s.fx_n);
  }
}
BENCHMARK(BM_CatenaryTwoPointTaut);

void BM_CatenaryTwoPointSlack(benchmark::State& st)
{
  const CableParameters& c = model().cable;
  for (auto _ : st)
  {
    const CatenarySolution s = solveCatenaryTwoPoint(2.7, -3.2, 1.2 * 4.187, c);
    benchmark::DoNotOptimize(s.fx_n);
  }
}
BENCHMARK(BM_CatenaryTwoPointSlack);
}  // namespace

BENCHMARK_MAIN();
