// rostest: part of a layer within the tracking goal. Over 60 s of printing the simulator's
// true B stays within 2 cm of the curve (distance by its own arc-length tracker, the way the
// controller finds its closest point, so that the self-intersection is crossed on its
// branch), it advances along the curve at the set speed, and the controller's arc length
// agrees with the truth's (no branch jump at the crossing).
#include "controller_fixture.h"

#include "cdpr_printer/control/closest_point_tracker.h"
#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/core/config.h"

using cdpr_printer::ControllerStatus;
using cdpr_printer::test::ControllerWatch;
namespace control = cdpr_printer::control;

TEST(ControllerTracking, TrueBStaysWithinTwoCentimetresOfTheCurve)
{
  ::ros::NodeHandle pnh("~");
  std::string path;
  double printing_s = 0.0;
  ASSERT_TRUE(pnh.getParam("trajectory", path));
  ASSERT_TRUE(pnh.getParam("printing_s", printing_s));
  const cdpr_printer::core::Geometry geometry =
      cdpr_printer::core::loadGeometryFile(cdpr_printer::core::configPath("geometry/reference.yaml"));
  control::TrajectoryChecks checks;
  checks.min_self_intersections = 1;
  const control::TrajectoryConfig config = control::loadTrajectoryFile(path, geometry, checks);
  const control::Trajectory curve(config.points);
  ASSERT_GE(curve.selfIntersections(), 1);

  // The crossing: the curve's nearest return to (0, 0.7) in its first half.
  double crossing_s = 0.0, nearest = 1e9;
  for (double s = 0.0; s < 0.5 * curve.length_m(); s += 1e-3)
  {
    const double d = (curve.point(s) - Eigen::Vector2d(0.0, 0.7)).norm();
    if (d < nearest)
    {
      nearest = d;
      crossing_s = s;
    }
  }
  ASSERT_LT(nearest, 0.01);

  ControllerWatch w;
  ASSERT_TRUE(w.waitForPrinting(printing_s, 150.0));
  // Past the crossing by 30 cm (later if a loaded machine made the controller stop a while).
  ASSERT_TRUE(w.waitUntil(
      [&w, crossing_s]
      {
        const auto s = w.lastStatus();
        return s && s->arc_length_m > crossing_s + 0.3;
      },
      150.0))
      << "at " << w.lastStatus()->arc_length_m << " m, " << w.lastStatus()->state;
  const auto statuses = w.statuses();
  std::size_t first = 0;
  while (first < statuses.size() && statuses[first].msg->phase != ControllerStatus::PHASE_PRINTING)
  {
    ++first;
  }
  ASSERT_LT(first, statuses.size());
  const double start_s = statuses[first].msg->header.stamp.toSec();
  const auto last_status = statuses.back().msg;
  const double end_s = last_status->header.stamp.toSec();
  int stale_stops = 0;
  for (std::size_t i = first; i < statuses.size(); ++i)
  {
    const auto& m = *statuses[i].msg;
    if (m.phase != ControllerStatus::PHASE_PRINTING)
    {
      // Only a loaded machine's late states may interrupt the print.
      EXPECT_EQ(m.stop_reason, "stale state") << m.state << ": " << m.stop_text;
      stale_stops += i > first && statuses[i - 1].msg->phase == ControllerStatus::PHASE_PRINTING ? 1 : 0;
    }
  }

  // The truth, tracked along the curve from its start point with the controller's window;
  // the speed along the curve while the controller asks for the full speed.
  control::ClosestPointTracker tracker(curve, 0.15);
  tracker.reset(0.0);
  int n = 0;
  double sum = 0.0, sum_abs = 0.0, max_abs = 0.0, max_at_s = 0.0;
  double full_speed_m = 0.0, full_speed_s = 0.0, last_t = -1.0, last_s = 0.0;
  std::size_t k = first;
  for (const auto& t : w.truth())
  {
    const double stamp = t.msg->header.stamp.toSec();
    if (stamp < start_s || stamp > end_s)
    {
      continue;
    }
    while (k + 1 < statuses.size() && statuses[k + 1].msg->header.stamp.toSec() <= stamp)
    {
      ++k;
    }
    const double s = tracker.update(Eigen::Vector2d(t.msg->b.x, t.msg->b.y));
    const auto& status = *statuses[k].msg;
    if (last_t >= 0.0 && status.phase == ControllerStatus::PHASE_PRINTING &&
        status.speed_m_s >= 0.999 * config.speed_m_s)
    {
      full_speed_m += s - last_s;
      full_speed_s += stamp - last_t;
    }
    last_t = stamp;
    last_s = s;
    const double d = tracker.lateralError_m();
    ++n;
    sum += d;
    sum_abs += std::fabs(d);
    if (std::fabs(d) > max_abs)
    {
      max_abs = std::fabs(d);
      max_at_s = s;
    }
  }
  ASSERT_GT(n, 1000);
  ASSERT_GT(full_speed_s, 10.0);
  const double progress_m = tracker.unwrappedS_m();
  const double speed = full_speed_m / full_speed_s;
  ROS_INFO("%.1f s from the first printing status (%d stale-state stops), %d truth samples: "
           "distance to the curve mean %.2f mm, mean |d| %.2f mm, max %.2f mm at s = %.3f m; "
           "%.3f m along the curve (controller: %.3f m, crossing at %.3f m); speed %.4f cm/s "
           "over %.1f s at full speed",
           end_s - start_s, stale_stops, n, 1e3 * sum / n, 1e3 * sum_abs / n, 1e3 * max_abs,
           max_at_s, progress_m, last_status->arc_length_m, crossing_s, 100.0 * speed, full_speed_s);
  EXPECT_LE(max_abs, 0.02);
  EXPECT_NEAR(speed, config.speed_m_s, 0.02 * config.speed_m_s);
  // Past the crossing on the truth's branch: the controller's arc length agrees.
  EXPECT_GT(progress_m, crossing_s + 0.2);
  EXPECT_NEAR(last_status->arc_length_m, progress_m, 0.05);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "controller_tracking_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
