// Powder deposition: volume conservation, angle of repose, heap under a point source,
// flow from the valve, point-cloud export.
#include "cdpr_printer/sim/deposition.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

using namespace cdpr_printer::sim;

namespace
{
DepositionConfig config()
{
  DepositionConfig c;
  c.margin_m = 0.2;
  return c;
}
}  // namespace

TEST(Deposition, MassConservedAlongAMovingValve)
{
  Deposition dep(config(), Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.5, 0.5));
  double out = 0.0;
  // 3 cm/s along x for 20 s with the valve fully open, then back at half opening.
  for (int k = 0; k < 4000; ++k)
  {
    const double t = k * 0.01;
    const double x = k < 2000 ? -0.3 + 0.03 * t : 0.3 - 0.03 * (t - 20.0);
    out += dep.step(0.01, Eigen::Vector3d(x, 0.1 * std::sin(t), 0.3), k < 2000 ? 1.0 : 0.5);
  }
  dep.settle();
  const double expected = 0.0056 * (20.0 + 0.5 * 20.0);
  EXPECT_NEAR(out, expected, 1e-12);
  EXPECT_NEAR(dep.map().depositedVolume() * 1500.0, expected, 1e-12);
  // Moves between cells subtract and add the same amount: only rounding is lost.
  EXPECT_NEAR(dep.totalMass() / expected, 1.0, 1e-9);
  EXPECT_DOUBLE_EQ(dep.lostMass(), 0.0);
  // Relaxed: no neighbour pair steeper than tan 22 deg (+ tolerance 1e-7 m over 1 cm).
  EXPECT_LE(dep.map().maxSlope(), std::tan(22.0 * M_PI / 180.0) + 1e-5 + 1e-9);
}

TEST(Deposition, PointSourceHeapHasTheAngleOfRepose)
{
  HeightMap map(-0.5, -0.5, 0.5, 0.5, 0.01, 22.0);
  const double volume = 2e-3;  // 3 kg of beads
  // Poured gradually at one point, relaxing as it comes.
  for (int k = 0; k < 400; ++k)
  {
    ASSERT_TRUE(map.addVolume(0.005, 0.005, volume / 400));
    map.relax(1000000);
  }
  map.relax(static_cast<std::size_t>(-1));
  ASSERT_TRUE(map.relaxed());
  const double tan_r = std::tan(22.0 * M_PI / 180.0);
  EXPECT_NEAR(map.totalVolume() / volume, 1.0, 1e-9);
  EXPECT_LE(map.maxSlope(), tan_r + 1e-5 + 1e-9);
  // With 8 neighbours the heap is an octagonal pyramid of slope tan(22): apothem
  // a = h / tan, area 8 a^2 tan(22.5 deg), V = area h / 3 -> h = (3 V tan^2 / (8 tan 22.5))^(1/3).
  const double h_expected =
      std::cbrt(3.0 * volume * tan_r * tan_r / (8.0 * std::tan(22.5 * M_PI / 180.0)));
  const double h = map.heightAt(0.005, 0.005);
  // Cells of 1 cm on a ~30 cm heap and a pile that settles just below critical: 8 %.
  EXPECT_NEAR(h / h_expected, 1.0, 0.08);
  EXPECT_GE(map.maxHeight(), h);  // an upper bound (used to bound the ray marching)
  // The slope along x, measured over the flank, is the repose slope (within 10 %).
  const double r_half = 0.5 * h / tan_r;
  const double drop = h - map.heightAt(0.005 + r_half, 0.005);
  EXPECT_NEAR(drop / r_half, tan_r, 0.1 * tan_r);
  // Nearly symmetric: the cells relax in queue order, so the flanks differ by a few mm (the
  // heap is a critical pile, not an exact pyramid): 15 % of the flank height.
  const double east = map.heightAt(0.005 + r_half, 0.005);
  EXPECT_NEAR(map.heightAt(0.005, 0.005 - r_half), east, 0.15 * east);
  EXPECT_NEAR(map.heightAt(0.005 - r_half, 0.005), east, 0.15 * east);
}

TEST(Deposition, FlowOpeningAvailabilityAndOutside)
{
  Deposition dep(config(), Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.5, 0.5));
  EXPECT_NEAR(dep.step(0.01, Eigen::Vector3d(0, 0, 0.5), 0.5), 0.0056 * 0.5 * 0.01, 1e-15);
  EXPECT_DOUBLE_EQ(dep.step(0.01, Eigen::Vector3d(0, 0, 0.5), 1.0, 1e-6), 1e-6);
  EXPECT_DOUBLE_EQ(dep.step(0.01, Eigen::Vector3d(0, 0, 0.5), NAN), 0.0);
  EXPECT_DOUBLE_EQ(dep.step(0.01, Eigen::Vector3d(0, 0, 0.5), -3.0), 0.0);
  // Outside the map (x = 5 m): the powder leaves the drum but is counted as lost.
  const double m = dep.step(0.01, Eigen::Vector3d(5.0, 0, 0.5), 1.0);
  EXPECT_NEAR(dep.lostMass(), m, 1e-15);
}

TEST(Deposition, PointCloudPerLayerAndWhole)
{
  Deposition dep(config(), Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.5, 0.5));
  dep.map().addVolume(0.105, 0.105, 1e-4 * 0.002);  // one isolated 2 mm column
  dep.settle();
  dep.beginLayer();
  dep.map().addVolume(-0.205, -0.105, 1e-4 * 0.003);
  dep.settle();
  const std::string path = ::testing::TempDir() + "/heap.pcd";
  EXPECT_EQ(dep.writePcd(path), 2);
  std::ifstream in(path);
  std::string line, last;
  int points_header = -1, data_lines = 0;
  bool data = false;
  while (std::getline(in, line))
  {
    if (data)
    {
      ++data_lines;
      last = line;
    }
    if (line.rfind("POINTS ", 0) == 0)
    {
      points_header = std::stoi(line.substr(7));
    }
    data = data || line == "DATA ascii";
  }
  EXPECT_EQ(points_header, 2);
  EXPECT_EQ(data_lines, 2);
  // Cell centre of the second column and its height.
  EXPECT_EQ(last, "0.1050 0.1050 0.00200");
  EXPECT_EQ(dep.writePcd(path, true), 1);
  std::remove(path.c_str());
  EXPECT_EQ(dep.writePcd("/nonexistent_dir/x.pcd"), -1);
}
