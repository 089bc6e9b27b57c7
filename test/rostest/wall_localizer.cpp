// rostest: wall_localizer against winch_sim (5x, simulated time). Scores every fix against
// /sim/truth at the fix's own stamp and prints the figures.
#include <cdpr_printer/ConfirmPose.h>
#include <cdpr_printer/LocalizationCandidates.h>
#include <diagnostic_msgs/DiagnosticArray.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <vector>

#include "wall_localizer_fixture.h"

namespace
{
using cdpr_test::SimFixture;

std::mutex g_mutex;
std::vector<geometry_msgs::PoseWithCovarianceStamped> g_poses;
cdpr_printer::LocalizationCandidates g_candidates;
bool g_have_candidates = false;
std::string g_diagnostic;

void onPose(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_poses.push_back(*m);
}

void onCandidates(const cdpr_printer::LocalizationCandidates::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_candidates = *m;
  g_have_candidates = !m->candidates.empty();
}

void onDiagnostics(const diagnostic_msgs::DiagnosticArray::ConstPtr& m)
{
  for (const auto& s : m->status)
  {
    if (s.name.find("wall_localizer") != std::string::npos)
    {
      std::lock_guard<std::mutex> lock(g_mutex);
      g_diagnostic = std::to_string(s.level) + " " + s.message;
    }
  }
}

std::size_t poseCount()
{
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_poses.size();
}

struct Score
{
  int n = 0;
  double sum_sq = 0.0, max = 0.0, max_yaw = 0.0;
};

/// Errors of the fixes from index `from` against truth at their stamps.
Score score(SimFixture& sim, std::size_t from)
{
  std::vector<geometry_msgs::PoseWithCovarianceStamped> poses;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    poses.assign(g_poses.begin() + std::min(from, g_poses.size()), g_poses.end());
  }
  Score s;
  double sdx = 0.0, sdy = 0.0;
  for (const auto& p : poses)
  {
    cdpr_printer::SimTruth t;
    if (!sim.truthAt(p.header.stamp.toSec(), &t))
    {
      continue;
    }
    const double e = std::hypot(p.pose.pose.position.x - t.b.x, p.pose.pose.position.y - t.b.y);
    const auto& q = p.pose.pose.orientation;
    const double yaw = 2.0 * std::atan2(q.z, q.w);
    const double ey = std::abs(std::remainder(yaw - SimFixture::yawOf(t), 2.0 * M_PI));
    ++s.n;
    sdx += p.pose.pose.position.x - t.b.x;
    sdy += p.pose.pose.position.y - t.b.y;
    s.sum_sq += e * e;
    s.max = std::max(s.max, e);
    s.max_yaw = std::max(s.max_yaw, ey);
  }
  if (s.n > 0)
  {
    std::printf("  mean error of %d fixes: x %.2f mm, y %.2f mm\n", s.n, sdx / s.n * 1e3,
                sdy / s.n * 1e3);
  }
  return s;
}

TEST(WallLocalizerGraph, StartUpConfirmationMovingAndBlackout)
{
  ::ros::NodeHandle nh;
  SimFixture sim(nh);
  ::ros::Subscriber pose_sub = nh.subscribe("/cdpr/lidar_pose", 100, onPose);
  ::ros::Subscriber cand_sub = nh.subscribe("/cdpr/lidar_candidates", 10, onCandidates);
  ::ros::Subscriber diag_sub = nh.subscribe("/diagnostics", 100, onDiagnostics);

  // Start-up: a ranked list after 3 scans per lidar, and no pose before confirmation.
  ASSERT_TRUE(cdpr_test::waitWall(
      [] {
        std::lock_guard<std::mutex> lock(g_mutex);
        return g_have_candidates;
      },
      30.0));
  ASSERT_TRUE(sim.haveTruth());
  ASSERT_TRUE(cdpr_test::waitSim(2.0));
  EXPECT_EQ(poseCount(), 0u);
  const cdpr_printer::SimTruth t0 = sim.latest();
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    EXPECT_FALSE(g_candidates.confirmed);
    EXPECT_EQ(g_candidates.chosen, -1);
    const auto& best = g_candidates.candidates.front();
    EXPECT_LT(std::hypot(best.x - t0.b.x, best.y - t0.b.y), 0.004);
    EXPECT_EQ(best.wall_c, "NORTH");
  }
  cdpr_printer::ConfirmPose far;
  far.request.x = t0.b.x + 0.35;
  far.request.y = t0.b.y;
  far.request.has_x = far.request.has_y = true;
  ASSERT_TRUE(::ros::service::call("/wall_localizer/confirm", far));
  EXPECT_FALSE(far.response.success);
  EXPECT_NE(far.response.message.find("refused"), std::string::npos) << far.response.message;
  ASSERT_TRUE(cdpr_test::waitSim(1.0));
  EXPECT_EQ(poseCount(), 0u);
  // The operator's laser distance meter: truth + 2 mm.
  cdpr_printer::ConfirmPose near;
  near.request.x = t0.b.x + 0.002;
  near.request.has_x = true;
  ASSERT_TRUE(::ros::service::call("/wall_localizer/confirm", near));
  ASSERT_TRUE(near.response.success) << near.response.message;
  std::printf("confirmed candidate: error %.2f mm (x %.2f, y %.2f)\n",
              std::hypot(near.response.x - t0.b.x, near.response.y - t0.b.y) * 1e3,
              (near.response.x - t0.b.x) * 1e3, (near.response.y - t0.b.y) * 1e3);
  EXPECT_LT(std::hypot(near.response.x - t0.b.x, near.response.y - t0.b.y), 0.004);

  // Static fixes.
  ASSERT_TRUE(cdpr_test::waitSim(6.0));
  const Score still = score(sim, 0);
  std::printf("static: %d fixes, (x, y) RMS %.2f mm, max %.2f mm, yaw max %.3f deg\n", still.n,
              std::sqrt(still.sum_sq / still.n) * 1e3, still.max * 1e3, still.max_yaw * 180 / M_PI);
  // The goal is 2 mm; 3 scans at the datasheet noise give ~1.5 mm sigma in y here, plus ~1 mm
  // from the simulated accelerometer's bias (tilt): checked at 3 mm, reported.
  EXPECT_LT(std::sqrt(still.sum_sq / still.n), 0.003);
  EXPECT_LT(still.max_yaw, 0.2 * M_PI / 180.0);
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    EXPECT_TRUE(g_candidates.confirmed);
  }

  // A second node published wrong states meanwhile: ignored (the fixes stayed right, above),
  // and reported.
  EXPECT_TRUE(cdpr_test::waitWall(
      [] {
        std::lock_guard<std::mutex> lock(g_mutex);
        return g_diagnostic.find("second publisher") != std::string::npos;
      },
      10.0))
      << g_diagnostic;

  // Moving at 3 cm/s, 0.45 m away.
  std_srvs::Trigger enable;
  ASSERT_TRUE(::ros::service::call("/winch/enable", enable) && enable.response.success)
      << enable.response.message;
  const std::size_t before_move = poseCount();
  const Eigen::Vector3d target(t0.b.x + 0.36, t0.b.y - 0.27, t0.b.z);
  sim.steer(&target, 0.03);
  ASSERT_TRUE(cdpr_test::waitSim(16.0, 40.0));
  const cdpr_printer::SimTruth t1 = sim.latest();
  EXPECT_LT(std::hypot(t1.b.x - target.x(), t1.b.y - target.y()), 0.05) << "B did not move";
  const Score moving = score(sim, before_move);
  ASSERT_GE(moving.n, 20);
  std::printf("moving at 3 cm/s: %d fixes, (x, y) RMS %.2f mm, max %.2f mm, yaw max %.3f deg\n",
              moving.n, std::sqrt(moving.sum_sq / moving.n) * 1e3, moving.max * 1e3,
              moving.max_yaw * 180 / M_PI);
  EXPECT_LT(std::sqrt(moving.sum_sq / moving.n), 0.005);
  EXPECT_LT(moving.max, 0.02);
  EXPECT_LT(moving.max_yaw, 0.2 * M_PI / 180.0);
  sim.steer(nullptr, 0.0);

  // NORTH lidar blackout: no fixes (no NORTH wall), reported in the diagnostics.
  ASSERT_TRUE(cdpr_test::injectFault("lidar_blackout", "north", false));
  // The revolution under way when it starts is partly lit; the next one is dark.
  ASSERT_TRUE(cdpr_test::waitSim(2.2));
  const std::size_t dark_start = poseCount();
  ASSERT_TRUE(cdpr_test::waitSim(4.0));
  EXPECT_EQ(poseCount(), dark_start) << "fixes during the blackout";
  EXPECT_TRUE(cdpr_test::waitWall(
      [] {
        std::lock_guard<std::mutex> lock(g_mutex);
        return g_diagnostic.find("no fix") != std::string::npos;
      },
      10.0))
      << g_diagnostic;
  ASSERT_TRUE(cdpr_test::injectFault("lidar_blackout", "north", true));
  ASSERT_TRUE(cdpr_test::waitSim(4.0));
  EXPECT_GT(poseCount(), dark_start) << "no fix after the blackout";
  const Score after = score(sim, dark_start);
  EXPECT_LT(after.max, 0.01);
}
}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ::ros::init(argc, argv, "wall_localizer_test");
  ::ros::AsyncSpinner spinner(2);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  return result;
}
