// Slack detector: the taut-cable model, the extra-length inversion, the classification with
// hysteresis, failed sensors and the fallback, vibration features, on the simulated plant's
// cables measured by the simulated accelerometers.
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/core/pulley.h"
#include "cdpr_printer/estimation/slack_detector.h"
#include "cdpr_printer/sim/cable_accel_sim.h"
#include "cdpr_printer/sim/plant.h"
#include "cdpr_printer/sim/sensors_config.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;
using Eigen::Vector3d;

namespace
{
constexpr double kDeg = M_PI / 180.0;

const core::KinematicsModel& model()
{
  static const core::KinematicsModel m =
      core::KinematicsModel::fromGeometry(test::referenceGeometry());
  return m;
}

/// gamma at the sensor of `cable` with free span l0 at B (the catenary the detector inverts).
double gammaAt(const Vector3d& b, int cable, double l0)
{
  const core::CablePlane plane = core::cablePlane(model().axis_points[cable], b);
  const core::CatenarySolution s =
      core::solvePulleyCable(plane, l0, model().pulley_radius_m, model().cable);
  EXPECT_TRUE(s.ok());
  const double w = model().cable.weight_per_length_n_per_m;
  return std::atan2(-(s.fz_n - w * model().sensor_distance_m), s.fx_n);
}

/// The plant at rest at `b` with `slack` given `extra` m over its chord, its accelerometers.
struct Bench
{
  Bench(const Vector3d& b, int slack, double extra, const sim::CableAccelConfig& accel)
    : plant(test::referenceGeometry(), test::shippedPlantConfig())
    , sensors(accel, test::referenceGeometry(), 7)
  {
    EXPECT_TRUE(plant.resetAtPose(b, slack, extra, sim::CableArray{}).ok());
  }
  /// Runs plant and sensors for `seconds`, feeding the detector with the plant's true state.
  void run(SlackDetector* detector, double seconds)
  {
    const int steps = static_cast<int>(std::lround(seconds / 0.01));
    for (int k = 0; k < steps; ++k)
    {
      ASSERT_TRUE(plant.step(0.01, plant.motorAngles(), 0.0).ok);
      sim::DrumKinematics kin;
      plant.fillDrumKinematics(&kin);
      kin.time_s = plant.time();
      sim::CableAccelSample sample;
      if (!sensors.step(kin, &sample))
      {
        continue;
      }
      CableArray tension;
      for (int c = 0; c < kNumCables; ++c)
      {
        tension[c] = plant.tensionAtB(c);
      }
      detector->setRobotState(kin.time_s, plant.position(), plant.loadMass(), tension, true);
      detector->addSample(kin.time_s, sample.specific_force, sample.valid);
      last = detector->evaluate(kin.time_s);
    }
  }
  /// dL0 of the plant's cable over the free span it would have taut at the same B.
  double trueExtraLength(int cable) const
  {
    const TautCableModel m = tautCableModel(model(), plant.position(), plant.loadMass());
    return plant.freeLength(cable) - m.l0_taut_m[cable];
  }
  sim::Plant plant;
  sim::CableAccelSim sensors;
  SlackEstimate last;
};

sim::CableAccelConfig shippedAccel()
{
  return sim::loadSensorsConfigFile(test::shippedConfig("sim/sensors.yaml"),
                                    test::referenceGeometry())
      .cable_accel;
}
}  // namespace

TEST(SlackModel, TautAnglesMatchTheIkOfEveryCable)
{
  const Vector3d b(0.3, 0.4, 1.0);
  const TautCableModel m = tautCableModel(model(), b, 60.0);
  ASSERT_TRUE(m.ok) << m.message;
  for (int c = 0; c < kNumCables; ++c)
  {
    ASSERT_TRUE(m.known[c]) << c;
    // The IK's own free span reproduces the IK's angle through the single-cable problem.
    EXPECT_NEAR(gammaAt(b, c, m.l0_taut_m[c]), m.gamma_t_rad[c], 1e-9) << c;
    EXPECT_GT(m.gamma_t_rad[c], 30.0 * kDeg);  // cables rise steeply towards the pulleys
  }
}

TEST(SlackModel, ExtraLengthInversionRecoversTheLengthAndTheSensitivityIsAsPublished)
{
  const Vector3d b(0.3, 0.4, 1.0);
  const TautCableModel m = tautCableModel(model(), b, 60.0);
  ASSERT_TRUE(m.ok);
  for (double extra : {0.005, 0.01, 0.02, 0.05, 0.15})
  {
    const double gamma = gammaAt(b, 3, m.l0_taut_m[3] + extra);
    bool saturated = true;
    const double dl0 =
        slackExtraLength(model(), b, 3, m.l0_taut_m[3], gamma, 0.3, &saturated);
    EXPECT_NEAR(dl0, extra, 1e-5) << extra;
    EXPECT_FALSE(saturated);
  }
  // DESIGN.md: about 12 deg for 1 cm of extra length on a 2.5 m cable (here ~3.9 m, so less).
  const double drop_deg =
      (m.gamma_t_rad[3] - gammaAt(b, 3, m.l0_taut_m[3] + 0.01)) / kDeg;
  EXPECT_GT(drop_deg, 5.0);
  EXPECT_LT(drop_deg, 20.0);
  // At or above the taut angle: no extra length; beyond the search range: saturated.
  EXPECT_EQ(slackExtraLength(model(), b, 3, m.l0_taut_m[3], m.gamma_t_rad[3] + 0.01, 0.3), 0.0);
  bool saturated = false;
  EXPECT_EQ(slackExtraLength(model(), b, 3, m.l0_taut_m[3], -80.0 * kDeg, 0.3, &saturated), 0.3);
  EXPECT_TRUE(saturated);
  EXPECT_TRUE(std::isnan(slackExtraLength(model(), b, 3, m.l0_taut_m[3], NAN, 0.3)));
}

TEST(SlackModel, ClassifyIsTheCommandLineAnswer)
{
  const Vector3d b(-0.5, 0.8, 1.1);
  const TautCableModel m = tautCableModel(model(), b, 60.0);
  CableArray gamma_m = m.gamma_t_rad;
  SlackAnswer a = classifySlack(model(), b, 60.0, gamma_m, 2.0 * kDeg);
  ASSERT_TRUE(a.ok) << a.message;
  EXPECT_EQ(a.slack_cable, -1);
  EXPECT_EQ(a.extra_length_m, 0.0);
  for (int c = 0; c < kNumCables; ++c)
  {
    EXPECT_NEAR(a.gamma_t_rad[c], m.gamma_t_rad[c], 1e-12);
  }
  gamma_m[2] = gammaAt(b, 2, m.l0_taut_m[2] + 0.012);
  a = classifySlack(model(), b, 60.0, gamma_m, 2.0 * kDeg);
  EXPECT_EQ(a.slack_cable, 2);
  EXPECT_NEAR(a.extra_length_m, 0.012, 1e-5);
  // A cable without a measurement cannot be chosen; bad input is an error, not an answer.
  gamma_m[2] = NAN;
  a = classifySlack(model(), b, 60.0, gamma_m, 2.0 * kDeg);
  EXPECT_TRUE(a.ok);
  EXPECT_EQ(a.slack_cable, -1);
  EXPECT_FALSE(classifySlack(model(), b, -1.0, gamma_m, 2.0 * kDeg).ok);
  EXPECT_FALSE(classifySlack(model(), Vector3d(NAN, 0, 1), 60.0, gamma_m, 2.0 * kDeg).ok);
  const CableArray none{NAN, NAN, NAN, NAN};
  EXPECT_FALSE(classifySlack(model(), b, 60.0, none, 2.0 * kDeg).ok);
}

TEST(SlackDetector, FindsThePlantsSlackCableAndItsExtraLength)
{
  for (double extra : {0.005, 0.02})
  {
    Bench bench(Vector3d(0.2, 0.3, 1.0), 3, extra, shippedAccel());
    SlackDetector detector(model(), SlackDetectorConfig());
    bench.run(&detector, 3.0);
    const SlackEstimate& e = bench.last;
    EXPECT_EQ(e.source, SlackSource::kAccelerometers);
    EXPECT_TRUE(e.confident) << e.text;
    EXPECT_EQ(e.slack_cable, 3) << extra;
    // The plant's chain model with its own slack-cable tension, measured with bias and noise.
    EXPECT_NEAR(e.extra_length_m, bench.trueExtraLength(3), 1.5e-3) << extra;
    for (int c = 0; c < 3; ++c)
    {
      EXPECT_LT(std::abs(e.gamma_error_rad[c]), 1.0 * kDeg) << c;
      EXPECT_TRUE(e.sensor_ok[c]);
    }
    EXPECT_GT(e.gamma_error_rad[3], 3.0 * kDeg);
  }
}

TEST(SlackDetector, FailedSensorOnTheSlackCableFallsBackToTheForcesAndIsNotConfident)
{
  Bench bench(Vector3d(0.2, 0.3, 1.0), 3, 0.02, shippedAccel());
  SlackDetector detector(model(), SlackDetectorConfig());
  bench.run(&detector, 2.0);
  ASSERT_EQ(bench.last.slack_cable, 3);
  bench.sensors.setFailed(3, true);
  bench.run(&detector, 0.5);
  const SlackEstimate& e = bench.last;
  EXPECT_FALSE(e.sensor_ok[3]);
  EXPECT_EQ(e.sensor_status[3], SensorStatus::kInvalid);
  EXPECT_EQ(e.source, SlackSource::kFk);
  EXPECT_FALSE(e.confident);
  EXPECT_EQ(e.slack_cable, 3);  // the plant's tensions: cable 3 is the least loaded
  EXPECT_TRUE(std::isnan(e.extra_length_m));
  EXPECT_TRUE(std::isnan(e.gamma_m_rad[3]));
  // Back in service: trusted again only after its low-pass settled.
  bench.sensors.setFailed(3, false);
  bench.run(&detector, 0.3);
  EXPECT_EQ(bench.last.sensor_status[3], SensorStatus::kSettling);
  EXPECT_EQ(bench.last.source, SlackSource::kFk);
  bench.run(&detector, 1.5);
  EXPECT_EQ(bench.last.source, SlackSource::kAccelerometers);
  EXPECT_EQ(bench.last.slack_cable, 3);
}

TEST(SlackDetector, FailedSensorOnATautCableLeavesAClearAnswer)
{
  Bench bench(Vector3d(0.2, 0.3, 1.0), 3, 0.02, shippedAccel());
  SlackDetector detector(model(), SlackDetectorConfig());
  bench.sensors.setFailed(0, true);
  bench.run(&detector, 2.0);
  EXPECT_FALSE(bench.last.sensor_ok[0]);
  EXPECT_EQ(bench.last.source, SlackSource::kAccelerometers);
  EXPECT_TRUE(bench.last.confident);
  EXPECT_EQ(bench.last.slack_cable, 3);
}

TEST(SlackDetector, StuckNonFiniteAndSilentSensorsAreReported)
{
  SlackDetectorConfig config;
  SlackDetector detector(model(), config);
  const Vector3d b(0.2, 0.3, 1.0);
  const TautCableModel m = tautCableModel(model(), b, 60.0);
  const CableArray tension{370.0, 370.0, 370.0, 1.0};
  std::array<Vector3d, kNumCables> f;
  const CableFlags valid{true, true, true, true};
  double t = 0.0;
  for (int k = 0; k < 200; ++k, t += 0.01)
  {
    for (int c = 0; c < kNumCables; ++c)
    {
      // Gravity seen at the taut angle, with a little noise (a real sensor's last bits).
      const double g = m.gamma_t_rad[c] - (c == 3 ? 6.0 * kDeg : 0.0);
      f[c] = 9.81 * Vector3d(std::sin(g), 0.0, std::cos(g)) + Vector3d(0, 0, 1e-4 * (k % 7));
    }
    f[1] = Vector3d(1.0, 2.0, 3.0);  // frozen output
    if (k > 100)
    {
      f[2].x() = NAN;
    }
    detector.setRobotState(t, b, 60.0, tension, true);
    detector.addSample(t, f, valid);
    detector.evaluate(t);
  }
  const SlackEstimate& e = detector.estimate();
  EXPECT_EQ(e.sensor_status[0], SensorStatus::kOk);
  EXPECT_EQ(e.sensor_status[1], SensorStatus::kStuck);
  EXPECT_EQ(e.sensor_status[2], SensorStatus::kNonFinite);
  EXPECT_EQ(e.sensor_status[3], SensorStatus::kOk);
  // Cable 3 reads 6 deg flat on a working sensor: a clear answer despite the two failures.
  EXPECT_EQ(e.slack_cable, 3);
  EXPECT_TRUE(e.confident);
  // Silence: after the timeout every sensor is silent and the answer falls back.
  detector.setRobotState(t + 1.0, b, 60.0, tension, true);
  detector.evaluate(t + 1.0);
  for (int c = 0; c < kNumCables; ++c)
  {
    EXPECT_EQ(detector.estimate().sensor_status[c], SensorStatus::kSilent) << c;
  }
  EXPECT_EQ(detector.estimate().source, SlackSource::kFk);
  EXPECT_FALSE(detector.estimate().confident);
  EXPECT_EQ(detector.estimate().slack_cable, 3);
  // No usable robot state: no model, nothing claimed.
  detector.setRobotState(t + 1.0, b, 60.0, tension, false);
  detector.evaluate(t + 1.0);
  EXPECT_EQ(detector.estimate().source, SlackSource::kNone);
  EXPECT_EQ(detector.estimate().slack_cable, -1);
  EXPECT_FALSE(detector.estimate().confident);
}

TEST(SlackDetector, HysteresisHoldsBetweenTheThresholds)
{
  SlackDetectorConfig config;
  config.settle_time_s = 0.0;
  config.low_pass_time_constant_s = 0.01;
  SlackDetector detector(model(), config);
  const Vector3d b(0.2, 0.3, 1.0);
  const TautCableModel m = tautCableModel(model(), b, 60.0);
  const CableArray tension{370.0, 370.0, 370.0, 1.0};
  double t = 0.0;
  int k = 0;
  auto feed = [&](double error3_deg, double error2_deg)
  {
    for (int n = 0; n < 20; ++n, t += 0.01, ++k)
    {
      std::array<Vector3d, kNumCables> f;
      for (int c = 0; c < kNumCables; ++c)
      {
        const double error_deg = c == 3 ? error3_deg : c == 2 ? error2_deg : 0.0;
        const double g = m.gamma_t_rad[c] - error_deg * kDeg;
        f[c] = 9.81 * Vector3d(std::sin(g), 0.0, std::cos(g)) + Vector3d(0, 1e-6 * (k % 5), 0);
      }
      detector.setRobotState(t, b, 60.0, tension, true);
      detector.addSample(t, f, CableFlags{true, true, true, true});
      detector.evaluate(t);
    }
    return detector.estimate().slack_cable;
  };
  EXPECT_EQ(feed(1.5, 0.0), -1);  // below enter: all taut
  EXPECT_EQ(feed(2.5, 0.0), 3);   // above enter
  EXPECT_EQ(feed(1.5, 0.0), 3);   // between the thresholds: held
  EXPECT_EQ(feed(0.5, 0.0), -1);  // below exit: taut again
  EXPECT_EQ(feed(2.5, 0.0), 3);
  EXPECT_EQ(feed(0.0, 3.0), 2);   // the slack cable changed
  const SlackEstimate& e = detector.estimate();
  EXPECT_GT(e.taut_fraction[0], 0.999);
  EXPECT_LT(e.taut_fraction[3], 0.9);
  EXPECT_EQ(e.evaluations, 120);
}

TEST(Vibration, RmsAndDominantFrequencyOfASine)
{
  VibrationAnalyzer v(100.0, 2.0);
  for (int i = 0; i < 10 * kVibrationWindow; ++i)
  {
    const double t = i / 100.0;
    v.add(Vector3d(9.0, 0.5 * std::sin(2.0 * M_PI * 23.4 * t), 0.0));
  }
  EXPECT_GE(v.features().windows, 9);
  EXPECT_NEAR(v.features().dominant_frequency_hz, 23.4, 0.3);
  // The discrete first-order high-pass passes 93.5 % of 23.4 Hz at 100 Hz.
  EXPECT_NEAR(v.features().rms_m_s2, 0.935 * 0.5 / std::sqrt(2.0), 0.01);
}

TEST(Vibration, TautCableShowsItsFirstModeOnThePlant)
{
  sim::CableAccelConfig accel = shippedAccel();
  accel.vibration_modulation_sigma = 0.0;
  Bench bench(Vector3d(0.2, 0.3, 1.0), 3, 0.02, accel);
  SlackDetector detector(model(), SlackDetectorConfig());
  bench.run(&detector, 4.0);
  const int c = 1;
  const double f1 =
      bench.sensors.naturalFrequency(1, bench.plant.tensionAtB(c), bench.plant.freeLength(c));
  // The acceleration of mode n grows as n (amplitude / n times (n f1)^2): the peak is one of
  // the modes, aliased by the 100 Hz sampling.
  const double peak = bench.last.vibration[c].dominant_frequency_hz;
  double nearest = 1e9;
  for (int n = 1; n <= sim::kCableModes; ++n)
  {
    const double f = n * f1;
    const double alias = std::abs(f - 100.0 * std::round(f / 100.0));
    nearest = std::min(nearest, std::abs(peak - alias));
  }
  EXPECT_LT(nearest, 1.0) << peak << " Hz, f1 = " << f1;
  EXPECT_GT(bench.last.vibration[c].rms_m_s2, 0.05);
}

TEST(SlackDetectorConfig, LoadsTheShippedSectionAndNamesBadValues)
{
  const SlackDetectorConfig c =
      loadSlackDetectorConfigFile(test::shippedConfig("estimation.yaml"));
  EXPECT_GT(c.enter_threshold_rad, c.exit_threshold_rad);
  auto error = [](const std::string& body)
  {
    try
    {
      loadSlackDetectorConfig(core::YamlReader::fromString(body, "bad.yaml"));
    }
    catch (const core::ConfigError& e)
    {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string e1 = error("slack_detector: {enter_threshold_deg: -1}");
  EXPECT_NE(e1.find("bad.yaml"), std::string::npos) << e1;
  EXPECT_NE(e1.find("slack_detector.enter_threshold_deg"), std::string::npos) << e1;
  EXPECT_NE(e1.find("-1"), std::string::npos) << e1;
  EXPECT_NE(error("slack_detector: {enter_threshold_deg: 1, exit_threshold_deg: 2}")
                .find("hysteresis"),
            std::string::npos);
  EXPECT_NE(error("slack_detector: {enter_treshold_deg: 2}").find("unknown key"),
            std::string::npos);
  EXPECT_NE(error("wall_localizer: {}").find("slack_detector"), std::string::npos);
}
