// The 100 Hz path of the state estimator and the per-sample path of the slack detector
// allocate nothing (global allocator counted), with B moving and fixes arriving.
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/estimation/slack_detector.h"
#include "cdpr_printer/estimation/state_estimator.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "allocation_counter.h"
#include "test_support.h"

using cdpr_printer::test::g_allocations;
using cdpr_printer::test::g_counting;

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;

TEST(NoAllocation, StateEstimatorAndSlackDetectorPerSample)
{
  const core::Geometry& g = test::referenceGeometry();
  const StateEstimatorConfig config =
      loadStateEstimatorConfigFile(test::shippedConfig("estimation.yaml"), g);
  const core::KinematicsModel model = core::KinematicsModel::fromGeometry(g);
  StateEstimator estimator(g, config);
  SlackDetector detector(model,
                         loadSlackDetectorConfigFile(test::shippedConfig("estimation.yaml")));

  // B moves along x; the motor angles follow the IK pay-outs of triplet {0, 1, 2} with the
  // configured radius, cable 3 kept at its taut length (a consistent machine).
  const double r = config.radius.initial_radius_m;
  auto motors = [&](const Eigen::Vector3d& b, core::CableArray* angles)
  {
    const core::IkResult ik = core::solveIkAnywhere(model, b, 60.0);
    const TautCableModel taut = tautCableModel(model, b, 60.0);
    for (int k = 0; k < 4; ++k)
    {
      double payout = 0.0;
      for (int s = 0; s < ik.count; ++s)
      {
        for (int j = 0; j < 3; ++j)
        {
          if (ik.solutions[s].taut[j] == k && taut.l0_taut_m[k] == ik.solutions[s].cables[j].l0_m)
          {
            payout = ik.solutions[s].cables[j].payout_m;
          }
        }
      }
      (*angles)[k] = payout / r / g.winch.reduction;
    }
  };
  WinchSample w;
  PoseFix pose;
  HeightFix height;
  std::array<Eigen::Vector3d, 4> force;
  const CableFlags valid{true, true, true, true};
  long allocations_in_loop = 0;
  for (int i = 0; i < 600; ++i)
  {
    const double t = 0.01 * i;
    const Eigen::Vector3d b(0.2 + 0.03 * t, 0.3, 1.0);
    core::CableArray angles;
    motors(b, &angles);  // test side: allocation-free too, but not counted
    const TautCableModel taut = tautCableModel(model, b, 60.0);
    for (int k = 0; k < 4; ++k)
    {
      const double gm = taut.gamma_t_rad[k] - (k == 3 ? 0.1 : 0.0);
      force[k] = 9.81 * Eigen::Vector3d(std::sin(gm), 1e-3 * (i % 3), std::cos(gm));
    }
    w.stamp_s = t;
    w.sequence = i;
    w.motor_angle_rad = angles;
    pose.stamp_s = t - 0.3;
    pose.x_m = 0.2 + 0.03 * (t - 0.3);
    pose.y_m = 0.3;
    height.stamp_s = t - 0.2;
    height.z_m = 1.0;
    g_allocations = 0;
    g_counting = i >= 300;  // after start-up
    detector.addSample(t, force, valid);
    const EstimatedState& st = estimator.state();
    detector.setRobotState(t, st.robot.b_m, 60.0, st.tension_n, st.valid());
    const SlackEstimate& e = detector.evaluate(t);
    SlackInput in;
    in.stamp_s = t;
    in.slack_cable = e.slack_cable;
    in.confident = e.confident;
    in.gamma_m_rad = e.gamma_m_rad;
    in.sensor_ok = e.sensor_ok;
    estimator.onSlack(in);
    estimator.onWinchState(w);
    if (i % 100 == 0)
    {
      estimator.onPoseFix(pose);
    }
    if (i % 100 == 50)
    {
      estimator.onHeightFix(height);
    }
    g_counting = false;
    allocations_in_loop += g_allocations;
  }
  EXPECT_TRUE(estimator.anchored());
  EXPECT_TRUE(estimator.state().fk_certified) << estimator.state().text.data();
  EXPECT_NEAR(estimator.state().robot.b_m.x(), 0.2 + 0.03 * 5.99, 0.005);
  EXPECT_GT(detector.estimate().vibration[0].windows, 0);  // the DFT ran inside the window
  EXPECT_EQ(allocations_in_loop, 0);
}
