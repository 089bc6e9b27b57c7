// Wall localisation on simulated scans of the reference room (truth known): the ranked
// candidates at start-up, tilt, the EAST window, people, moving drum, tracking, confirmation.
#include "cdpr_printer/estimation/wall_localizer.h"
#include "cdpr_printer/estimation/localization_session.h"

#include <gtest/gtest.h>

#include "test_estimation_scan_sim.h"

#include <cmath>
#include <cstdio>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;
using Eigen::Vector3d;

namespace
{
constexpr double kDeg = M_PI / 180.0;

WallLocalizer makeLocalizer()
{
  const LidarEstimationConfig& c = test::shippedEstimationConfig();
  return WallLocalizer(test::referenceGeometry(), c.lidar, c.wall_localizer);
}

struct Scans
{
  std::vector<LaserScan> scans;
  std::vector<ScanInput> inputs;
};

/// 3 scans per horizontal lidar of a static drum.
Scans staticScans(const sim::DrumPose& pose, const sim::Room& room, std::uint64_t seed, int n = 3)
{
  Scans s;
  s.scans.reserve(2 * n);
  for (int k = 0; k < n; ++k)
  {
    for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
    {
      s.scans.push_back(test::simulateScan(
          id, k * 1.0, [&](double) { return pose; }, room, seed + 17 * k + static_cast<int>(id)));
    }
  }
  for (const LaserScan& scan : s.scans)
  {
    s.inputs.push_back(ScanInput{&scan, test::gravityDrum(pose)});
  }
  return s;
}
}  // namespace

TEST(WallLocalizer, StaticCandidatesOverTheWorkspace)
{
  // Datasheet noise, tilted and turned drum, 40 poses over the workspace: the best candidate
  // is right; its error agrees with its covariance; the accuracy is printed for the README.
  const core::Geometry& g = test::referenceGeometry();
  WallLocalizer loc = makeLocalizer();
  const sim::Room room(g, test::emptyRoom(), 1);
  double sum_sq = 0.0, worst = 0.0, worst_yaw = 0.0, worst_sigma = 0.0;
  int k = 0;
  for (double x : {-1.6, -0.5, 0.0, 0.7, 1.6})
  {
    for (double y : {-1.6, 0.0, 1.0, 2.0})
    {
      for (double z : {0.8, 1.6})
      {
        ++k;
        const double yaw = (k % 7 - 3) * 1.0 * kDeg;
        const sim::DrumPose pose =
            test::drumPose(Vector3d(x, y, z), yaw, 0.3 * kDeg * (k % 3 - 1), 0.2 * kDeg);
        const Scans s = staticScans(pose, room, 100 + k);
        const LocalizeResult r = loc.localize(s.inputs, LocalizeOptions());
        ASSERT_TRUE(r.ok) << r.message;
        const Candidate& c = r.candidates.front();
        EXPECT_TRUE(c.plausible && c.refined);
        EXPECT_EQ(c.c.wall, Wall::kNorth);
        EXPECT_EQ(c.c.lidar, LidarId::kNorth);
        EXPECT_EQ(c.d.wall, x < 0.3 ? Wall::kWest : Wall::kEast);
        const Eigen::Vector3d e(c.pose.x - x, c.pose.y - y, c.pose.yaw - test::yawOf(pose));
        // Mahalanobis distance within 4 sigmas (3 d.o.f.).
        EXPECT_LT(e.dot(c.covariance.ldlt().solve(e)), 16.0 * 3.0) << x << " " << y;
        EXPECT_LT(e.head<2>().norm(), 0.008) << x << " " << y;
        EXPECT_LT(std::abs(e.z()), 0.2 * kDeg);
        sum_sq += e.head<2>().squaredNorm();
        worst = std::max(worst, e.head<2>().norm());
        worst_yaw = std::max(worst_yaw, std::abs(e.z()));
        worst_sigma =
            std::max(worst_sigma, std::sqrt(c.covariance(0, 0) + c.covariance(1, 1)));
      }
    }
  }
  std::printf("static, 3 scans x 2 lidars, %d poses: (x, y) error RMS %.2f mm, max %.2f mm; "
              "yaw max %.3f deg; reported sigma max %.2f mm\n",
              k, std::sqrt(sum_sq / k) * 1e3, worst * 1e3, worst_yaw / kDeg, worst_sigma * 1e3);
}

TEST(WallLocalizer, NoiselessScansAreExactWithTiltAndTheWindow)
{
  // Without noise the answer is exact: no bias from the tilt, the EAST window's recess
  // (B high enough for the lidar plane to cross it), the seam or the lidar offsets.
  const core::Geometry& g = test::referenceGeometry();
  WallLocalizer loc = makeLocalizer();
  const sim::Room room(g, test::emptyRoom(), 1);
  for (const Vector3d& b : {Vector3d(1.6, 0.2, 1.7), Vector3d(1.2, 0.5, 1.55),
                            Vector3d(-1.0, -1.2, 0.9), Vector3d(0.0, 1.9, 1.2)})
  {
    const sim::DrumPose pose = test::drumPose(b, 2.5 * kDeg, 1.5 * kDeg, -2.0 * kDeg);
    Scans s;
    s.scans.reserve(6);
    for (int k = 0; k < 3; ++k)
    {
      for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
      {
        s.scans.push_back(test::simulateScan(
            id, k, [&](double) { return pose; }, room, 1, false));
      }
    }
    for (const LaserScan& scan : s.scans)
    {
      s.inputs.push_back(ScanInput{&scan, test::gravityDrum(pose)});
    }
    for (bool height_known : {false, true})
    {
      LocalizeOptions o;
      o.b_height_m = height_known ? b.z() : std::numeric_limits<double>::quiet_NaN();
      const LocalizeResult r = loc.localize(s.inputs, o);
      ASSERT_TRUE(r.ok) << r.message;
      const Candidate& c = r.candidates.front();
      EXPECT_NEAR(c.pose.x, b.x(), 1e-4) << b.transpose() << " " << height_known;
      EXPECT_NEAR(c.pose.y, b.y(), 1e-4) << b.transpose();
      EXPECT_NEAR(c.pose.yaw, test::yawOf(pose), 1e-5);
      EXPECT_LT(c.rms_m, 1e-4);
    }
  }
}

TEST(WallLocalizer, TheWindowRecessWouldPullTheEastWall)
{
  // The same noiseless scans with the recess treated as the wall plane: the refined x moves.
  // This is what the window handling removes (previous test: exact).
  core::Geometry g = test::referenceGeometry();
  const sim::Room room(g, test::emptyRoom(), 1);
  const Vector3d b(1.6, 0.2, 1.7);
  const sim::DrumPose pose = test::drumPose(b, 0.0);
  Scans s;
  s.scans.reserve(2);
  for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
  {
    s.scans.push_back(test::simulateScan(id, 0, [&](double) { return pose; }, room, 1, false));
  }
  for (const LaserScan& scan : s.scans)
  {
    s.inputs.push_back(ScanInput{&scan, test::gravityDrum(pose)});
  }
  g.walls.east_window.depth_m = 0.0;  // the localiser is told there is no window
  const LidarEstimationConfig& c = test::shippedEstimationConfig();
  WallLocalizer blind(g, c.lidar, c.wall_localizer);
  const LocalizeResult r = blind.localize(s.inputs, LocalizeOptions());
  ASSERT_TRUE(r.ok) << r.message;
  EXPECT_GT(std::abs(r.candidates.front().pose.x - b.x()), 5e-4);
}

TEST(WallLocalizer, PeopleInFrontOfTheSideWalls)
{
  // Visitors standing 0.2-0.5 m in front of the WEST wall, where the SOUTH lidar sees it.
  const core::Geometry& g = test::referenceGeometry();
  sim::RoomConfig rc;
  rc.people_count = 3;
  rc.public_x_m = Eigen::Vector2d(-2.25, -2.0);
  rc.public_y_m = Eigen::Vector2d(-4.0, -3.0);
  rc.walk_speed_m_per_s = Eigen::Vector2d(0.01, 0.02);
  rc.pause_s = Eigen::Vector2d(1000.0, 2000.0);
  sim::Room room(g, rc, 5);
  room.step(0.0);
  WallLocalizer loc = makeLocalizer();
  const sim::DrumPose pose = test::drumPose(Vector3d(-1.2, -1.0, 1.0), 1.0 * kDeg);
  const Scans s = staticScans(pose, room, 300);
  // The SOUTH lidar does see them.
  sim::LidarSim south(test::simLidar(LidarId::kSouth), 1);
  int on_people = 0;
  for (int i = 0; i < south.size(); ++i)
  {
    const sim::Ray ray{pose.toWorld(g.platform.lidar_south.position_m),
                       pose.drum_to_world * south.directionLidar(i)};
    on_people += room.castRay(ray, 12.0).surface == sim::Surface::kPerson ? 1 : 0;
  }
  EXPECT_GT(on_people, 10);
  const LocalizeResult r = loc.localize(s.inputs, LocalizeOptions());
  ASSERT_TRUE(r.ok) << r.message;
  const Candidate& c = r.candidates.front();
  EXPECT_LT(std::hypot(c.pose.x + 1.2, c.pose.y + 1.0), 0.006);
  EXPECT_NEAR(c.pose.yaw, 1.0 * kDeg, 0.2 * kDeg);
}

TEST(WallLocalizer, EastWestConfusionAtLargeYawIsARankedCandidate)
{
  // The drum turned by 50 deg, G = [-60, 60] deg: the WEST wall could be the NORTH wall seen
  // at -40 deg. Both readings are listed; the operator's measurement picks the true one.
  const core::Geometry& g = test::referenceGeometry();
  WallLocalizer loc = makeLocalizer();
  const sim::Room room(g, test::emptyRoom(), 1);
  const Vector3d b(-0.8, 0.4, 1.1);
  const sim::DrumPose pose = test::drumPose(b, 50.0 * kDeg);
  const Scans s = staticScans(pose, room, 400);
  LocalizeOptions o;
  o.yaw_range_rad = Eigen::Vector2d(-60.0, 60.0) * kDeg;
  const LocalizeResult r = loc.localize(s.inputs, o);
  ASSERT_TRUE(r.ok) << r.message;
  ASSERT_GE(r.candidates.size(), 2u) << r.message;
  int right = -1, confused = -1;
  for (std::size_t k = 0; k < r.candidates.size(); ++k)
  {
    const Candidate& c = r.candidates[k];
    if (std::hypot(c.pose.x - b.x(), c.pose.y - b.y()) < 0.01 &&
        std::abs(c.pose.yaw - 50.0 * kDeg) < 0.2 * kDeg)
    {
      right = static_cast<int>(k);
    }
    else if (std::abs(c.pose.yaw + 40.0 * kDeg) < 2.0 * kDeg)
    {
      confused = static_cast<int>(k);
    }
  }
  ASSERT_GE(right, 0);
  EXPECT_GE(confused, 0);
  double distance = 0.0;
  std::string message;
  EXPECT_EQ(loc.choose(r.candidates, b.x() + 0.002, b.y() - 0.002, true, true, &distance,
                       &message),
            right)
      << message;
  // With the default G the confusion cannot arise.
  const LocalizeResult narrow = loc.localize(s.inputs, LocalizeOptions());
  EXPECT_FALSE(narrow.ok);
}

TEST(WallLocalizer, ConfirmationPicksTheNearestOrRefuses)
{
  std::vector<Candidate> c(2);
  c[0].pose = PlanarPose{0.5, 1.0, 0.0};
  c[1].pose = PlanarPose{-0.4, 1.0, 0.0};
  WallLocalizer loc = makeLocalizer();
  double d = 0.0;
  std::string message;
  EXPECT_EQ(loc.choose(c, -0.43, 0.0, true, false, &d, &message), 1) << message;
  EXPECT_NEAR(d, 0.03, 1e-12);
  EXPECT_EQ(loc.choose(c, 0.51, 1.02, true, true, &d, &message), 0) << message;
  EXPECT_EQ(loc.choose(c, 0.0, 1.0, true, true, &d, &message), -1);
  EXPECT_NE(message.find("refused"), std::string::npos) << message;
  EXPECT_NE(message.find("0.400 m"), std::string::npos) << message;
  EXPECT_EQ(loc.choose(c, 0.0, 0.0, false, false, &d, &message), -1);
  EXPECT_EQ(loc.choose(c, NAN, 0.0, true, false, &d, &message), -1);
  EXPECT_EQ(loc.choose({}, 0.0, 0.0, true, false, &d, &message), -1);
  EXPECT_NE(message.find("no candidate"), std::string::npos);
}

TEST(WallLocalizer, MovingDrumDeskewedWithTheStateBetweenFixes)
{
  // B moves at 3 cm/s and the drum turns slowly while the 6 scans (3 s) are taken; the state
  // between fixes (here the plant's B, as the encoder-driven state gives it) moves every
  // point to the time of the last ray. Without it the answer lags by centimetres.
  const core::Geometry& g = test::referenceGeometry();
  WallLocalizer loc = makeLocalizer();
  const sim::Room room(g, test::emptyRoom(), 1);
  const Vector3d b0(-0.6, -0.2, 1.0);
  const Vector3d v(0.03 * std::cos(0.6), 0.03 * std::sin(0.6), 0.0);
  const double yaw_rate = 0.2 * kDeg;  // per second: the simulated drum's fastest
  auto pose_at = [&](double t)
  { return test::drumPose(b0 + v * t, 1.0 * kDeg + yaw_rate * t, 0.2 * kDeg, 0.0); };
  Scans s;
  s.scans.reserve(6);
  for (int k = 0; k < 3; ++k)
  {
    for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
    {
      const double t0 = k + (id == LidarId::kSouth ? 1.0 / 3.0 : 0.0);
      s.scans.push_back(test::simulateScan(id, t0, pose_at, room, 500 + 7 * k + int(id)));
      s.inputs.push_back(ScanInput{nullptr, test::gravityDrum(pose_at(t0 + 0.5))});
    }
  }
  for (std::size_t k = 0; k < s.scans.size(); ++k)
  {
    s.inputs[k].scan = &s.scans[k];
  }
  const MotionAtTime motion = [&](double t, DrumMotionSample* out)
  {
    out->b_world = pose_at(t).b_world;
    out->yaw_rad = 0.0;  // no gyro: the yaw drift stays in
    return true;
  };
  LocalizeOptions o;
  o.motion = &motion;
  const LocalizeResult r = loc.localize(s.inputs, o);
  ASSERT_TRUE(r.ok) << r.message;
  const double t_ref = r.reference_time_s;
  EXPECT_NEAR(t_ref, 3.0 + 1.0 / 3.0, 1e-3);  // the SOUTH lidar's last ray
  const PlanarPose truth{pose_at(t_ref).b_world.x(), pose_at(t_ref).b_world.y(),
                         test::yawOf(pose_at(t_ref))};
  const Candidate& c = r.candidates.front();
  EXPECT_LT(std::hypot(c.pose.x - truth.x, c.pose.y - truth.y), 0.005);
  EXPECT_NEAR(c.pose.yaw, truth.yaw, 0.2 * kDeg);
  EXPECT_NEAR(c.yaw_rate, yaw_rate, 0.05 * kDeg);  // no gyro: the localiser measured it
  // Tracking from a prediction 5 cm off converges to the same; 30 cm off is refused.
  const Fix fix = loc.track(s.inputs, PlanarPose{truth.x + 0.05, truth.y - 0.02, truth.yaw}, o);
  ASSERT_TRUE(fix.ok) << fix.message;
  EXPECT_LT(std::hypot(fix.pose.x - truth.x, fix.pose.y - truth.y), 0.005);
  EXPECT_GT(fix.points_north, 100);
  EXPECT_GT(fix.points_side, 100);
  const Fix far = loc.track(s.inputs, PlanarPose{truth.x + 0.3, truth.y, truth.yaw}, o);
  EXPECT_FALSE(far.ok && std::hypot(far.pose.x - truth.x, far.pose.y - truth.y) < 0.01);
  // Without the motion the answer is centimetres off.
  const LocalizeResult lag = loc.localize(s.inputs, LocalizeOptions());
  ASSERT_TRUE(lag.ok);
  EXPECT_GT(std::hypot(lag.candidates.front().pose.x - truth.x,
                       lag.candidates.front().pose.y - truth.y),
            0.02);
}

TEST(WallLocalizer, BlackoutsAndBadInputsAreReported)
{
  const core::Geometry& g = test::referenceGeometry();
  WallLocalizer loc = makeLocalizer();
  const sim::Room room(g, test::emptyRoom(), 1);
  const sim::DrumPose pose = test::drumPose(Vector3d(0.1, 0.1, 1.0), 0.0);
  Scans s = staticScans(pose, room, 600);
  // The NORTH lidar dark: no NORTH wall, no C constraint, no candidate.
  for (LaserScan& scan : s.scans)
  {
    if (scan.lidar == LidarId::kNorth)
    {
      std::fill(scan.ranges.begin(), scan.ranges.end(), std::numeric_limits<float>::infinity());
    }
  }
  const LocalizeResult dark = loc.localize(s.inputs, LocalizeOptions());
  EXPECT_FALSE(dark.ok);
  EXPECT_TRUE(dark.candidates.empty());
  EXPECT_GE(dark.stats.drops.no_return, 3 * 720);
  EXPECT_NE(dark.message.find("no (NORTH, WEST/EAST) pair"), std::string::npos) << dark.message;
  const Fix fix = loc.track(s.inputs, PlanarPose{0.1, 0.1, 0.0}, LocalizeOptions());
  EXPECT_FALSE(fix.ok);
  EXPECT_NE(fix.message.find("not observable"), std::string::npos) << fix.message;
  // Everything dark.
  for (LaserScan& scan : s.scans)
  {
    std::fill(scan.ranges.begin(), scan.ranges.end(), 0.0f);
  }
  const LocalizeResult none = loc.localize(s.inputs, LocalizeOptions());
  EXPECT_FALSE(none.ok);
  EXPECT_NE(none.message.find("no usable points"), std::string::npos) << none.message;
  // A gravity vector the IMU cannot have given: the scans are refused, with the reason.
  Scans t = staticScans(pose, room, 601, 1);
  for (ScanInput& in : t.inputs)
  {
    in.gravity_drum = Vector3d(0.0, 0.0, 1.0);
  }
  const LocalizeResult upside = loc.localize(t.inputs, LocalizeOptions());
  EXPECT_FALSE(upside.ok);
  EXPECT_EQ(upside.stats.scans_rejected, 2);
  EXPECT_NE(upside.message.find("gravity direction"), std::string::npos) << upside.message;
}

TEST(LocalizationSession, StartUpConfirmationThenTracking)
{
  const core::Geometry& g = test::referenceGeometry();
  const LidarEstimationConfig& cfg = test::shippedEstimationConfig();
  const sim::Room room(g, test::emptyRoom(), 1);
  const Vector3d b0(0.2, 0.5, 1.0);
  const Vector3d v(0.03, 0.0, 0.0);
  // Static for 4 s, then moving at 3 cm/s along x.
  auto pose_at = [&](double t) { return test::drumPose(b0 + v * std::max(0.0, t - 4.0), 1.5 * kDeg); };
  LocalizationSession session(g, cfg.lidar, cfg.wall_localizer);
  using Event = LocalizationSession::Event;
  std::vector<Event> events;
  std::string message;
  auto feed = [&](double t0)
  {
    for (double t = t0 - 1.0; t <= t0 + 2.0; t += 0.01)
    {
      session.addGravity(t, test::gravityDrum(pose_at(t)));
      session.addState(t, pose_at(t).b_world);  // the state between fixes
    }
    for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
    {
      const double ts = t0 + (id == LidarId::kSouth ? 1.0 / 3.0 : 0.0);
      events.push_back(session.addScan(
          test::simulateScan(id, ts, pose_at, room, 900 + static_cast<int>(100 * ts)), 1.0));
    }
  };
  feed(0.0);
  feed(1.0);
  EXPECT_EQ(events.back(), Event::kNone);  // 2 scans per lidar: not yet
  EXPECT_FALSE(session.confirm(0.2, 0.5, true, true, &message));
  EXPECT_NE(message.find("no candidate"), std::string::npos) << message;
  feed(2.0);
  ASSERT_EQ(events.back(), Event::kCandidates);
  ASSERT_FALSE(session.candidates().empty()) << session.message();
  EXPECT_FALSE(session.confirmed());
  // A measurement 30 cm away is refused; one 3 mm away accepted.
  EXPECT_FALSE(session.confirm(0.5, 0.5, true, true, &message));
  EXPECT_NE(message.find("refused"), std::string::npos);
  EXPECT_FALSE(session.confirmed());
  ASSERT_TRUE(session.confirm(0.203, 0.5, true, false, &message)) << message;
  EXPECT_TRUE(session.confirmed());
  EXPECT_LT(std::hypot(session.lastFix().x - b0.x(), session.lastFix().y - b0.y()), 0.004);
  EXPECT_FALSE(session.confirm(0.2, 0.5, true, true, &message));
  EXPECT_EQ(message, "already confirmed");
  // Tracking while it moves: a fix after every scan.
  double worst = 0.0;
  for (int k = 3; k < 12; ++k)
  {
    feed(k);
    ASSERT_EQ(events.back(), Event::kFix) << session.message();
    const Vector3d truth = pose_at(session.lastFixTime()).b_world;
    worst = std::max(worst, std::hypot(session.lastFix().x - truth.x(), session.lastFix().y - truth.y()));
  }
  EXPECT_LT(worst, 0.01);
  EXPECT_EQ(session.consecutiveFailures(), 0);
  EXPECT_GE(session.fixes(), 18);
}

TEST(LocalizationSession, UnattendedStartWithAMeasurement)
{
  const core::Geometry& g = test::referenceGeometry();
  const LidarEstimationConfig& cfg = test::shippedEstimationConfig();
  const sim::Room room(g, test::emptyRoom(), 1);
  const sim::DrumPose pose = test::drumPose(Vector3d(-0.7, 1.1, 1.2), -2.0 * kDeg);
  for (double measured_x : {-0.698, -0.2})
  {
    LocalizationSession session(g, cfg.lidar, cfg.wall_localizer);
    session.setUnattended(true, measured_x, false, 0.0);
    LocalizationSession::Event last = LocalizationSession::Event::kNone;
    for (int k = 0; k < 3; ++k)
    {
      for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
      {
        last = session.addScan(
            test::simulateScan(id, k, [&](double) { return pose; }, room, 40 + k), 1.0);
      }
    }
    if (measured_x > -0.5)
    {
      // 50 cm from the only candidate: the unattended start refuses too.
      EXPECT_EQ(last, LocalizationSession::Event::kCandidates);
      EXPECT_FALSE(session.confirmed());
      EXPECT_NE(session.message().find("refused"), std::string::npos) << session.message();
    }
    else
    {
      EXPECT_EQ(last, LocalizationSession::Event::kConfirmed) << session.message();
      EXPECT_FALSE(session.tiltCorrected());  // no IMU given
      EXPECT_LT(std::hypot(session.lastFix().x + 0.7, session.lastFix().y - 1.1), 0.004);
    }
  }
}

TEST(WallLocalizer, UnbiasedWithRangeProportionalNoise)
{
  // 1 % range noise: weights taken from the measured ranges would favour the short draws and
  // pull the NORTH wall closer by 2 sigma_rel^2 r (0.6 mm at 2.85 m). Mean over 40 fixes.
  const core::Geometry& g = test::referenceGeometry();
  WallLocalizer loc = makeLocalizer();
  const sim::Room room(g, test::emptyRoom(), 1);
  const sim::DrumPose pose = test::drumPose(Vector3d(0.0, 0.3, 1.0), -0.95 * kDeg);
  double sum_x = 0.0, sum_y = 0.0;
  const int n = 200;
  for (int k = 0; k < n; ++k)
  {
    const Scans s = staticScans(pose, room, 2000 + 10 * k);
    const LocalizeResult r = loc.localize(s.inputs, LocalizeOptions());
    ASSERT_TRUE(r.ok) << r.message;
    sum_x += r.candidates.front().pose.x - 0.0;
    sum_y += r.candidates.front().pose.y - 0.3;
  }
  std::printf("mean error over %d static fixes: x %.2f mm, y %.2f mm\n", n, sum_x / n * 1e3,
              sum_y / n * 1e3);
  EXPECT_LT(std::abs(sum_x / n), 0.35e-3);
  EXPECT_LT(std::abs(sum_y / n), 0.35e-3);
}

TEST(LocalizationSession, StepsOfTheStateAtFixesAreNotMotion)
{
  // The state between fixes steps at every fix (the kinematics re-anchors on it) and drifts
  // slowly in between (a drum radius 1 % off). Taken as motion, the steps move the points of
  // the scans before them and the prediction: the fix follows the state's past error (the
  // loop that made the main job's fixes rejected). The steps' sum (anchor_offset) takes them
  // out: only the encoders' motion de-skews.
  const core::Geometry& g = test::referenceGeometry();
  const LidarEstimationConfig& cfg = test::shippedEstimationConfig();
  const sim::Room room(g, test::emptyRoom(), 1);
  const Vector3d b0(-0.3, 0.4, 1.0);
  const Vector3d v(0.03 * std::cos(0.4), 0.03 * std::sin(0.4), 0.0);
  auto pose_at = [&](double t) { return test::drumPose(b0 + v * t, 1.0 * kDeg); };
  // The state's error: a 1 % drift of the motion, plus a step at each whole second
  // alternating between (+3, -2) cm and (-3, +2) cm (a wrong estimate pulled back).
  auto offset_at = [](double t)
  {
    const int n = static_cast<int>(std::floor(t));
    return Vector3d((n % 2 == 0 ? 0.0 : 1.0) * Vector3d(0.03, -0.02, 0.0));
  };
  auto state_at = [&](double t) { return Vector3d(b0 + 1.01 * v * t + offset_at(t)); };
  for (const bool with_offset : {false, true})
  {
    LocalizationSession session(g, cfg.lidar, cfg.wall_localizer);
    session.setUnattended(false, 0.0, false, 0.0);
    double worst = 0.0, t_state = -1.0;
    int fixes = 0;
    for (int k = 0; k < 14; ++k)
    {
      for (; t_state <= k + 1.55; t_state += 0.01)
      {
        session.addGravity(t_state, test::gravityDrum(pose_at(t_state)));
        session.addState(t_state, state_at(t_state),
                         with_offset ? offset_at(t_state) : Vector3d(Vector3d::Zero()));
      }
      for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
      {
        const double ts = k + (id == LidarId::kSouth ? 0.5 : 0.0);
        const LocalizationSession::Event e = session.addScan(
            test::simulateScan(id, ts, pose_at, room, 300 + 2 * k + static_cast<int>(id)), 1.0);
        if (e == LocalizationSession::Event::kFix && k >= 3)
        {
          const Vector3d truth = pose_at(session.lastFixTime()).b_world;
          worst = std::max(worst, std::hypot(session.lastFix().x - truth.x(),
                                             session.lastFix().y - truth.y()));
          ++fixes;
        }
      }
    }
    std::printf("state steps %s: %d fixes, worst %.1f mm\n",
                with_offset ? "taken out" : "taken as motion", fixes, 1e3 * worst);
    if (with_offset)
    {
      EXPECT_GE(fixes, 20);
      EXPECT_LT(worst, 0.005);
    }
    else
    {
      // What the localiser did before it knew the steps: centimetres, or no fix at all.
      EXPECT_TRUE(fixes < 20 || worst > 0.01) << fixes << " fixes, worst " << worst;
    }
  }
}

TEST(LocalizationSession, AWrongPriorDoesNotLoseTheDrumForGood)
{
  // The prediction of a tracked fix comes from the state between fixes. Half a second of
  // states from elsewhere, stamped far ahead: the history then refused every later state, the
  // scans were taken as static and the prediction froze while the drum moved on (no fix ever
  // again). The fixes must come back, right, within a few scans.
  const core::Geometry& g = test::referenceGeometry();
  const LidarEstimationConfig& cfg = test::shippedEstimationConfig();
  const sim::Room room(g, test::emptyRoom(), 1);
  const Vector3d b0(-0.5, 0.2, 1.0);
  const Vector3d v(0.03 * std::cos(0.3), 0.03 * std::sin(0.3), 0.0);
  auto pose_at = [&](double t) { return test::drumPose(b0 + v * t, 1.0 * kDeg); };
  enum class Fault { kStampedAhead };
  for (const Fault fault : {Fault::kStampedAhead})
  {
    LocalizationSession session(g, cfg.lidar, cfg.wall_localizer);
    session.setUnattended(false, 0.0, false, 0.0);
    double t_state = -1.0, worst_late = 0.0;
    int late_fixes = 0;
    for (int k = 0; k < 24; ++k)
    {
      for (; t_state <= k + 1.55; t_state += 0.01)
      {
        session.addGravity(t_state, test::gravityDrum(pose_at(t_state)));
        Vector3d state = pose_at(t_state).b_world;
        double stamp = t_state;
        if (fault == Fault::kStampedAhead && t_state >= 6.0 && t_state < 6.5)
        {
          state = Vector3d(0.0, 0.3, 1.0);
          stamp = t_state + 1000.0;
        }
        session.addState(stamp, state);
      }
      for (LidarId id : {LidarId::kNorth, LidarId::kSouth})
      {
        const double ts = k + (id == LidarId::kSouth ? 0.5 : 0.0);
        const LocalizationSession::Event e = session.addScan(
            test::simulateScan(id, ts, pose_at, room, 700 + 2 * k + static_cast<int>(id)), 1.0);
        if (e == LocalizationSession::Event::kFix && k >= 18)
        {
          const Vector3d truth = pose_at(session.lastFixTime()).b_world;
          worst_late = std::max(worst_late, std::hypot(session.lastFix().x - truth.x(),
                                                       session.lastFix().y - truth.y()));
          ++late_fixes;
        }
      }
    }
    const char* name = "stamped ahead";
    std::printf("%s: %d fixes over the last 6 s, worst %.1f mm, %ld re-localisations, %ld resets\n",
                name, late_fixes, 1e3 * worst_late, session.relocalisations(),
                session.stateHistoryResets());
    EXPECT_GE(late_fixes, 10) << name << ": " << session.message();
    EXPECT_LT(worst_late, 0.005) << name;
  }
}
