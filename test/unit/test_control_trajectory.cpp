// The printed curve: the spline against scipy's, arc length, closest-point tracking at the
// self-intersections, and the validation of trajectory files.
#include "cdpr_printer/control/closest_point_tracker.h"
#include "cdpr_printer/control/trajectory.h"

#include "test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

using cdpr_printer::control::ClosestPointTracker;
using cdpr_printer::control::loadTrajectoryFile;
using cdpr_printer::control::loadTrajectoryString;
using cdpr_printer::control::Trajectory;
using cdpr_printer::control::TrajectoryChecks;
using cdpr_printer::control::TrajectoryConfig;
using cdpr_printer::core::ConfigError;
namespace test = cdpr_printer::test;

namespace
{
const TrajectoryConfig& defaultTrajectory()
{
  static const TrajectoryConfig config =
      loadTrajectoryFile(test::shippedConfig("trajectories/default.yaml"), test::referenceGeometry());
  return config;
}

std::string fileWithPoints(const std::string& points, const std::string& extra = "")
{
  return "trajectory:\n  name: \"t\"\n  points: " + points +
         "\n  speed: 0.03\n  layers: 2\n  first_layer_height: 1.0\n  layer_rise: 0.0\n" + extra;
}

// n points of the epitrochoid (a cos t + b cos kt, 0.2 + a sin t + b sin kt) as a YAML
// sequence, one [x, y] per line.
std::string epitrochoidPoints(int n, double a = 0.4, double b = 1.2, int k = 6)
{
  std::string s = "\n";
  char line[80];
  for (int i = 0; i < n; ++i)
  {
    const double t = 2.0 * M_PI * i / n;
    std::snprintf(line, sizeof(line), "    - [%.6f, %.6f]\n", a * std::cos(t) + b * std::cos(k * t),
                  0.2 + a * std::sin(t) + b * std::sin(k * t));
    s += line;
  }
  return s;
}

std::string circlePoints(double r, int n, double cx = 0.0, double cy = 0.2)
{
  std::string s = "[";
  for (int i = 0; i < n; ++i)
  {
    const double a = 2.0 * M_PI * i / n;
    s += (i ? ", [" : "[") + std::to_string(cx + r * std::cos(a)) + ", " +
         std::to_string(cy + r * std::sin(a)) + "]";
  }
  return s + "]";
}
}  // namespace

TEST(Trajectory, SplineMatchesScipyPeriodicCubicSpline)
{
  std::ifstream in(std::string(CDPR_TEST_DATA_DIR) + "/default_trajectory_scipy.json");
  ASSERT_TRUE(in.good());
  const nlohmann::json expected = nlohmann::json::parse(in);
  const Trajectory curve(defaultTrajectory().points);
  EXPECT_NEAR(curve.spline().period(), expected["period"].get<double>(), 1e-12);
  EXPECT_NEAR(curve.length_m(), expected["length"].get<double>(), 1e-6);
  for (const auto& sample : expected["samples"])
  {
    const double t = sample["t"];
    for (int k = 0; k < 2; ++k)
    {
      EXPECT_NEAR(curve.spline().position(t)[k], sample["p"][k].get<double>(), 1e-12) << t;
      EXPECT_NEAR(curve.spline().derivative(t)[k], sample["dp"][k].get<double>(), 1e-10) << t;
      EXPECT_NEAR(curve.spline().secondDerivative(t)[k], sample["ddp"][k].get<double>(), 1e-9)
          << t;
    }
  }
}

TEST(Trajectory, CircleArcLengthCurvatureAndInverse)
{
  // 64 points on a circle: the spline is a circle within micrometres.
  std::vector<Eigen::Vector2d> points;
  const double r = 1.2;
  for (int i = 0; i < 64; ++i)
  {
    const double a = 2.0 * M_PI * i / 64;
    points.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  const Trajectory curve(points);
  EXPECT_NEAR(curve.length_m(), 2.0 * M_PI * r, 1e-5);
  for (double s = 0.0; s < curve.length_m(); s += 0.37)
  {
    EXPECT_NEAR(curve.arcLength(curve.parameterAt(s)), s, 1e-9);
    EXPECT_NEAR(curve.point(s).norm(), r, 1e-5);
    EXPECT_NEAR(curve.curvature(s), 1.0 / r, 2e-3);  // counter-clockwise: positive
    EXPECT_NEAR(curve.point(s).dot(curve.tangent(s)), 0.0, 1e-5);
  }
  EXPECT_EQ(curve.selfIntersections(), 0);
  EXPECT_NEAR(curve.minRadiusOfCurvature_m(), r, 0.01);
}

TEST(Trajectory, DefaultFileIsAbout28MetresAndCrossesItself)
{
  const TrajectoryConfig& c = defaultTrajectory();
  const Trajectory curve(c.points);
  EXPECT_NEAR(curve.length_m(), 28.0, 1.0);
  EXPECT_GE(curve.selfIntersections(), 2);
  EXPECT_DOUBLE_EQ(c.speed_m_s, 0.03);
  EXPECT_EQ(c.layers, 146);
  EXPECT_DOUBLE_EQ(c.layerHeight_m(1), 1.0);
}

TEST(ClosestPointTracker, StaysOnItsBranchThroughEverySelfIntersection)
{
  const Trajectory curve(defaultTrajectory().points);
  ClosestPointTracker tracker(curve, 0.15);
  tracker.reset(0.0);
  // Walk the curve at 3 cm/s sampled at 100 Hz with a 1 cm lateral offset: the tracked arc
  // length must advance with the walk, also where another branch passes within millimetres.
  const double step = 0.0003;
  double s = 0.0;
  double worst = 0.0;
  for (int i = 0; i < static_cast<int>(curve.length_m() / step) + 10; ++i)
  {
    s += step;
    const Eigen::Vector2d t = curve.tangent(s);
    const Eigen::Vector2d normal(-t.y(), t.x());
    const Eigen::Vector2d p = curve.point(s) + 0.01 * normal;
    tracker.update(p);
    worst = std::max(worst, std::abs(tracker.unwrappedS_m() - s));
    EXPECT_NEAR(tracker.lateralError_m(), 0.01, 1e-4) << "at s = " << s;
  }
  EXPECT_LT(worst, 1e-3);
  EXPECT_GT(tracker.unwrappedS_m(), curve.length_m());  // a lap counts up, no wrap back
}

TEST(ClosestPointTracker, GlobalSearchWouldJumpAtACrossingTheTrackerDoesNot)
{
  const Trajectory curve(defaultTrajectory().points);
  // Find a crossing: two arc lengths far apart on the curve with nearly the same point.
  const std::vector<Eigen::Vector2d> p = curve.sample(0.005);
  const double ds = curve.length_m() / p.size();
  int a = -1, b = -1;
  for (int i = 0; i < static_cast<int>(p.size()) && a < 0; ++i)
  {
    for (int j = i + 400; j < static_cast<int>(p.size()); ++j)
    {
      if ((p[i] - p[j]).norm() < 0.004 && (j - i) * ds < curve.length_m() - 2.0)
      {
        a = i;
        b = j;
        break;
      }
    }
  }
  ASSERT_GE(a, 0);
  ClosestPointTracker tracker(curve, 0.15);
  tracker.reset(a * ds - 0.05);
  // Step onto the other branch's point: the tracker must stay on branch a.
  tracker.update(p[b]);
  EXPECT_NEAR(tracker.s_m(), a * ds, 0.02);
}

TEST(TrajectoryFile, RejectsBadFilesWithFileKeyValueAndReason)
{
  const auto& g = test::referenceGeometry();
  TrajectoryChecks relaxed;
  relaxed.min_self_intersections = 0;
  // A circle is a valid curve when crossings are not required.
  EXPECT_NO_THROW(loadTrajectoryString(fileWithPoints(circlePoints(1.0, 12)), "c.yaml", g, relaxed));
  auto expectError = [&](const std::string& text, const std::string& key, const std::string& why,
                         const TrajectoryChecks& checks)
  {
    try
    {
      loadTrajectoryString(text, "bad.yaml", g, checks);
      ADD_FAILURE() << "accepted: " << text;
    }
    catch (const ConfigError& e)
    {
      EXPECT_EQ(e.file(), "bad.yaml");
      EXPECT_NE(e.key().find(key), std::string::npos) << e.what();
      EXPECT_NE(e.reason().find(why), std::string::npos) << e.what();
    }
  };
  expectError(fileWithPoints("[[0,0],[1,0],[0,1]]"), "trajectory.points", "at least 4",
              relaxed);
  expectError(fileWithPoints("[[0,0],[1,0],[1,1],[0,\"a\"]]"), "trajectory.points[3]",
              "two finite numbers", relaxed);
  expectError(fileWithPoints("[[0,0],[1,0],[1,0],[0,1]]"), "trajectory.points[2]", "coincides",
              relaxed);
  expectError(fileWithPoints(circlePoints(1.9, 12)), "trajectory.points", "leaves the workspace",
              relaxed);
  // The circle crosses itself 0 times: refused by the artist's constraint.
  expectError(fileWithPoints(circlePoints(1.0, 12)), "trajectory.points", "cross itself",
              TrajectoryChecks());
  // A hairpin: radius of curvature of a centimetre.
  expectError(fileWithPoints("[[0,0],[1,0],[1.02,0.01],[1,0.02],[0,1]]"), "trajectory.points",
              "cusp", relaxed);
  expectError("trajectory:\n  name: t\n  points: [[0,0],[1,0],[1,1],[0,1]]\n  speed: 0.03\n",
              "trajectory.layers", "missing", relaxed);
  expectError(fileWithPoints(circlePoints(1.0, 12)).replace(
                  fileWithPoints(circlePoints(1.0, 12)).find("speed: 0.03"), 11, "speed: -1"),
              "trajectory.speed", "must be in", relaxed);
  expectError(fileWithPoints(circlePoints(1.0, 12)).replace(
                  fileWithPoints(circlePoints(1.0, 12)).find("first_layer_height: 1.0"), 23,
                  "first_layer_height: 3.0"),
              "trajectory.first_layer_height", "workspace.z", relaxed);
}

TEST(TrajectoryFile, OtherKeysAreAllowed)
{
  TrajectoryChecks relaxed;
  relaxed.min_self_intersections = 0;
  const TrajectoryConfig c =
      loadTrajectoryString(fileWithPoints(circlePoints(1.0, 12), "  artist: \"someone\"\n"),
                           "c.yaml", test::referenceGeometry(), relaxed);
  EXPECT_EQ(c.points.size(), 12u);
}

TEST(TrajectoryFile, TheControllerRostestsCurvesLoadWithTheirRelaxedChecks)
{
  const std::string dir = std::string(CDPR_TEST_DATA_DIR) + "/";
  TrajectoryChecks none;
  none.min_self_intersections = 0;
  const TrajectoryConfig circle =
      loadTrajectoryFile(dir + "controller_circle.yaml", test::referenceGeometry(), none);
  const Trajectory c(circle.points);
  EXPECT_EQ(c.selfIntersections(), 0);
  EXPECT_NEAR(c.length_m(), 2.0 * M_PI * 0.6, 0.01);
  // It starts at the simulator's start pose, so that printing begins at once.
  EXPECT_LT((c.point(0.0) - Eigen::Vector2d(0.0, 0.3)).norm(), 1e-9);

  TrajectoryChecks one;
  one.min_self_intersections = 1;
  const TrajectoryConfig eight =
      loadTrajectoryFile(dir + "controller_figure_eight.yaml", test::referenceGeometry(), one);
  const Trajectory e(eight.points);
  EXPECT_EQ(e.selfIntersections(), 1);
  EXPECT_GT(e.minRadiusOfCurvature_m(), 0.25);
  EXPECT_NEAR(e.length_m(), 6.17, 0.05);
  // The artist's constraint (two crossings) refuses it.
  EXPECT_THROW(loadTrajectoryFile(dir + "controller_figure_eight.yaml", test::referenceGeometry()),
               ConfigError);
}

TEST(Trajectory, SplineEqualsTheDenseSolutionOfItsSystem)
{
  // The cyclic tridiagonal solve against a dense LU of the same periodic system, on small
  // curves with irregular spacing (down to the 3-point minimum).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-0.3, 0.3);
  for (int n : {3, 4, 5, 8, 13, 40})
  {
    std::vector<Eigen::Vector2d> p;
    for (int i = 0; i < n; ++i)
    {
      const double a = 2.0 * M_PI * (i + jitter(rng)) / n;
      p.emplace_back((1.0 + jitter(rng)) * std::cos(a), (1.0 + jitter(rng)) * std::sin(a));
    }
    std::vector<double> h(n), knots(n + 1, 0.0);
    for (int i = 0; i < n; ++i)
    {
      h[i] = (p[(i + 1) % n] - p[i]).norm();
      knots[i + 1] = knots[i] + h[i];
    }
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
    Eigen::MatrixXd rhs(n, 2);
    for (int i = 0; i < n; ++i)
    {
      const int prev = (i + n - 1) % n, next = (i + 1) % n;
      a(i, prev) += h[prev];
      a(i, i) += 2.0 * (h[prev] + h[i]);
      a(i, next) += h[i];
      rhs.row(i) = 6.0 * ((p[next] - p[i]) / h[i] - (p[i] - p[prev]) / h[prev]).transpose();
    }
    const Eigen::MatrixXd m = a.partialPivLu().solve(rhs);
    const cdpr_printer::control::PeriodicSpline spline(p);
    for (int i = 0; i < n; ++i)
    {
      const int next = (i + 1) % n;
      for (double f : {0.0, 0.3, 0.77})
      {
        // The cubic between p_i and p_next from the dense M (second derivatives).
        const double u = f * h[i];
        const Eigen::Vector2d mi = m.row(i).transpose(), mn = m.row(next).transpose();
        const Eigen::Vector2d b = (p[next] - p[i]) / h[i] - h[i] * (2.0 * mi + mn) / 6.0;
        const Eigen::Vector2d expected =
            p[i] + u * (b + u * (0.5 * mi + u * (mn - mi) / (6.0 * h[i])));
        const Eigen::Vector2d second = mi + u * (mn - mi) / h[i];
        EXPECT_LT((spline.position(knots[i] + u) - expected).norm(), 1e-12) << n << " " << i;
        EXPECT_LT((spline.secondDerivative(knots[i] + u) - second).norm(), 1e-9) << n << " " << i;
      }
    }
  }
}

TEST(TrajectoryFile, QuotedNumbersInPointsAreRefusedAsInEveryOtherFile)
{
  TrajectoryChecks relaxed;
  relaxed.min_self_intersections = 0;
  const auto& g = test::referenceGeometry();
  for (const char* points : {"[[\"1.6\", 0.2], [0, 1], [-1, 0], [0, -0.8]]",
                             "[[1.6, 0.2], [0, '1'], [-1, 0], [0, -0.8]]"})
  {
    try
    {
      loadTrajectoryString(fileWithPoints(points), "quoted.yaml", g, relaxed);
      ADD_FAILURE() << "accepted: " << points;
    }
    catch (const ConfigError& e)
    {
      EXPECT_NE(e.key().find("trajectory.points["), std::string::npos) << e.what();
      EXPECT_NE(e.reason().find("not a quoted string"), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(loadTrajectoryString(fileWithPoints("[[1.6, 0.2], [0, 1], [-1, 0], [0, -0.8]]"),
                                       "plain.yaml", g, relaxed));
}

TEST(TrajectoryFile, MoreThanTheMaximumOfPointsIsRefusedBeforeAnythingElse)
{
  // One point too many, two of them coinciding: the count is what the error names (it is
  // checked before any point is looked at).
  std::string points = epitrochoidPoints(cdpr_printer::control::kMaxTrajectoryPoints + 1);
  points += "    - [0.5, 0.5]\n    - [0.5, 0.5]\n";
  try
  {
    loadTrajectoryString(fileWithPoints(points), "long.yaml", test::referenceGeometry());
    ADD_FAILURE() << "accepted";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.key(), "trajectory.points");
    EXPECT_EQ(e.value(), "30003 points");
    EXPECT_NE(e.reason().find("at most 30000 points"), std::string::npos) << e.what();
  }
}

TEST(TrajectoryFile, TheMaximumOfPointsLoads)
{
  // 30000 points of a 45 m curve (1.5 mm apart) pass every check of the artist's
  // constraints; benchmark/trajectory_benchmark.cpp times it.
  const TrajectoryConfig c = loadTrajectoryString(
      fileWithPoints(epitrochoidPoints(cdpr_printer::control::kMaxTrajectoryPoints)), "max.yaml",
      test::referenceGeometry());
  ASSERT_EQ(c.points.size(), 30000u);
  EXPECT_NEAR(Trajectory(c.points).length_m(), 45.3, 0.1);
}

TEST(TrajectoryFile, AnAliasBombUnderAnExtraKeyIsRefusedWhileParsing)
{
  // Nine levels of ten aliases: 10^9 values once expanded; walking them took > 300 s.
  std::string bomb = "lol:\n  a: &a [\"lol\", \"lol\", \"lol\", \"lol\", \"lol\", \"lol\", "
                     "\"lol\", \"lol\", \"lol\", \"lol\"]\n";
  std::string previous = "a";
  for (const char* level : {"b", "c", "d", "e", "f", "g", "h", "i"})
  {
    bomb += std::string("  ") + level + ": &" + level + " [";
    for (int k = 0; k < 10; ++k)
    {
      bomb += (k ? ", *" : "*") + previous;
    }
    bomb += "]\n";
    previous = level;
  }
  try
  {
    loadTrajectoryString(fileWithPoints(circlePoints(1.0, 12)) + bomb, "bomb.yaml",
                         test::referenceGeometry());
    ADD_FAILURE() << "accepted";
  }
  catch (const ConfigError& e)
  {
    EXPECT_EQ(e.file(), "bomb.yaml");
    EXPECT_NE(e.key().find("lol."), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("more than 200000 values"), std::string::npos) << e.what();
  }
}
