// rostest: height_estimator against winch_sim (5x, simulated time): z of B scored against
// /sim/truth at each estimate's stamp; a heap laid by the valve, then seen in the cone
// (fictive height) and in the structure cloud; end of layer -> PCD; blackout reported.
#include <cdpr_printer/HeightEstimate.h>
#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/Float64.h>

#include <cstdio>
#include <vector>

#include "wall_localizer_fixture.h"

namespace
{
using cdpr_test::SimFixture;

std::mutex g_mutex;
std::vector<cdpr_printer::HeightEstimate> g_heights, g_fictive;
sensor_msgs::PointCloud2 g_cloud;

template <class M>
std::size_t count(const std::vector<M>& v)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  return v.size();
}

void onHeight(const cdpr_printer::HeightEstimate::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_heights.push_back(*m);
}

void onFictive(const cdpr_printer::HeightEstimate::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_fictive.push_back(*m);
}

void onCloud(const sensor_msgs::PointCloud2::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_cloud = *m;
}

struct Score
{
  int n = 0, invalid = 0;
  double sum_sq = 0.0, max = 0.0;
};

Score scoreHeights(SimFixture& sim, std::size_t from)
{
  std::vector<cdpr_printer::HeightEstimate> h;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    h.assign(g_heights.begin() + std::min(from, g_heights.size()), g_heights.end());
  }
  Score s;
  for (const auto& e : h)
  {
    cdpr_printer::SimTruth t;
    if (!e.valid)
    {
      ++s.invalid;
      continue;
    }
    if (!sim.truthAt(e.header.stamp.toSec(), &t))
    {
      continue;
    }
    const double err = e.height_m - t.b.z;
    ++s.n;
    s.sum_sq += err * err;
    s.max = std::max(s.max, std::abs(err));
  }
  return s;
}

TEST(HeightEstimatorGraph, HeightFictiveHeightStructureAndBlackout)
{
  ::ros::NodeHandle nh;
  SimFixture sim(nh);
  ::ros::Subscriber h_sub = nh.subscribe("/cdpr/lidar_height", 100, onHeight);
  ::ros::Subscriber f_sub = nh.subscribe("/cdpr/fictive_height", 100, onFictive);
  ::ros::Subscriber c_sub = nh.subscribe("/cdpr/structure", 5, onCloud);
  ::ros::Publisher valve_pub = nh.advertise<std_msgs::Float64>("/drum/valve/command", 1, true);

  // z of B at rest.
  ASSERT_TRUE(cdpr_test::waitWall([] { return count(g_heights) >= 6; }, 30.0));
  ASSERT_TRUE(sim.haveTruth());
  const Score still = scoreHeights(sim, 0);
  ASSERT_GE(still.n, 5);
  EXPECT_EQ(still.invalid, 0);
  std::printf("B height at rest: %d estimates, RMS %.2f mm, max %.2f mm\n", still.n,
              std::sqrt(still.sum_sq / still.n) * 1e3, still.max * 1e3);
  EXPECT_LT(still.max, 0.005);
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    ASSERT_FALSE(g_fictive.empty());
    EXPECT_NEAR(g_fictive.back().height_m, 0.0, 0.005);  // nothing printed yet
  }

  // Lay a heap under the valve for 40 s, then move B 0.3 m west so that the vertical lidar
  // (0.22 m east of B, scanning the drum's x-z plane) looks down on it.
  const cdpr_printer::SimTruth t0 = sim.latest();
  std_msgs::Float64 open;
  open.data = 1.0;
  valve_pub.publish(open);
  ASSERT_TRUE(cdpr_test::waitSim(40.0, 40.0));
  std_msgs::Float64 closed;
  closed.data = 0.0;
  valve_pub.publish(closed);
  std_srvs::Trigger enable;
  ASSERT_TRUE(::ros::service::call("/winch/enable", enable) && enable.response.success)
      << enable.response.message;
  const std::size_t before_move = count(g_heights);
  const Eigen::Vector3d target(t0.b.x - 0.30, t0.b.y, t0.b.z);
  sim.steer(&target, 0.03);
  ASSERT_TRUE(cdpr_test::waitSim(14.0, 40.0));
  const cdpr_printer::SimTruth t1 = sim.latest();
  EXPECT_LT(std::hypot(t1.b.x - target.x(), t1.b.y - target.y()), 0.03) << "B did not move";
  const Score moving = scoreHeights(sim, before_move);
  std::printf("B height while moving over the heap: %d estimates, RMS %.2f mm, max %.2f mm\n",
              moving.n, std::sqrt(moving.sum_sq / std::max(1, moving.n)) * 1e3, moving.max * 1e3);
  EXPECT_LT(moving.max, 0.005);
  ASSERT_TRUE(cdpr_test::waitSim(3.0));
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    const auto& f = g_fictive.back();
    std::printf("fictive height over the heap: %.1f mm (%u points), laid %.3f kg\n",
                f.height_m * 1e3, f.points_used, t1.deposited_mass_kg);
    EXPECT_TRUE(f.valid);
    EXPECT_GT(f.height_m, 0.01);
    EXPECT_LT(f.height_m, 0.08);
    // The cloud holds the heap's top, near where the valve was.
    int on_heap = 0;
    sensor_msgs::PointCloud2ConstIterator<float> x(g_cloud, "x"), y(g_cloud, "y"), z(g_cloud, "z");
    for (; x != x.end(); ++x, ++y, ++z)
    {
      on_heap += (std::hypot(*x - t0.b.x, *y - t0.b.y) < 0.1 && *z > 0.01) ? 1 : 0;
    }
    EXPECT_GT(on_heap, 3) << g_cloud.width << " points";
  }

  // End of the layer: a PCD file with the cloud.
  std_srvs::Trigger end;
  ASSERT_TRUE(::ros::service::call("/height_estimator/end_layer", end));
  ASSERT_TRUE(end.response.success) << end.response.message;
  const std::string path = end.response.message.substr(end.response.message.find('/'),
                                                       end.response.message.find(" (") -
                                                           end.response.message.find('/'));
  pcl::PointCloud<pcl::PointXYZ> read;
  ASSERT_EQ(pcl::io::loadPCDFile(path, read), 0) << path;
  EXPECT_GT(read.size(), 100u);

  // Vertical lidar blackout: every estimate invalid, with the reason.
  ASSERT_TRUE(cdpr_test::injectFault("lidar_blackout", "vertical", false));
  ASSERT_TRUE(cdpr_test::waitSim(2.2));
  const std::size_t dark = count(g_heights);
  ASSERT_TRUE(cdpr_test::waitSim(3.0));
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    ASSERT_GT(g_heights.size(), dark);
    for (std::size_t k = dark; k < g_heights.size(); ++k)
    {
      EXPECT_FALSE(g_heights[k].valid);
      EXPECT_NE(g_heights[k].text.find("floor not found"), std::string::npos) << g_heights[k].text;
    }
  }
  ASSERT_TRUE(cdpr_test::injectFault("lidar_blackout", "vertical", true));
}
}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ::ros::init(argc, argv, "height_estimator_test");
  ::ros::AsyncSpinner spinner(2);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  return result;
}
