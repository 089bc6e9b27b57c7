// The run scorer on synthetic runs whose answers are known.
#include "cdpr_printer/referee/run_scorer.h"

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

referee::TruthSample truthAt(double t, double speed, double offset_m)
{
  referee::TruthSample s;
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
  referee::RunScorer scorer(core::KinematicsModel::fromGeometry(test::referenceGeometry()),
                            curve(), 0.03);
  scorer.addTruth(truthAt(0.0, 0.03, 0.0));
  scorer.setPrinting(true, true);
  for (int k = 1; k <= 6000; ++k)  // 60 s at 100 Hz, 3 mm to the left, 2.97 cm/s
  {
    const double t = 0.01 * k;
    const referee::TruthSample truth = truthAt(t, 0.0297, 0.003);
    scorer.addTruth(truth);
    scorer.addTruth(truth);  // a repeat: ignored
    referee::EstimateSample e;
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
  referee::RunScorer scorer(core::KinematicsModel::fromGeometry(test::referenceGeometry()),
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

TEST(RunScorer, QuantilesOfAWholeRunInFixedMemory)
{
  referee::QuantileHistogram h(0.1, 1e6);
  EXPECT_EQ(h.quantile(0.999), 0.0);  // empty
  // 1..10000 us: the p99.9 is 9990 us, within the bins' 1 %; the maximum exact.
  for (int k = 1; k <= 10000; ++k)
  {
    h.add(static_cast<double>(k));
  }
  h.add(std::nan(""));
  EXPECT_EQ(h.count(), 10000);
  EXPECT_GE(h.quantile(0.999), 9990.0);
  EXPECT_LE(h.quantile(0.999), 9990.0 * 1.0101);
  EXPECT_GE(h.quantile(0.5), 5000.0);
  EXPECT_LE(h.quantile(0.5), 5000.0 * 1.0101);
  EXPECT_EQ(h.quantile(1.0), 10000.0);
  h.add(5e7);  // beyond the range: the largest bin, the maximum kept
  EXPECT_EQ(h.quantile(1.0), 5e7);
}

TEST(RunScorer, AFailNamesTheGoalsMissed)
{
  referee::RunScorer scorer(core::KinematicsModel::fromGeometry(test::referenceGeometry()),
                            curve(), 0.03);
  scorer.setLayers(0, 2);
  // Nothing printed: said so, no invented distance.
  std::string summary = scorer.summary(0.0, 0.0);
  EXPECT_NE(summary.find("distance B-curve (truth)    nothing printed"), std::string::npos) << summary;
  EXPECT_NE(summary.find("result                      FAIL (missed: tracking: nothing printed; "
                         "layers printed 0 of 2)"),
            std::string::npos)
      << summary;
  // 3 mm to the left at 2.97 cm/s, one layer of two.
  scorer.addTruth(truthAt(0.0, 0.03, 0.0));
  scorer.setLayer(1);
  scorer.setPrinting(true, true);
  for (int k = 1; k <= 3000; ++k)
  {
    scorer.addTruth(truthAt(0.01 * k, 0.0297, 0.003));
  }
  scorer.setLayers(1, 2);
  const std::vector<std::string> missed = scorer.missedGoals();
  ASSERT_EQ(missed.size(), 3u) << summary;
  EXPECT_EQ(missed[0].rfind("tracking mean ", 0), 0u) << missed[0];
  EXPECT_NE(missed[0].find(" mm (|mean| <= 2 mm)"), std::string::npos) << missed[0];
  EXPECT_EQ(missed[1].rfind("speed -", 0), 0u) << missed[1];
  EXPECT_NE(missed[1].find(" % off (within 0.3 %)"), std::string::npos) << missed[1];
  EXPECT_EQ(missed[2], "layers printed 1 of 2");
  EXPECT_EQ(scorer.layerTracking(1).count(), scorer.tracking().count());
  EXPECT_EQ(scorer.layerTracking(2).count(), 0);
  EXPECT_FALSE(scorer.passed());
}

TEST(RunScorer, TheFkIsReportedOnTheWallAndOnTheThreadCpuClock)
{
  referee::RunScorer scorer(core::KinematicsModel::fromGeometry(test::referenceGeometry()),
                            curve(), 0.03);
  referee::EstimateSample e;
  e.valid = true;
  e.fk_certified = true;
  e.fk_time_us = 100.0;
  e.fk_cpu_time_us = 40.0;
  scorer.addEstimate(e);
  e.fk_time_us = 5000.0;  // preempted: the wall clock ran on, the CPU clock did not
  e.fk_cpu_time_us = 60.0;
  scorer.addEstimate(e);
  EXPECT_EQ(scorer.fkTime_us().maxAbs(), 5000.0);
  EXPECT_EQ(scorer.fkCpuTime_us().maxAbs(), 60.0);
  EXPECT_EQ(scorer.fkCpuTime_us().mean(), 50.0);
  double cpu_max = -1.0;
  for (const auto& kv : scorer.values())
  {
    cpu_max = kv.first == "fk_cpu_time_max_us" ? kv.second : cpu_max;
  }
  EXPECT_EQ(cpu_max, 60.0);
  EXPECT_NE(scorer.summary(1.0, 1.0).find("FK on the thread's CPU           50.0 us mean, 60.0 us max"),
            std::string::npos)
      << scorer.summary(1.0, 1.0);
}
