// Inverse kinematics: physics checks (closure, 3D equilibrium), the weightless limit against
// the straight-cable solution, triplet selection against point-in-triangle, bad inputs.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/ik.h"

#include <Eigen/LU>
#include <gtest/gtest.h>

#include <cmath>

using namespace cdpr_printer::core;

namespace
{
KinematicsModel model()
{
  return KinematicsModel::fromGeometry(loadGeometryFile(defaultGeometryPath()));
}

/// Point strictly inside the triangle of the xy of three axis points (barycentric signs).
bool insideTriangle(const KinematicsModel& m, const Triplet& t, const Eigen::Vector3d& b)
{
  auto side = [&](int i, int j)
  {
    const Eigen::Vector3d& p = m.axis_points[t[i]];
    const Eigen::Vector3d& q = m.axis_points[t[j]];
    return (q.x() - p.x()) * (b.y() - p.y()) - (q.y() - p.y()) * (b.x() - p.x());
  };
  const double s0 = side(0, 1), s1 = side(1, 2), s2 = side(2, 0);
  return (s0 > 0 && s1 > 0 && s2 > 0) || (s0 < 0 && s1 < 0 && s2 < 0);
}
}  // namespace

TEST(InverseKinematics, GridSatisfiesClosureAndEquilibrium)
{
  const KinematicsModel m = model();
  const double mass = 40.0;
  int solutions = 0;
  for (double x = -1.8; x <= 1.8 + 1e-9; x += 0.6)
  {
    for (double y = -1.8; y <= 2.2 + 1e-9; y += 0.5)
    {
      for (double z = 0.6; z <= 1.8 + 1e-9; z += 0.4)
      {
        const Eigen::Vector3d b(x, y, z);
        const IkResult ik = solveIk(m, b, mass);
        ASSERT_TRUE(ik.ok()) << b.transpose() << ": " << ik.message;
        int expected = 0;
        for (const Triplet& t : kTriplets)
        {
          expected += insideTriangle(m, t, b) ? 1 : 0;
        }
        EXPECT_EQ(ik.count, expected) << b.transpose();
        for (int s = 0; s < ik.count; ++s)
        {
          const TripletIkSolution& sol = ik.solutions[s];
          EXPECT_TRUE(insideTriangle(m, sol.taut, b));
          Eigen::Vector3d force_on_b(0.0, 0.0, -mass * m.gravity_m_per_s2);
          for (int k = 0; k < 3; ++k)
          {
            const CableState& c = sol.cables[k];
            const CablePlane plane = cablePlane(m.axis_points[sol.taut[k]], b);
            EXPECT_GT(c.fx_n, 0.0);
            // Closure: U + catenary end = B (in the plane), each to 1e-10 m.
            const Eigen::Vector2d u = pulleyExitPoint(c.alpha_rad, m.pulley_radius_m);
            const Eigen::Vector2d end = catenaryEnd(c.fx_n, c.fz_n, c.l0_m, m.cable);
            EXPECT_NEAR(u.x() + end.x(), plane.rho_m, 1e-10);
            EXPECT_NEAR(u.y() + end.y(), plane.height_m, 1e-10);
            // The cable pulls B with minus the force applied to the cable.
            force_on_b -= Eigen::Vector3d(c.fx_n * plane.cos_beta, c.fx_n * plane.sin_beta, c.fz_n);
          }
          // Newton stops at ~1e-12 of M g / 2: 1e-8 N is far above that and far below 1e-4.
          EXPECT_LT(force_on_b.norm(), 1e-8) << b.transpose();
          ++solutions;
        }
      }
    }
  }
  EXPECT_GT(solutions, 200);
}

TEST(InverseKinematics, WeightlessCablesAreStraight)
{
  // w -> 0: straight cables from the ideal tangent points, tensions from the 3x3 linear
  // equilibrium, L0 = length / (1 + T / EA). Computed here independently.
  KinematicsModel m = model();
  m.cable.weight_per_length_n_per_m = 1e-9;
  const Eigen::Vector3d b(0.4, 0.2, 1.1);
  const double mass = 30.0;
  const IkResult ik = solveIk(m, b, mass);
  ASSERT_TRUE(ik.ok());
  for (int s = 0; s < ik.count; ++s)
  {
    const TripletIkSolution& sol = ik.solutions[s];
    Eigen::Matrix3d u;
    double length[3];
    for (int k = 0; k < 3; ++k)
    {
      const Eigen::Vector3d& a = m.axis_points[sol.taut[k]];
      const double r = m.pulley_radius_m;
      const double dx = b.x() - a.x(), dy = b.y() - a.y();
      const double rho = std::hypot(dx, dy);
      // Tangent from (rho, h) to the circle of centre (r, 0).
      const double cx = rho - r, cz = b.z() - a.z();
      const double dist = std::hypot(cx, cz);
      const double t = std::atan2(cz, cx) + std::acos(r / dist);
      const double ux = r + r * std::cos(t), uz = r * std::sin(t);
      length[k] = std::hypot(rho - ux, b.z() - a.z() - uz);
      u.col(k) =
          Eigen::Vector3d(-(rho - ux) * dx / rho, -(rho - ux) * dy / rho, -(b.z() - a.z() - uz)) /
          length[k];
    }
    const Eigen::Vector3d tension =
        u.partialPivLu().solve(Eigen::Vector3d(0, 0, mass * m.gravity_m_per_s2));
    for (int k = 0; k < 3; ++k)
    {
      // Sag with w = 1e-9 N/m is ~1e-11 m: agreement to rounding of the solvers.
      EXPECT_NEAR(sol.cables[k].tension_b_n, tension(k), 1e-6);
      EXPECT_NEAR(sol.cables[k].l0_m, length[k] / (1.0 + tension(k) / m.cable.axial_stiffness_n),
                  1e-9);
    }
  }
}

TEST(InverseKinematics, DerivedQuantities)
{
  const KinematicsModel m = model();
  const IkResult ik = solveIk(m, Eigen::Vector3d(-0.3, 0.6, 0.9), 25.0);
  ASSERT_TRUE(ik.ok());
  const CableState& c = ik.solutions[0].cables[1];
  const int i = ik.solutions[0].taut[1];
  const double w = m.cable.weight_per_length_n_per_m;
  // alpha: tangent at U perpendicular to CU.
  const double tu = catenaryTangentAngle(c.fx_n, c.fz_n, c.l0_m, 0.0, m.cable);
  EXPECT_NEAR(std::cos(c.alpha_rad) * std::cos(tu) + std::sin(c.alpha_rad) * std::sin(tu), 0.0,
              1e-12);
  // gamma at the sensor = minus the tangent angle at s = L0 - d (cable rising to the pulley).
  EXPECT_NEAR(c.gamma_sensor_rad,
              -catenaryTangentAngle(c.fx_n, c.fz_n, c.l0_m, c.l0_m - m.sensor_distance_m, m.cable),
              1e-14);
  // Pay-out by hand: free span + wrap + vertical run unstretched by its mean tension.
  const double run = m.axis_points[i].z() - m.winch_heights_m[i];
  const double t_u = std::hypot(c.fx_n, c.fz_n - w * c.l0_m);
  const double payout = c.l0_m + m.pulley_radius_m * (M_PI - c.alpha_rad) +
                        run / (1.0 + (t_u - 0.5 * w * run) / m.cable.axial_stiffness_n);
  EXPECT_NEAR(c.payout_m, payout, 1e-12);
  // The vertical run (3.8 m at ~150 N) is stretched by ~0.8 mm: pay-out < geometric length.
  EXPECT_LT(c.payout_m, c.l0_m + m.pulley_radius_m * (M_PI - c.alpha_rad) + run);
}

TEST(InverseKinematics, BadInputsGiveErrors)
{
  const KinematicsModel m = model();
  IkResult r = solveIk(m, Eigen::Vector3d(NAN, 0.0, 1.0), 30.0);
  EXPECT_EQ(r.status, KinematicsStatus::kInvalidInput);
  EXPECT_EQ(r.count, 0);
  r = solveIk(m, Eigen::Vector3d(0.0, 0.0, 1.0), NAN);
  EXPECT_EQ(r.status, KinematicsStatus::kInvalidInput);
  r = solveIk(m, Eigen::Vector3d(0.0, 0.0, 1.0), 0.0);
  EXPECT_EQ(r.status, KinematicsStatus::kInvalidInput);
  r = solveIk(m, Eigen::Vector3d(0.0, 0.0, 1.0), -5.0);
  EXPECT_EQ(r.status, KinematicsStatus::kInvalidInput);
  r = solveIk(m, Eigen::Vector3d(0.0, 0.0, 2.5), 30.0);  // above the workspace
  EXPECT_EQ(r.status, KinematicsStatus::kOutsideWorkspace);
  EXPECT_EQ(r.count, 0);
  r = solveIk(m, Eigen::Vector3d(3.0, 0.0, 1.0), 30.0);  // beyond the EAST axes
  EXPECT_EQ(r.status, KinematicsStatus::kOutsideWorkspace);
  // Outside the triangle of a triplet: refused as infeasible, not solved with fx < 0.
  TripletIkSolution sol;
  const char* msg = "";
  EXPECT_EQ(
      solveTripletIk(m, Eigen::Vector3d(-1.5, -1.5, 1.0), 30.0, Triplet{{0, 1, 2}}, &sol, &msg),
      KinematicsStatus::kInfeasible);
  EXPECT_STRNE(msg, "");
  // Outside the axes' footprint even without the workspace check: no triplet can hold B.
  r = solveIkAnywhere(m, Eigen::Vector3d(5.0, 0.0, 1.0), 30.0);
  EXPECT_EQ(r.status, KinematicsStatus::kInfeasible);
}

TEST(InverseKinematics, CablePointsRunFromTheWheelToB)
{
  const KinematicsModel m = model();
  const Eigen::Vector3d b(0.4, 0.7, 1.1);
  const IkResult ik = solveIk(m, b, 40.0);
  ASSERT_TRUE(ik.ok());
  const TripletIkSolution& s = ik.solutions[0];
  for (int k = 0; k < 3; ++k)
  {
    const int i = s.taut[k];
    std::array<Eigen::Vector3d, 20> p;
    cablePoints(m, i, b, s.cables[k].fx_n, s.cables[k].fz_n, s.cables[k].l0_m, 20, p.data());
    EXPECT_LT((p.back() - b).norm(), 1e-9) << "cable " << i;
    // The first point is on the wheel: at the pulley radius from its centre C, which is
    // r from the axis towards B at the axis point's height.
    Eigen::Vector3d towards_b = b - m.axis_points[i];
    towards_b.z() = 0.0;
    const Eigen::Vector3d c = m.axis_points[i] + m.pulley_radius_m * towards_b.normalized();
    EXPECT_NEAR((p.front() - c).norm(), m.pulley_radius_m, 1e-12);
    // Sagging: the middle lies below the chord.
    const Eigen::Vector3d mid = 0.5 * (p.front() + p.back());
    EXPECT_LT(p[10].z(), mid.z() + 1e-3);
  }
}
