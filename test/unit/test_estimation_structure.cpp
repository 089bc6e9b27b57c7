// The structure model: vertical scans placed in the world with the state at their time,
// cropped, voxel-filtered, one PCD file per layer.
#include "cdpr_printer/estimation/height_estimator.h"
#include "cdpr_printer/estimation/height_session.h"
#include "cdpr_printer/estimation/structure_model.h"
#include "cdpr_printer/sim/deposition.h"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>

#include <fstream>
#include <iterator>

#include "test_estimation_scan_sim.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

using namespace cdpr_printer;
using namespace cdpr_printer::estimation;
using Eigen::Vector3d;

TEST(StructureModel, ScansOfAHeapBuildItsCloudPerLayer)
{
  const core::Geometry& g = test::referenceGeometry();
  const LidarEstimationConfig& config = test::shippedEstimationConfig();
  sim::Room room(g, test::emptyRoom(), 1);
  sim::HeightMap map(-1.0, -1.0, 1.0, 1.0, 0.01, 22.0);
  for (double y = -0.595; y < 0.6; y += 0.01)
  {
    map.addVolume(0.505, y, 0.08 * 1e-4);  // a ridge 8 cm high, 1 cm wide, along y at x = 0.5
  }
  room.attachHeightMap(&map);
  HeightEstimator height(g, config.lidar, config.height_estimator);
  StructureModel model(g, config.structure);
  // B moves along y at 3 cm/s over the ridge's line, the lidar (x + 0.22) scanning across it.
  auto pose_at = [](double t) { return test::drumPose(Vector3d(0.28, -0.5 + 0.03 * t, 1.0), 0.0); };
  const MotionAtTime motion = [&](double t, DrumMotionSample* s)
  {
    s->b_world = pose_at(t).b_world;
    s->yaw_rad = 0.0;
    return true;
  };
  std::vector<SpacePoint> points;
  std::vector<Eigen::Vector3d> world;
  int added = 0;
  for (double t = 0.0; t < 30.0; t += 1.0)
  {
    if (!model.due(t))
    {
      continue;
    }
    const LaserScan scan = test::simulateScan(LidarId::kVertical, t, pose_at, room, 1, false);
    DropCounts drops;
    std::string why;
    ASSERT_TRUE(height.levelledPoints(scan, test::gravityDrum(pose_at(t)), &points, &drops, &why));
    ASSERT_EQ(placeInWorld(points, motion, 0.0, t, &world), static_cast<int>(points.size()));
    model.addScan(world, t);
    ++added;
  }
  EXPECT_EQ(added, 15);  // one scan every 2 s
  EXPECT_EQ(model.scansInLayer(), 15);
  // The ridge's top is in the cloud at its height and place; nothing outside the crop box.
  int on_ridge = 0;
  for (const pcl::PointXYZ& p : model.cloud().points)
  {
    EXPECT_GE(p.z, config.structure.z_range_m[0] - 1e-6);
    EXPECT_LE(p.z, config.structure.z_range_m[1] + 1e-6);
    if (std::abs(p.x - 0.505) < 0.01 && std::abs(p.z - 0.08) < 0.006)
    {
      ++on_ridge;
    }
  }
  EXPECT_GE(on_ridge, 10);
  // End of layer: layer_001.pcd holds the height map (the ridge's top at its place, cells of
  // 2 cm, nothing below the floor), scans_001.pcd this layer's cloud; the next layer starts
  // empty.
  const std::size_t size = model.cloud().size();
  const std::string dir = ::testing::TempDir();
  std::string path, error;
  ASSERT_TRUE(model.endLayer(dir, &path, &error)) << error;
  EXPECT_NE(path.find("layer_001.pcd"), std::string::npos);
  pcl::PointCloud<pcl::PointXYZ> read;
  ASSERT_EQ(pcl::io::loadPCDFile(dir + "/scans_001.pcd", read), 0);
  EXPECT_EQ(read.size(), size);
  pcl::PointCloud<pcl::PointXYZ> height_map;
  ASSERT_EQ(pcl::io::loadPCDFile(path, height_map), 0);
  ASSERT_GT(height_map.size(), 0u);
  EXPECT_EQ(static_cast<int>(height_map.size()), model.heightMap().cellsSeen());
  // The 1 cm ridge shares its 2 cm cells with the floor beside it: their mean is between.
  int ridge_cells = 0, floor_cells = 0;
  const double x0 = g.workspace.min_m.x() - config.structure.xy_margin_m;
  for (const pcl::PointXYZ& p : height_map.points)
  {
    EXPECT_GE(p.z, 0.0f);
    const double i = (p.x - x0) / config.structure.height_map_cell_m - 0.5;
    EXPECT_NEAR(i, std::round(i), 1e-3) << "not a cell's centre: x = " << p.x;
    if (std::abs(p.x - 0.51) < 0.002 && std::abs(p.y) < 0.4)
    {
      EXPECT_GT(p.z, 0.02f) << p.y;
      EXPECT_LT(p.z, 0.085f) << p.y;
      ++ridge_cells;
    }
    if (std::abs(p.x - 0.51) > 0.1 && std::abs(p.y) < 0.4)
    {
      EXPECT_LT(p.z, 0.01f) << p.x << ", " << p.y;
      ++floor_cells;
    }
  }
  EXPECT_GE(ridge_cells, 10);
  EXPECT_GE(floor_cells, 10);
  EXPECT_EQ(model.layer(), 2);
  EXPECT_EQ(model.cloud().size(), 0u);
  EXPECT_TRUE(model.endLayer(dir, &path, &error)) << error;  // an empty layer is a file too
  EXPECT_NE(path.find("layer_002.pcd"), std::string::npos);
  ASSERT_EQ(pcl::io::loadPCDFile(path, read), 0);
  EXPECT_EQ(read.size(), height_map.size());  // the structure stays measured
  for (const char* name : {"layer_001", "layer_002", "scans_001", "scans_002"})
  {
    std::remove((dir + "/" + name + ".pcd").c_str());
  }
  // An unwritable directory: said, and the layer is kept.
  model.addScan({Vector3d(0.0, 0.0, 0.1)}, 100.0);
  EXPECT_FALSE(model.endLayer("/nonexistent/dir", &path, &error));
  EXPECT_NE(error.find("/nonexistent/dir/layer_003.pcd"), std::string::npos) << error;
  EXPECT_EQ(model.layer(), 3);
  EXPECT_EQ(model.cloud().size(), 1u);
}

TEST(StructureModel, VoxelFilterBoundsTheCloud)
{
  const core::Geometry& g = test::referenceGeometry();
  StructureConfig c = test::shippedEstimationConfig().structure;
  c.voxel_size_m = 0.02;
  StructureModel model(g, c);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 2000; ++i)
  {
    points.emplace_back(0.001 * (i % 100), 0.001 * (i / 100), 0.05);
  }
  points.emplace_back(10.0, 0.0, 0.05);  // outside the printing area
  points.emplace_back(0.0, 0.0, NAN);
  for (int k = 0; k < 20; ++k)
  {
    EXPECT_EQ(model.addScan(points, 2.0 * k), 2000);
  }
  std::string path, error;
  // A 0.1 m x 0.02 m patch in 2 cm voxels: a handful of voxels, not 40000 points.
  EXPECT_LT(model.cloud().size(), 2000u);
  ASSERT_TRUE(model.endLayer(::testing::TempDir(), &path, &error)) << error;
  pcl::PointCloud<pcl::PointXYZ> read;
  const std::string scans = ::testing::TempDir() + "/scans_001.pcd";
  ASSERT_EQ(pcl::io::loadPCDFile(scans, read), 0);
  EXPECT_LE(read.size(), 20u);
  std::remove(path.c_str());
  std::remove(scans.c_str());
}

TEST(StructureModel, TheLaidTrackWidensWithItsLayers)
{
  // B passes along y = 0 from x = -0.5 to 0.5: one layer's ridge reaches 18 mm + 20 mm of
  // margin each side; four passes (each after the revisit time) twice as far.
  const core::Geometry& g = test::referenceGeometry();
  StructureConfig config = test::shippedEstimationConfig().structure;
  StructureModel model(g, config);
  EXPECT_FALSE(model.nearLaidTrack(0.0, 0.0));
  auto pass = [&](double t0_s) {
    for (int k = 0; k <= 1000; ++k)
    {
      model.addDrumPosition(t0_s + 0.033 * k, -0.5 + 0.001 * k, 0.0);
    }
  };
  pass(0.0);
  EXPECT_EQ(model.maxPasses(), 1);
  const double reach1 = config.ridge_half_width_m + config.track_margin_m;
  EXPECT_TRUE(model.nearLaidTrack(0.0, 0.0));
  EXPECT_TRUE(model.nearLaidTrack(0.2, reach1 - 0.012));
  EXPECT_FALSE(model.nearLaidTrack(0.2, reach1 + 0.012));
  EXPECT_FALSE(model.nearLaidTrack(0.7, 0.0));
  pass(10.0);  // back within the revisit time: the same layer
  EXPECT_EQ(model.maxPasses(), 1);
  for (int layer = 1; layer < 4; ++layer)
  {
    pass(100.0 * layer);
  }
  EXPECT_EQ(model.maxPasses(), 4);
  const double reach4 = 2.0 * config.ridge_half_width_m + config.track_margin_m;
  EXPECT_TRUE(model.nearLaidTrack(0.2, reach4 - 0.012));
  EXPECT_FALSE(model.nearLaidTrack(0.2, reach4 + 0.012));
  // Ending a layer keeps the footprint (the ridge stays on the floor).
  std::string path, error;
  ASSERT_TRUE(model.endLayer(::testing::TempDir(), &path, &error)) << error;
  EXPECT_TRUE(model.nearLaidTrack(0.2, reach4 - 0.012));
  // Stamps of the ROS graph are wall-clock epoch seconds: 20 s over a cell is one pass there.
  StructureModel epoch(g, config);
  epoch.addDrumPosition(1.8e9 + 50.0, 0.0, 0.0);
  epoch.addDrumPosition(1.8e9 + 70.0, 0.0, 0.0);
  EXPECT_EQ(epoch.maxPasses(), 1);
  epoch.addDrumPosition(1.8e9 + 200.0, 0.0, 0.0);
  EXPECT_EQ(epoch.maxPasses(), 2);
  model.addDrumPosition(std::numeric_limits<double>::quiet_NaN(), 0.0, 0.0);
  model.addDrumPosition(1000.0, 50.0, 0.0);  // outside the area: ignored
  EXPECT_EQ(model.maxPasses(), 4);
}

TEST(HeightSession, LayersEndWhenTheControllerFinishesThem)
{
  HeightSession session(test::referenceGeometry(), test::shippedEstimationConfig());
  EXPECT_EQ(session.layersToEnd(0, false), 0);  // before the first layer
  EXPECT_EQ(session.layersToEnd(1, false), 0);
  EXPECT_EQ(session.layersToEnd(2, false), 1);
  EXPECT_EQ(session.layersToEnd(3, false), 2);  // a status missed: both end
  session.model().nextLayer();
  EXPECT_EQ(session.model().layer(), 2);
  EXPECT_EQ(session.layersToEnd(2, false), 0);
  EXPECT_EQ(session.layersToEnd(2, true), 1);  // the last layer, the print finished
  session.model().nextLayer();
  EXPECT_EQ(session.layersToEnd(2, true), 0);
}

TEST(StructureHeightMap, EachCellFollowsItsLatestReturnsAndTheFloorIsZero)
{
  StructureHeightMap map(Eigen::Vector2d(-1.0, 1.0), Eigen::Vector2d(0.0, 0.5), 0.02, 4);
  EXPECT_EQ(map.nx(), 100);
  EXPECT_EQ(map.ny(), 25);
  double z = 0.0;
  EXPECT_FALSE(map.heightAt(0.1, 0.1, &z));
  // Layer 1: 1 cm of powder in the cell at (0.11, 0.11); the floor's noise beside it.
  for (int k = 0; k < 10; ++k)
  {
    map.add(Eigen::Vector3d(0.111, 0.111, 0.010 + (k % 2 ? 0.002 : -0.002)));
    map.add(Eigen::Vector3d(0.151, 0.111, k % 2 ? 0.003 : -0.005));
  }
  ASSERT_TRUE(map.heightAt(0.105, 0.115, &z));
  EXPECT_NEAR(z, 0.010, 1e-3);
  ASSERT_TRUE(map.heightAt(0.15, 0.11, &z));
  EXPECT_EQ(z, 0.0);  // mean -1 mm: the floor
  // Later layers raise the cell to 3 cm: the mean of its last 4 returns follows.
  for (int k = 0; k < 8; ++k)
  {
    map.add(Eigen::Vector3d(0.111, 0.111, 0.030));
  }
  ASSERT_TRUE(map.heightAt(0.11, 0.11, &z));
  EXPECT_NEAR(z, 0.030, 0.002);
  // Outside the area, NaN: ignored.
  map.add(Eigen::Vector3d(5.0, 0.1, 0.2));
  map.add(Eigen::Vector3d(0.5, 0.1, NAN));
  EXPECT_EQ(map.cellsSeen(), 2);
  const std::vector<Eigen::Vector3f> points = map.points();
  ASSERT_EQ(points.size(), 2u);
  EXPECT_NEAR(points[0].x(), 0.11f, 1e-6);
  EXPECT_NEAR(points[0].y(), 0.11f, 1e-6);
  EXPECT_THROW(StructureHeightMap(Eigen::Vector2d(0, 1), Eigen::Vector2d(0, 1), 0.0, 4),
               std::invalid_argument);
}

TEST(StructureHeightMap, WritesAPcdOfFloatXyz)
{
  const std::string path = ::testing::TempDir() + "/height_map_test.pcd";
  std::string error;
  ASSERT_TRUE(writePcd(path, {Eigen::Vector3f(0.01f, 0.03f, 0.0f), Eigen::Vector3f(0.03f, 0.03f, 0.02f)},
                       &error))
      << error;
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("VERSION 0.7"), std::string::npos) << text;
  EXPECT_NE(text.find("FIELDS x y z\n"), std::string::npos) << text;
  EXPECT_NE(text.find("SIZE 4 4 4\n"), std::string::npos) << text;
  EXPECT_NE(text.find("TYPE F F F\n"), std::string::npos) << text;
  EXPECT_NE(text.find("POINTS 2\n"), std::string::npos) << text;
  std::remove(path.c_str());
  EXPECT_FALSE(writePcd("/nonexistent/dir/x.pcd", {}, &error));
  EXPECT_NE(error.find("/nonexistent/dir/x.pcd"), std::string::npos) << error;
}
