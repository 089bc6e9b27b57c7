// Google Benchmark of the state estimation chain on the reference geometry.
//   state_benchmark [--benchmark_repetitions=N ...]
// The 100 Hz path of the kinematics node (pay-outs, FK + certificate, Jacobian, status) and
// the per-sample path of the slack detector (low-pass, taut model by IK, dL0 inversion).
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/estimation/slack_detector.h"
#include "cdpr_printer/estimation/state_estimator.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;

namespace
{
const core::Geometry& geometry()
{
  static const core::Geometry g = core::loadGeometryFile(core::defaultGeometryPath());
  return g;
}

std::string estimationConfig()
{
  return std::string(CDPR_CONFIG_DIR) + "/estimation.yaml";
}

/// Motor angles putting B at b with triplet {0, 1, 2} taut and cable 3 just taut.
core::CableArray motorAngles(const core::KinematicsModel& model, const Eigen::Vector3d& b,
                             double radius)
{
  const TautCableModel taut = tautCableModel(model, b, 60.0);
  core::CableArray angles{};
  for (int k = 0; k < 4; ++k)
  {
    const core::CableState cs =
        core::cableStateFromForces(model, k, taut.fx_n[k], taut.fz_n[k], taut.l0_taut_m[k]);
    angles[k] = cs.payout_m / radius / geometry().winch.reduction;
  }
  return angles;
}

void BM_StateEstimatorWinchState(benchmark::State& state)
{
  const StateEstimatorConfig config = loadStateEstimatorConfigFile(estimationConfig(), geometry());
  const core::KinematicsModel model = core::KinematicsModel::fromGeometry(geometry());
  StateEstimator estimator(geometry(), config);
  const double r = config.radius.initial_radius_m;
  // Anchor at rest, then B moves 0.3 mm per 10 ms (3 cm/s) back and forth along x.
  WinchSample w;
  w.motor_angle_rad = motorAngles(model, Eigen::Vector3d(0.2, 0.3, 1.0), r);
  estimator.onWinchState(w);
  PoseFix pose;
  pose.x_m = 0.2;
  pose.y_m = 0.3;
  HeightFix height;
  height.z_m = 1.0;
  estimator.onPoseFix(pose);
  estimator.onHeightFix(height);
  std::vector<core::CableArray> path;
  for (int i = 0; i < 200; ++i)
  {
    const double x = 0.2 + 0.0003 * (i < 100 ? i : 200 - i);
    path.push_back(motorAngles(model, Eigen::Vector3d(x, 0.3, 1.0), r));
  }
  long i = 0;
  for (auto _ : state)
  {
    w.stamp_s = 0.01 * (i + 1);
    w.motor_angle_rad = path[i % path.size()];
    benchmark::DoNotOptimize(estimator.onWinchState(w));
    ++i;
  }
  if (!estimator.state().fk_certified)
  {
    state.SkipWithError(estimator.state().text.data());
  }
}
BENCHMARK(BM_StateEstimatorWinchState);

void BM_SlackDetectorSample(benchmark::State& state)
{
  const core::KinematicsModel model = core::KinematicsModel::fromGeometry(geometry());
  SlackDetector detector(model, loadSlackDetectorConfigFile(estimationConfig()));
  const Eigen::Vector3d b(0.2, 0.3, 1.0);
  const TautCableModel taut = tautCableModel(model, b, 60.0);
  std::array<Eigen::Vector3d, 4> f;
  const CableFlags valid{true, true, true, true};
  const core::CableArray tension{400.0, 60.0, 400.0, 1.0};
  long i = 0;
  for (auto _ : state)
  {
    const double t = 0.01 * i;
    for (int k = 0; k < 4; ++k)
    {
      const double g = taut.gamma_t_rad[k] - (k == 3 ? 0.1 : 0.0);
      f[k] = 9.81 * Eigen::Vector3d(std::sin(g), 0.01 * std::sin(0.7 * i + k), std::cos(g));
    }
    detector.setRobotState(t, b, 60.0, tension, true);
    detector.addSample(t, f, valid);
    benchmark::DoNotOptimize(detector.evaluate(t));
    ++i;
  }
  if (detector.estimate().slack_cable != 3)
  {
    state.SkipWithError("slack cable not found");
  }
}
BENCHMARK(BM_SlackDetectorSample);

void BM_ClassifySlack(benchmark::State& state)
{
  const core::KinematicsModel model = core::KinematicsModel::fromGeometry(geometry());
  const Eigen::Vector3d b(0.2, 0.3, 1.0);
  const TautCableModel taut = tautCableModel(model, b, 60.0);
  core::CableArray gamma_m = taut.gamma_t_rad;
  gamma_m[3] -= 0.1;
  for (auto _ : state)
  {
    benchmark::DoNotOptimize(classifySlack(model, b, 60.0, gamma_m, 2.0 * M_PI / 180.0));
  }
}
BENCHMARK(BM_ClassifySlack);
}  // namespace

BENCHMARK_MAIN();
