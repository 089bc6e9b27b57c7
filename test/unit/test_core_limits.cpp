// Working limits of the kinematics: a load mass outside platform.mass_range and tensions
// above cable.max_tension are errors that say which limit, never answers.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"

#include <gtest/gtest.h>

using namespace cdpr_printer::core;

namespace
{
KinematicsModel model()
{
  return KinematicsModel::fromGeometry(loadGeometryFile(defaultGeometryPath()));
}

// L0 of the all-taut pose: cables of the first IK triplet, the fourth from the second.
CableArray lengthsAt(const KinematicsModel& m, const Eigen::Vector3d& b, double mass)
{
  const IkResult ik = solveIk(m, b, mass);
  EXPECT_TRUE(ik.ok()) << ik.message;
  CableArray l0{};
  for (int s = ik.count - 1; s >= 0; --s)
  {
    for (int k = 0; k < 3; ++k)
    {
      l0[ik.solutions[s].taut[k]] = ik.solutions[s].cables[k].l0_m;
    }
  }
  return l0;
}
}  // namespace

TEST(KinematicsLimits, ModelTakesTheGeometryLimits)
{
  const KinematicsModel m = model();
  EXPECT_DOUBLE_EQ(m.max_tension_n, kDefaultMaxTensionN);
  EXPECT_DOUBLE_EQ(m.min_mass_kg, 10.0);
  EXPECT_DOUBLE_EQ(m.max_mass_kg, 60.0);
}

TEST(KinematicsLimits, IkRefusesAMassOutsideTheRange)
{
  const KinematicsModel m = model();
  const Eigen::Vector3d b(0.0, 0.3, 1.0);
  EXPECT_TRUE(solveIk(m, b, 35.0).ok());
  for (double mass : {1e6, 61.0, 9.0})
  {
    const IkResult ik = solveIk(m, b, mass);
    EXPECT_EQ(ik.status, KinematicsStatus::kBeyondLimits) << mass;
    EXPECT_EQ(ik.count, 0);
    EXPECT_NE(std::string(ik.message).find("mass range"), std::string::npos);
  }
}

TEST(KinematicsLimits, IkDropsTripletsAboveTheTensionLimit)
{
  KinematicsModel m = model();
  const Eigen::Vector3d b(0.0, 0.3, 1.0);
  const IkResult normal = solveIk(m, b, 35.0);
  ASSERT_TRUE(normal.ok());
  double highest = 0.0;
  for (int s = 0; s < normal.count; ++s)
  {
    for (const CableState& c : normal.solutions[s].cables)
    {
      highest = std::max(highest, maxCableTension(c));
    }
  }
  m.max_tension_n = 0.5 * highest;
  const IkResult limited = solveIk(m, b, 35.0);
  EXPECT_FALSE(limited.ok());
  EXPECT_EQ(limited.status, KinematicsStatus::kBeyondLimits);
  EXPECT_EQ(limited.count, 0);
  EXPECT_GE(limited.over_limit_cable, 0);
  EXPECT_NEAR(limited.over_limit_tension_n, highest, 1e-9 * highest);
}

TEST(KinematicsLimits, FkRefusesTensionsAboveTheLimitAndMassesOutsideTheRange)
{
  KinematicsModel m = model();
  const Eigen::Vector3d b(0.3, 0.2, 1.1);
  const CableArray l0 = lengthsAt(m, b, 35.0);
  const FkResult ok = solveFkFromPose(m, l0, 35.0, b + Eigen::Vector3d(0.01, 0.0, 0.0));
  ASSERT_TRUE(ok.ok()) << ok.message;
  // Cables 1 m too short would stretch by ~30 %: MN, far beyond any working limit.
  CableArray short_l0 = l0;
  for (double& l : short_l0)
  {
    l -= 1.0;
  }
  const FkResult stretched = solveFkFromPose(m, short_l0, 35.0, b);
  EXPECT_FALSE(stretched.ok());
  EXPECT_NE(stretched.status, KinematicsStatus::kOk);
  EXPECT_NE(stretched.status, KinematicsStatus::kNotCertified);
  m.max_tension_n = 100.0;
  const FkResult limited = solveFkFromPose(m, l0, 35.0, b);
  EXPECT_EQ(limited.status, KinematicsStatus::kBeyondLimits) << limited.message;
  m = model();
  EXPECT_EQ(solveFkFromPose(m, l0, 1e6, b).status, KinematicsStatus::kBeyondLimits);
  EXPECT_EQ(solveFk(m, l0, 1e6, ok.state).status, KinematicsStatus::kBeyondLimits);
}

TEST(KinematicsLimits, WorkspaceViolationNamesAxisAndBound)
{
  const KinematicsModel m = model();
  double limit = 0.0;
  EXPECT_EQ(m.workspaceViolation(Eigen::Vector3d(0.0, 0.0, 1.0), &limit), -1);
  EXPECT_EQ(m.workspaceViolation(Eigen::Vector3d(0.0, 0.0, 2.5), &limit), 2);
  EXPECT_DOUBLE_EQ(limit, 1.8);
  EXPECT_EQ(m.workspaceViolation(Eigen::Vector3d(-3.0, 0.0, 1.0), &limit), 0);
  EXPECT_DOUBLE_EQ(limit, -1.8);
}
