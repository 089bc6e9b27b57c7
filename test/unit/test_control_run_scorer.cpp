// The run scorer on synthetic runs whose answers are known.
#include "cdpr_printer/control/run_scorer.h"

#include "test_support.h"

#include <gtest/gtest.h>

using namespace cdpr_printer;
namespace test = cdpr_printer::test;

namespace
{
const control::Trajectory& curve()
{
  static const control::Trajectory c(
      control::loadTrajectoryFile(test::shippedConfig("trajectories/default.yaml"),
                                  test::referenceGeometry())
          .points);
  return c;
}

control::TruthSample truthAt(double t, double speed, double offset_m)
{
  control::TruthSample s;
  s.stamp_s = t;
  const double arc = speed * t;
  const Eigen::Vector2d p = curve().point(arc);
  const Eigen::Vector2d tangent = curve().tangent(arc);
  s.b_m = Eigen::Vector3d(p.x() - offset_m * tangent.y(), p.y() + offset_m * tangent.x(), 1.0);
  s.yaw_rad = 0.1;
  s.load_mass_kg = 40.0;
  s.drum_radius_m.fill(0.035);
  s.deposited_kg = 0.005 * t;
  return s;
}
}  // namespace

TEST(RunScorer, MeasuresTrackingSpeedAndEstimatesAgainstTruth)
{
  control::RunScorer scorer(core::KinematicsModel::fromGeometry(test::referenceGeometry()),
                            curve(), 0.03);
  scorer.addTruth(truthAt(0.0, 0.03, 0.0));
  scorer.setPrinting(true, true);
  for (int k = 1; k <= 6000; ++k)  // 60 s at 100 Hz, 3 mm to the left, 2.97 cm/s
  {
    const double t = 0.01 * k;
    const control::TruthSample truth = truthAt(t, 0.0297, 0.003);
    scorer.addTruth(truth);
    scorer.addTruth(truth);  // a repeat: ignored
    control::EstimateSample e;
    e.stamp_s = t - 0.005;  // between two truth samples
    e.valid = true;
    e.fk_certified = true;
    e.b_m = truthAt(t - 0.005, 0.0297, 0.003).b_m + Eigen::Vector3d(0.0, 0.0, 0.004);
    e.drum_radius_m.fill(0.036);
    scorer.addEstimate(e);
    if (k % 100 == 0)
    {
      scorer.addLidarFix(t - 0.3, truthAt(t - 0.3, 0.0297, 0.003).b_m.x() + 0.002,
                         truthAt(t - 0.3, 0.0297, 0.003).b_m.y(), 0.1);
    }
  }
  scorer.setLayers(1, 1);
  EXPECT_NEAR(scorer.tracking().mean(), 0.003, 1e-4);
  EXPECT_NEAR(scorer.tracking().maxAbs(), 0.003, 2e-4);
  EXPECT_NEAR(scorer.estimateError().mean(), 0.004, 2e-4);
  bool speed_found = false;
  for (const auto& kv : scorer.values())
  {
    if (kv.first == "speed_mean_m_s")
    {
      // The offset curve to the left is a little longer or shorter than the curve itself;
      // the speed is measured on the curve's own arc length.
      EXPECT_NEAR(kv.second, 0.0297, 3e-4);
      speed_found = true;
    }
    if (kv.first == "localisation_rms_m")
    {
      EXPECT_NEAR(kv.second, 0.002, 1e-4);
    }
    if (kv.first == "drum_radius_error_rms_m")
    {
      EXPECT_NEAR(kv.second, 0.001, 1e-9);
    }
  }
  EXPECT_TRUE(speed_found);
  // 3 mm mean offset > the 2 mm goal, 1 % slow: FAIL.
  EXPECT_FALSE(scorer.passed());
  const std::string summary = scorer.summary(60.0, 10.0);
  EXPECT_NE(summary.find("result                      FAIL"), std::string::npos) << summary;
}

TEST(RunScorer, OnTheCurveAtTheSetSpeedPasses)
{
  control::RunScorer scorer(core::KinematicsModel::fromGeometry(test::referenceGeometry()),
                            curve(), 0.03);
  scorer.addTruth(truthAt(0.0, 0.03, 0.0));
  scorer.setPrinting(true, true);
  for (int k = 1; k <= 3000; ++k)
  {
    scorer.addTruth(truthAt(0.01 * k, 0.03, 0.0005));
  }
  scorer.setLayers(1, 1);
  EXPECT_TRUE(scorer.passed()) << scorer.summary(30.0, 1.0);
  scorer.setLayers(0, 1);  // the layer was not finished
  EXPECT_FALSE(scorer.passed());
}
