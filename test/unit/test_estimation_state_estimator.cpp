// State estimator on the simulated plant: encoders with irregular coiling, the slack
// detector on the simulated cable accelerometers, lidar fixes from truth with the
// datasheet's 2 mm (stamped in the past, as the localiser's are), and the degraded modes.
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/estimation/slack_detector.h"
#include "cdpr_printer/estimation/state_estimator.h"
#include "cdpr_printer/estimation/sync_clock.h"
#include "cdpr_printer/sim/cable_accel_sim.h"
#include "cdpr_printer/sim/plant.h"
#include "cdpr_printer/sim/sensors_config.h"

#include <gtest/gtest.h>

#include "test_support.h"

#include <cmath>
#include <deque>
#include <random>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;
using Eigen::Vector3d;

namespace
{
const core::Geometry& geometry()
{
  return test::referenceGeometry();
}

StateEstimatorConfig shippedConfig()
{
  return loadStateEstimatorConfigFile(test::shippedConfig("estimation.yaml"), geometry());
}

/// The plant driven along a circle by a test controller that uses its truth; the estimator
/// sees only what the machine gives: encoder angles, accelerometers (through the slack
/// detector) and lidar fixes (truth + noise, 1 Hz, stamped 0.3 s in the past).
class Rig
{
public:
  Rig(const StateEstimatorConfig& config, double radius_factor)
    : plant_(geometry(), test::shippedPlantConfig())
    , started_(start(&plant_))
    , accel_(sim::loadSensorsConfigFile(test::shippedConfig("sim/sensors.yaml"), geometry())
                 .cable_accel,
             geometry(), 5)
    , model_(core::KinematicsModel::fromGeometry(geometry()))
    , detector_(model_, loadSlackDetectorConfigFile(test::shippedConfig("estimation.yaml")))
    , config_(withRadius(config, radius_factor))
    , estimator_(geometry(), config_)
    , rng_(17)
  {
    centre_ = plant_.position() - Vector3d(radius_m_, 0.0, 0.0);
  }

  /// At rest at the simulator's start pose, cable 3 slack by 2 cm, motors at 0.
  static bool start(sim::Plant* p)
  {
    const bool ok = p->resetAtPose(Vector3d(0.0, 0.3, 1.0), 3, 0.02, sim::CableArray{}).ok();
    EXPECT_TRUE(ok);
    return ok;
  }

  /// The shipped config, its initial radius replaced by the plant's mean true radius x factor.
  StateEstimatorConfig withRadius(StateEstimatorConfig c, double factor) const
  {
    double mean = 0.0;
    for (int k = 0; k < 4; ++k)
    {
      mean += plant_.effectiveDrumRadius(k) / 4.0;
    }
    c.radius.initial_radius_m = factor * mean;
    return c;
  }

  /// Advances 10 ms: controller, plant, sensors, estimator.
  void step()
  {
    const int slack = plant_.slackestCable();
    stepPlant(slack);
    if (::testing::Test::HasFatalFailure())
    {
      return;
    }
    feedAccelerometers(slack);
    feedEncoders();
    feedFixes();
    score();
  }

  /// The test controller on truth, then the plant, 10 ms.
  void stepPlant(int slack)
  {
    const double dt = 0.01;
    const double t = plant_.time();
    // Test controller on truth: velocity along the circle + correction, L0dot = J^-1 V.
    const double angle = speed_m_s_ * t / radius_m_;
    const Vector3d ref = centre_ + radius_m_ * Vector3d(std::cos(angle), std::sin(angle), 0.0);
    const Vector3d v = speed_m_s_ * Vector3d(-std::sin(angle), std::cos(angle), 0.0) +
                       1.0 * (ref - plant_.position());
    const core::IkResult ik = core::solveIkAnywhere(model_, plant_.position(), plant_.loadMass());
    ASSERT_GT(ik.count, 0);
    core::RobotState rs;
    rs.b_m = plant_.position();
    const core::TripletIkSolution* sol = &ik.solutions[0];
    for (int s = 0; s < ik.count; ++s)
    {
      const auto& tr = ik.solutions[s].taut;
      if (tr[0] != slack && tr[1] != slack && tr[2] != slack)
      {
        sol = &ik.solutions[s];
      }
    }
    for (int k = 0; k < 4; ++k)
    {
      rs.fx_n[k] = 1.0;
      rs.fz_n[k] = -1.0;
    }
    for (int j = 0; j < 3; ++j)
    {
      rs.fx_n[sol->taut[j]] = sol->cables[j].fx_n;
      rs.fz_n[sol->taut[j]] = sol->cables[j].fz_n;
    }
    const auto jinv = core::inverseJacobian(model_, rs);
    sim::CableArray motors = plant_.motorAngles();
    for (int k = 0; k < 4; ++k)
    {
      const double rate = jinv.row(k).dot(v);
      motors[k] += rate / (plant_.effectiveDrumRadius(k) * geometry().winch.reduction) * dt;
    }
    ASSERT_TRUE(plant_.step(dt, motors, 0.0).ok);
    truth_.push_back({plant_.time(), plant_.position()});
    while (truth_.size() > 300)
    {
      truth_.pop_front();
    }
  }

  /// Accelerometers -> slack detector (at the estimated state) -> estimator; `slack`: the
  /// plant's slack cable before the step.
  void feedAccelerometers(int slack)
  {
    sim::DrumKinematics kin;
    plant_.fillDrumKinematics(&kin);
    kin.time_s = plant_.time();
    sim::CableAccelSample sample;
    if (accel_.step(kin, &sample))
    {
      const EstimatedState& st = estimator_.state();
      detector_.setRobotState(st.stamp_s, st.robot.b_m, st.load_mass_kg, st.tension_n, st.valid());
      detector_.addSample(sample.stamp_s, sample.specific_force, sample.valid);
      const SlackEstimate& e = detector_.evaluate(sample.stamp_s);
      if (feed_slack_)
      {
        SlackInput in;
        in.stamp_s = e.stamp_s;
        in.slack_cable = e.slack_cable;
        in.confident = e.confident;
        in.from_accelerometers = e.source == SlackSource::kAccelerometers;
        in.extra_length_m = e.extra_length_m;
        in.gamma_m_rad = e.gamma_m_rad;
        in.sensor_ok = e.sensor_ok;
        estimator_.onSlack(in);
      }
      if (e.confident && plant_.freeLength(slack) - tautLength(slack) >= 0.005)
      {
        ++slack_states_;
        slack_right_ += e.slack_cable == slack ? 1 : 0;
      }
    }
  }

  /// Encoders: the driver's angle from 4096 counts per motor turn.
  void feedEncoders()
  {
    WinchSample w;
    w.stamp_s = plant_.time();
    w.sequence = ++sequence_;
    for (int k = 0; k < 4; ++k)
    {
      const double count = std::round(plant_.motorAngles()[k] / (2.0 * M_PI) * 4096.0);
      w.motor_angle_rad[k] = count * 2.0 * M_PI / 4096.0 + encoder_offset_[k];
    }
    if (stale_sync_ > 0)
    {
      // The drives did not answer: the driver holds their last angles.
      --stale_sync_;
      w.motor_angle_rad = held_angles_;
      w.fresh = false;
    }
    held_angles_ = w.motor_angle_rad;
    last_state_ = estimator_.onWinchState(w);
  }

  /// Lidar fixes, 2 mm, 1 Hz each, x-y and z out of phase, from 0.3 s / 0.2 s ago.
  void feedFixes()
  {
    const long ms = std::lround(plant_.time() * 1000.0);
    if (lidar_on_ && ms % 1000 == 0)
    {
      const Vector3d b = truthAt(plant_.time() - 0.3);
      PoseFix f;
      f.stamp_s = plant_.time() - 0.3;
      f.x_m = b.x() + noise_(rng_);
      f.y_m = b.y() + noise_(rng_);
      f.x_m += pose_offset_.x();
      f.y_m += pose_offset_.y();
      if (outlier_every_ > 0 && ++pose_fixes_sent_ % outlier_every_ == 0)
      {
        // A bad scan: off by outlier_m in a direction that turns from fix to fix.
        const double a = 2.39996 * static_cast<double>(pose_fixes_sent_);
        f.x_m += outlier_m_ * std::cos(a);
        f.y_m += outlier_m_ * std::sin(a);
      }
      last_fix_ = estimator_.onPoseFix(f);
    }
    if (lidar_on_ && height_on_ && ms % 1000 == 500)
    {
      HeightFix h;
      h.stamp_s = plant_.time() - 0.2;
      h.z_m = truthAt(h.stamp_s).z() + noise_(rng_);
      last_fix_ = estimator_.onHeightFix(h);
    }
  }

  void score()
  {
    if (last_state_.valid())
    {
      const double e = (last_state_.robot.b_m - plant_.position()).norm();
      if (e > max_error_)
      {
        max_error_ = e;
        max_error_t_ = plant_.time();
      }
      sq_sum_ += e * e;
      ++valid_states_;
    }
  }

  void run(double seconds)
  {
    const int n = static_cast<int>(std::lround(seconds / 0.01));
    for (int i = 0; i < n && !::testing::Test::HasFatalFailure(); ++i)
    {
      step();
    }
  }

  Vector3d truthAt(double t) const
  {
    for (auto it = truth_.rbegin(); it != truth_.rend(); ++it)
    {
      if (it->first <= t + 1e-9)
      {
        return it->second;
      }
    }
    return truth_.front().second;
  }

  double tautLength(int cable) const
  {
    return tautCableModel(model_, plant_.position(), plant_.loadMass()).l0_taut_m[cable];
  }

  double error() const { return (last_state_.robot.b_m - plant_.position()).norm(); }
  double rmsError() const { return std::sqrt(sq_sum_ / std::max(1L, valid_states_)); }
  void resetStats()
  {
    max_error_ = sq_sum_ = 0.0;
    valid_states_ = 0;
  }

  sim::Plant plant_;
  bool started_;
  sim::CableAccelSim accel_;
  core::KinematicsModel model_;
  SlackDetector detector_;
  StateEstimatorConfig config_;
  StateEstimator estimator_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 0.002};
  std::deque<std::pair<double, Vector3d>> truth_;
  EstimatedState last_state_;
  FixResult last_fix_;
  Vector3d centre_;
  double radius_m_ = 0.3;
  double speed_m_s_ = 0.03;
  bool lidar_on_ = true;
  bool height_on_ = true;
  bool feed_slack_ = true;
  Vector3d pose_offset_ = Vector3d::Zero();
  int outlier_every_ = 0;
  double outlier_m_ = 0.0;
  long pose_fixes_sent_ = 0;
  core::CableArray encoder_offset_{};
  int stale_sync_ = 0;
  core::CableArray held_angles_{};
  std::uint64_t sequence_ = 0;
  double max_error_ = 0.0, sq_sum_ = 0.0, max_error_t_ = 0.0;
  long valid_states_ = 0;
  long slack_states_ = 0, slack_right_ = 0;
};

double radiusError(const Rig& rig, int k)
{
  return rig.estimator_.radii().radius(k) / rig.plant_.effectiveDrumRadius(k) - 1.0;
}
}  // namespace

TEST(StateEstimator, InvalidUntilTheFirstLidarFixThenAnchoredOnIt)
{
  Rig rig(shippedConfig(), 1.0);
  rig.lidar_on_ = false;
  rig.run(0.5);
  EXPECT_EQ(rig.last_state_.status, StateStatus::kInvalid);
  EXPECT_TRUE(rig.last_state_.flags & kFlagNoFix);
  EXPECT_STREQ(rig.last_state_.text.data(), "waiting for the first lidar fix");
  EXPECT_TRUE(std::isinf(rig.last_state_.lidar_fix_age_s));
  PoseFix f;
  f.stamp_s = rig.plant_.time();
  f.x_m = rig.plant_.position().x();
  f.y_m = rig.plant_.position().y();
  EXPECT_EQ(rig.estimator_.onPoseFix(f).outcome, FixOutcome::kStored);
  rig.run(0.02);
  EXPECT_EQ(rig.last_state_.status, StateStatus::kInvalid);
  EXPECT_STREQ(rig.last_state_.text.data(), "waiting for the first lidar fix (height)");
  rig.lidar_on_ = true;
  for (int i = 0; i < 150 && !rig.estimator_.anchored(); ++i)
  {
    rig.step();
  }
  ASSERT_TRUE(rig.estimator_.anchored());
  rig.run(0.02);
  // Anchored before the slack detector could say anything (it needs B): provisional until a
  // fix anchors it again with the accelerometers' angles.
  EXPECT_TRUE(rig.last_state_.flags & kFlagProvisional);
  EXPECT_EQ(rig.last_state_.status, StateStatus::kDegraded);
  EXPECT_NE(std::string(rig.last_state_.text.data()).find("provisional"), std::string::npos);
  rig.run(1.5);
  EXPECT_FALSE(rig.last_state_.flags & kFlagProvisional);
  // Anchored on the fixes, then the slack detector settles: OK, B within the fixes' noise.
  rig.run(2.0);
  EXPECT_EQ(rig.last_state_.status, StateStatus::kOk) << rig.last_state_.text.data();
  EXPECT_LT(rig.error(), 0.006);
  EXPECT_TRUE(rig.last_state_.fk_certified);
  EXPECT_EQ(rig.last_state_.slack_cable, 3);
  EXPECT_TRUE(rig.last_state_.slack_from_accelerometers);
  EXPECT_LT(rig.last_state_.lidar_fix_age_s, 1.5);
}

TEST(StateEstimator, TracksTruthWithinACentimetreFromA5PercentWrongRadius)
{
  Rig rig(shippedConfig(), 1.05);
  rig.run(3.0);
  ASSERT_TRUE(rig.estimator_.anchored());
  rig.resetStats();
  std::array<double, 4> start_error;
  for (int k = 0; k < 4; ++k)
  {
    start_error[k] = std::abs(radiusError(rig, k));
  }
  rig.run(90.0);
  std::printf("estimated radius: B error %.2f mm RMS, %.2f mm max; radius errors",
              1e3 * rig.rmsError(), 1e3 * rig.max_error_);
  for (int k = 0; k < 4; ++k)
  {
    std::printf(" %+.2f %%", 100.0 * radiusError(rig, k));
  }
  std::printf("; slack identified %ld / %ld; max error at t = %.2f s\n", rig.slack_right_,
              rig.slack_states_, rig.max_error_t_);
  EXPECT_LT(rig.max_error_, 0.01);
  EXPECT_LT(rig.rmsError(), 0.004);
  for (int k = 0; k < 4; ++k)
  {
    EXPECT_GT(rig.estimator_.radii().updates(k), 5) << k;
    EXPECT_LT(std::abs(radiusError(rig, k)), 0.02) << k;
    EXPECT_LT(std::abs(radiusError(rig, k)), start_error[k]) << k;
  }
  EXPECT_GE(rig.slack_right_, 0.99 * rig.slack_states_);
  EXPECT_GT(rig.slack_states_, 5000);
  EXPECT_EQ(rig.estimator_.counters().fk_uncertified_total, 0);
}

TEST(StateEstimator, TheAnchorOffsetTakesTheFixStepsOutOfTheMotion)
{
  // A fix steps B (the correction); b - anchor_offset, what the wall localiser de-skews with,
  // must move with the encoders only: no step at the fixes, here 2 cm ones.
  Rig rig(shippedConfig(), 1.05);
  rig.run(3.0);
  ASSERT_TRUE(rig.estimator_.anchored());
  rig.pose_offset_ = Vector3d(0.02, -0.01, 0.0);
  EstimatedState previous = rig.last_state_;
  double worst_b = 0.0, worst_track = 0.0;
  for (int i = 0; i < 800; ++i)
  {
    rig.step();
    const EstimatedState& s = rig.last_state_;
    ASSERT_TRUE(s.valid());
    const double dt = s.stamp_s - previous.stamp_s;
    worst_b = std::max(worst_b, (s.robot.b_m - previous.robot.b_m).norm() - 0.03 * dt);
    const Vector3d track = s.robot.b_m - s.anchor_offset_m;
    const Vector3d track_before = previous.robot.b_m - previous.anchor_offset_m;
    worst_track = std::max(worst_track, (track - track_before).norm() - 0.03 * dt);
    previous = s;
  }
  EXPECT_GT(worst_b, 0.005);       // the fixes did step B
  EXPECT_LT(worst_track, 2e-4);    // not its encoder track
  EXPECT_GT(rig.last_state_.anchor_offset_m.head<2>().norm(), 0.01);
  EXPECT_LT(rig.last_state_.b_velocity_m_s.norm(), 0.04);  // no velocity spike either
}

TEST(StateEstimator, LidarBlackoutDegradesThenInvalidatesAndTheEstimatedRadiusDriftsLess)
{
  double drift[2];
  for (int estimate = 0; estimate < 2; ++estimate)
  {
    StateEstimatorConfig c = shippedConfig();
    c.estimate_radius = estimate == 1;
    Rig rig(c, 1.05);
    rig.speed_m_s_ = 0.06;
    rig.run(60.0);
    rig.lidar_on_ = false;
    double last_cov = 0.0;
    double cov_at_1s = 0.0;
    bool degraded_seen = false;
    for (int i = 0; i < 1500; ++i)  // 15 s without fixes
    {
      rig.step();
      const EstimatedState& s = rig.last_state_;
      // The drift grows with the pay-out turned (its map to B changes a little with B).
      last_cov = s.b_covariance_m2.trace();
      if (i == 100)
      {
        cov_at_1s = last_cov;
      }
      if (s.lidar_fix_age_s > 3.5 && s.lidar_fix_age_s < 9.5)
      {
        if (estimate == 1)
        {
          EXPECT_EQ(s.status, StateStatus::kDegraded) << s.text.data();
        }
        else
        {
          // A constant radius 5 % off: the encoders-only lengths soon need a cable tension
          // beyond the working limit (cable.max_tension), the FK refuses them and the state
          // is invalid before the lidar's own limit. Never OK either way.
          EXPECT_NE(s.status, StateStatus::kOk) << s.text.data();
        }
        EXPECT_TRUE(s.flags & kFlagLidarSilent);
        degraded_seen = true;
      }
      if (s.lidar_fix_age_s > 10.5)
      {
        EXPECT_EQ(s.status, StateStatus::kInvalid);
        EXPECT_TRUE(s.flags & kFlagLidarLost);
        EXPECT_NE(std::string(s.text.data()).find("lidar x-y silent"), std::string::npos);
      }
    }
    EXPECT_TRUE(degraded_seen);
    EXPECT_GT(last_cov, 2.0 * cov_at_1s);
    drift[estimate] = rig.error();
    std::printf("%s radius: B error after 15 s of blackout at 6 cm/s: %.1f mm (1-sigma %.1f mm)\n",
                estimate ? "estimated" : "constant ", 1e3 * drift[estimate],
                1e3 * std::sqrt(last_cov));
    // Back: the next fixes pull it in. Known gap: after the constant-radius ablation froze the
    // FK on over-limit lengths (16 cm off), the fixes are refused as too far and the state does
    // not recover; only the estimated-radius run is required to.
    rig.lidar_on_ = true;
    rig.run(5.0);
    if (estimate == 1)
    {
      EXPECT_LT(rig.error(), 0.01);
      EXPECT_TRUE(rig.last_state_.valid());
    }
  }
  EXPECT_LT(drift[1], drift[0]);
}

TEST(StateEstimator, AHiddenFloorDegradesZForLongerThanTheLidarLimit)
{
  // The vertical lidar along the printed ridge sees no floor for a while: the x-y fixes and
  // the encoders keep B (z too), degraded; invalid only after height_fix_invalid_age.
  StateEstimatorConfig c = shippedConfig();
  ASSERT_GT(c.height_fix_invalid_age_s, c.fix_invalid_age_s);
  Rig rig(c, 1.05);
  rig.speed_m_s_ = 0.03;
  rig.run(60.0);
  rig.height_on_ = false;
  bool degraded_seen = false, lost_seen = false;
  double worst_m = 0.0;
  const int steps = static_cast<int>((c.height_fix_invalid_age_s + 3.0) * 100.0);
  for (int i = 0; i < steps; ++i)
  {
    rig.step();
    const EstimatedState& s = rig.last_state_;
    if (s.height_fix_age_s > c.fix_degraded_age_s + 0.5 &&
        s.height_fix_age_s < c.height_fix_invalid_age_s - 0.5)
    {
      EXPECT_EQ(s.status, StateStatus::kDegraded) << s.height_fix_age_s << ": " << s.text.data();
      EXPECT_TRUE(s.flags & kFlagHeightSilent);
      EXPECT_FALSE(s.flags & kFlagLidarSilent);
      worst_m = std::max(worst_m, rig.error());
      degraded_seen = true;
    }
    if (s.height_fix_age_s > c.height_fix_invalid_age_s + 0.5)
    {
      EXPECT_EQ(s.status, StateStatus::kInvalid);
      EXPECT_TRUE(s.flags & kFlagHeightLost);
      EXPECT_NE(std::string(s.text.data()).find("lidar height silent"), std::string::npos);
      lost_seen = true;
    }
  }
  EXPECT_TRUE(degraded_seen);
  EXPECT_TRUE(lost_seen);
  std::printf("%.0f s without a height fix at 3 cm/s: B error at most %.1f mm\n",
              c.height_fix_invalid_age_s, 1e3 * worst_m);
  EXPECT_LT(worst_m, 0.01);
}

TEST(StateEstimator, UncertifiedFkKeepsTheLastStateCountsAndThenInvalidates)
{
  Rig rig(shippedConfig(), 1.0);
  rig.run(4.0);
  ASSERT_EQ(rig.last_state_.status, StateStatus::kOk) << rig.last_state_.text.data();
  const Vector3d before = rig.last_state_.robot.b_m;
  const core::CableArray lengths = rig.last_state_.free_length_m;
  const double mass = rig.estimator_.loadMass();
  // A load far beyond the platform's mass range: no FK answer; the last state is kept, its
  // lengths with it.
  rig.estimator_.setLoadMass(1e6);
  rig.run(0.05);
  EXPECT_FALSE(rig.last_state_.fk_certified);
  EXPECT_EQ(rig.last_state_.status, StateStatus::kDegraded);
  EXPECT_TRUE(rig.last_state_.flags & kFlagFkNotCertified);
  EXPECT_LT((rig.last_state_.robot.b_m - before).norm(), 0.01);
  EXPECT_EQ(rig.last_state_.fk_uncertified_count, 5u);
  for (int k = 0; k < 4; ++k)
  {
    EXPECT_EQ(rig.last_state_.free_length_m[k], lengths[k]) << k;
  }
  rig.lidar_on_ = false;
  rig.run(0.1);
  EXPECT_EQ(rig.last_state_.status, StateStatus::kInvalid);
  EXPECT_TRUE(rig.last_state_.flags & kFlagFkInvalid);
  rig.estimator_.setLoadMass(mass);
  rig.run(0.02);
  EXPECT_TRUE(rig.last_state_.fk_certified);
  EXPECT_TRUE(rig.last_state_.valid()) << rig.last_state_.text.data();
  EXPECT_EQ(rig.last_state_.fk_uncertified_count, 0u);
}

TEST(StateEstimator, EncoderStepsBeyondTheMotorSpeedAreDroppedNotPublished)
{
  Rig rig(shippedConfig(), 1.0);
  rig.run(4.0);
  ASSERT_EQ(rig.last_state_.status, StateStatus::kOk) << rig.last_state_.text.data();
  // One sample 1e5 rad off (a corrupt frame), then an offset of -300 motor turns that stays
  // (a drive that restarted its count): neither is motion of the winch.
  auto lengths_sane = [&]()
  {
    for (int k = 0; k < 4; ++k)
    {
      const double l0 = rig.last_state_.free_length_m[k];
      if (!(std::abs(l0 - rig.plant_.freeLength(k)) < 0.05))
      {
        ADD_FAILURE() << "cable " << k << " free length " << l0 << " m, truth "
                      << rig.plant_.freeLength(k) << " m, state "
                      << rig.last_state_.text.data();
        return false;
      }
    }
    return true;
  };
  rig.encoder_offset_[0] = 1e5;
  rig.step();
  EXPECT_TRUE(lengths_sane());
  EXPECT_TRUE(rig.last_state_.valid());
  EXPECT_TRUE(rig.last_state_.flags & kFlagEncoderGlitch) << rig.last_state_.text.data();
  rig.encoder_offset_[0] = -300.0 * 2.0 * M_PI;
  for (int i = 0; i < 300 && lengths_sane(); ++i)
  {
    rig.step();
    ASSERT_TRUE(rig.last_state_.valid()) << rig.last_state_.text.data();
    ASSERT_LT(rig.error(), 0.01);
  }
  EXPECT_EQ(rig.estimator_.counters().encoder_glitches, 2);
  EXPECT_EQ(rig.estimator_.counters().fk_uncertified_total, 0);
  EXPECT_FALSE(rig.last_state_.flags & kFlagEncoderGlitch);  // a second later: cleared
  // Drives silent for 0.6 s (their angles held), then the motion of those SYNCs at once: that
  // is motion, not a glitch.
  rig.stale_sync_ = 60;
  rig.run(1.0);
  EXPECT_EQ(rig.estimator_.counters().encoder_glitches, 2);
  EXPECT_LT(rig.error(), 0.01);
}

TEST(StateEstimator, FarFixesAreRefusedThenTrustedWhenTheyPersist)
{
  Rig rig(shippedConfig(), 1.0);
  rig.run(4.0);
  rig.pose_offset_ = Vector3d(0.15, 0.0, 0.0);
  rig.run(1.0);
  EXPECT_EQ(rig.last_fix_.outcome, FixOutcome::kRejected);
  rig.run(0.01);  // the next state carries it
  EXPECT_TRUE(rig.last_state_.flags & kFlagFixRejected);
  EXPECT_EQ(rig.last_state_.status, StateStatus::kDegraded);
  EXPECT_LT(rig.error(), 0.01);  // the encoders hold B meanwhile
  // Three in a row agree with each other: re-anchored on the lidar (B jumps by 15 cm).
  rig.run(2.0);
  EXPECT_EQ(rig.last_fix_.outcome, FixOutcome::kAnchored);
  rig.run(0.01);
  EXPECT_EQ(rig.estimator_.counters().reanchors, 2);  // the first anchor and this one
  EXPECT_NEAR(rig.last_state_.robot.b_m.x() - rig.plant_.position().x(), 0.15, 0.01);
}

TEST(StateEstimator, SlackDetectionLostIsDegradedAndFallsBackToTheForces)
{
  Rig rig(shippedConfig(), 1.0);
  rig.run(4.0);
  ASSERT_EQ(rig.last_state_.status, StateStatus::kOk);
  rig.feed_slack_ = false;
  rig.run(1.0);
  EXPECT_EQ(rig.last_state_.status, StateStatus::kDegraded);
  EXPECT_TRUE(rig.last_state_.flags & kFlagSlackLost);
  EXPECT_FALSE(rig.last_state_.slack_from_accelerometers);
  EXPECT_EQ(rig.last_state_.slack_cable, 3);  // the least loaded cable of the FK
  EXPECT_LT(rig.error(), 0.01);
}

TEST(StateEstimator, LoadMassFollowsTheValve)
{
  StateEstimator e(geometry(), shippedConfig());
  EXPECT_DOUBLE_EQ(e.loadMass(), 60.0);
  e.onValve(10.0, 1.0);
  e.onValve(110.0, 0.5);
  e.onValve(210.0, 0.0);
  EXPECT_NEAR(e.loadMass(), 60.0 - 0.0056 * (100.0 + 50.0), 1e-9);
  e.onValve(220.0, NAN);  // nonsense closes the valve in the model
  EXPECT_NEAR(e.loadMass(), 60.0 - 0.0056 * 150.0, 1e-9);
  e.setLoadMass(1.0);  // never below the empty drum
  EXPECT_DOUBLE_EQ(e.loadMass(), 10.0);
}

TEST(StateEstimatorConfig, ShippedSectionLoadsAndBadValuesAreNamed)
{
  const StateEstimatorConfig c = shippedConfig();
  EXPECT_TRUE(c.estimate_radius);
  EXPECT_DOUBLE_EQ(c.reduction, geometry().winch.reduction);
  auto error = [](const std::string& body)
  {
    try
    {
      loadStateEstimatorConfig(core::YamlReader::fromString(body, "est.yaml"), geometry());
    }
    catch (const core::ConfigError& e)
    {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string e1 = error("kinematics: {initial_drum_radius: 0.5}");
  EXPECT_NE(e1.find("est.yaml"), std::string::npos) << e1;
  EXPECT_NE(e1.find("kinematics.initial_drum_radius"), std::string::npos) << e1;
  EXPECT_NE(e1.find("0.5"), std::string::npos) << e1;
  EXPECT_NE(
      error("kinematics: {initial_drum_radius: 0.05, initial_mass: 500}").find("initial_mass"),
      std::string::npos);
  EXPECT_NE(error("kinematics: {initial_drum_radius: 0.05, fix_degraded_age: 20}")
                .find("fix_invalid_age"),
            std::string::npos);
  EXPECT_NE(error("kinematics: {initial_drum_radius: 0.05, radius_estimator: {gain: 1}}")
                .find("unknown key"),
            std::string::npos);
  EXPECT_NE(error("kinematics: {}").find("initial_drum_radius"), std::string::npos);
}

TEST(SyncClock, JitteredAndOutlyingStampsDoNotMoveTheSyncTime)
{
  // As measured on the simulator at 5x: stamps 0-20 ms late, 2 % of them 0.1 s early or
  // late, and the counter-to-clock offset drifting by 50 ms over a minute.
  SyncClock clock(0.01, 200);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(0.0, 0.02);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  for (std::uint64_t k = 1000; k < 7000; ++k)
  {
    const double t_true = 5.0 + 0.01 * k + 0.05 * (k - 1000) / 6000.0;
    double stamp = t_true + jitter(rng);
    const double r = u(rng);
    stamp += r < 0.01 ? -0.1 : r < 0.02 ? 0.08 : 0.0;
    // Before the machine's clock runs the stamps are frozen at 0 (simulated time not started).
    const double t = clock.time(k, k < 1300 ? 0.0 : stamp);
    if (k > 1600)
    {
      worst = std::max(worst, std::abs(t - t_true));
    }
  }
  EXPECT_LT(worst, 0.015);  // the median jitter (10 ms) plus a little, never an outlier
  // A counter that goes back restarts the clock; a NaN stamp keeps it.
  EXPECT_NEAR(clock.time(5, 100.0), 100.0, 1e-12);
  EXPECT_NEAR(clock.time(6, NAN), 100.01, 1e-9);
}

TEST(SyncClock, ARestartForgetsTheOldCounterWhereverItsWindowStood)
{
  // 150 samples into a window of 200 (not full, not at its start): the counter goes back, and
  // the new counter's offset alone must give the time, none of the old counter's samples.
  SyncClock clock(0.01, 200);
  for (std::uint64_t k = 1000; k < 1150; ++k)
  {
    clock.time(k, 0.01 * k);
  }
  EXPECT_NEAR(clock.time(5, 100.0), 100.0, 1e-12);
  EXPECT_NEAR(clock.time(6, 100.01), 100.01, 1e-12);
  EXPECT_NEAR(clock.time(7, NAN), 100.02, 1e-9);
}

TEST(StateEstimator, AFixMovesTheStateByItsGainTimesTheInnovation)
{
  // The correction a fix asks for (gain x innovation) is where the next state is: the
  // re-anchored cables and the FK must not give part of it back.
  Rig rig(shippedConfig(), 1.0);
  rig.run(5.0);
  ASSERT_TRUE(rig.estimator_.anchored());
  rig.pose_offset_ = Vector3d(0.01, -0.008, 0.0);
  int checked = 0, followed = 0;
  for (int i = 0; i < 1500; ++i)
  {
    const std::uint64_t fixes = rig.estimator_.counters().pose_fixes;
    rig.step();
    if (rig.estimator_.counters().pose_fixes == fixes || rig.last_fix_.outcome != FixOutcome::kUpdated)
    {
      continue;
    }
    // The fix came after this step's state: the next state carries it.
    const EstimatedState before = rig.last_state_;
    const Vector3d asked = rig.last_fix_.correction_m;
    rig.step();
    const Vector3d moved = rig.last_state_.robot.b_m - before.robot.b_m;
    // The motion of one step is 0.3 mm at 3 cm/s.
    const double miss = (moved - asked).head<2>().norm();
    std::printf("fix: innovation (%.2f, %.2f) mm, asked (%.2f, %.2f) mm, moved (%.2f, %.2f) mm\n",
                1e3 * rig.last_fix_.innovation_m.x(), 1e3 * rig.last_fix_.innovation_m.y(),
                1e3 * asked.x(), 1e3 * asked.y(), 1e3 * moved.x(), 1e3 * moved.y());
    followed += miss < 0.0005 ? 1 : 0;
    ++checked;
  }
  EXPECT_GE(checked, 10);
  // A fix that lands while the slack cable changes may be partly taken back by the new triplet.
  EXPECT_GE(followed, 0.85 * checked) << followed << " of " << checked;
}

TEST(StateEstimator, AnOutlyingFixMovesBLittle)
{
  // Every 6th x-y fix 15 mm off (a scan spoilt by a person, a swing): with the outlier weight
  // B stays near truth; without it each bad fix pulls B by about half its error.
  double max_error[2];
  for (int weighted = 0; weighted < 2; ++weighted)
  {
    StateEstimatorConfig c = shippedConfig();
    c.outlier_sigma = weighted ? shippedConfig().outlier_sigma : 0.0;
    Rig rig(c, 1.0);
    rig.run(5.0);
    ASSERT_TRUE(rig.estimator_.anchored());
    rig.outlier_every_ = 6;
    rig.outlier_m_ = 0.015;
    rig.resetStats();
    rig.run(60.0);
    max_error[weighted] = rig.max_error_;
    std::printf("outlier weight %s: B error %.2f mm RMS, %.2f mm max\n", weighted ? "on " : "off",
                1e3 * rig.rmsError(), 1e3 * rig.max_error_);
  }
  EXPECT_LT(max_error[1], 0.75 * max_error[0]);
  EXPECT_LT(max_error[1], 0.0075);
}
