#include "cdpr_printer/core/kinematics.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace core
{
KinematicsModel KinematicsModel::fromGeometry(const Geometry& geometry)
{
  KinematicsModel model;
  for (int i = 0; i < kNumCables; ++i)
  {
    model.axis_points[i] = geometry.cables[i].pulley_axis_point;
    model.winch_heights_m[i] = geometry.cables[i].winch_point.z();
  }
  model.pulley_radius_m = geometry.pulley_radius_m;
  model.cable.axial_stiffness_n = geometry.cable.axial_stiffness_n;
  model.cable.weight_per_length_n_per_m = geometry.cable.weight_per_length_n_per_m;
  model.gravity_m_per_s2 = geometry.gravity_m_per_s2;
  model.sensor_distance_m = geometry.platform.cable_sensor_distance_m;
  model.workspace_min_m = geometry.workspace.min_m;
  model.workspace_max_m = geometry.workspace.max_m;
  model.max_tension_n = geometry.cable.max_tension_n;
  model.min_mass_kg = geometry.platform.min_load_mass_kg;
  model.max_mass_kg = geometry.platform.max_load_mass_kg;
  return model;
}

int KinematicsModel::workspaceViolation(const Eigen::Vector3d& b, double* limit) const
{
  for (int axis = 0; axis < 3; ++axis)
  {
    if (!(b[axis] >= workspace_min_m[axis]))
    {
      *limit = workspace_min_m[axis];
      return axis;
    }
    if (!(b[axis] <= workspace_max_m[axis]))
    {
      *limit = workspace_max_m[axis];
      return axis;
    }
  }
  return -1;
}

bool KinematicsModel::inWorkspace(const Eigen::Vector3d& b) const
{
  return (b.array() >= workspace_min_m.array()).all() &&
         (b.array() <= workspace_max_m.array()).all();
}

const char* toString(KinematicsStatus status)
{
  switch (status)
  {
    case KinematicsStatus::kOk:
      return "ok";
    case KinematicsStatus::kInvalidInput:
      return "invalid input";
    case KinematicsStatus::kOutsideWorkspace:
      return "outside workspace";
    case KinematicsStatus::kInfeasible:
      return "infeasible";
    case KinematicsStatus::kNoConvergence:
      return "no convergence";
    case KinematicsStatus::kNotCertified:
      return "not certified";
    case KinematicsStatus::kBeyondLimits:
      return "beyond limits";
  }
  return "unknown";
}

CableState cableStateFromForces(const KinematicsModel& model, int cable, double fx_n, double fz_n,
                                double l0_m)
{
  const double w = model.cable.weight_per_length_n_per_m;
  const double ea = model.cable.axial_stiffness_n;
  CableState s;
  s.l0_m = l0_m;
  s.fx_n = fx_n;
  s.fz_n = fz_n;
  s.alpha_rad = pulleyExitAngle(fx_n, fz_n, l0_m, w);
  const double d = std::min(model.sensor_distance_m, l0_m);
  s.gamma_sensor_rad = std::atan2(-(fz_n - w * d), fx_n);
  s.tension_b_n = std::hypot(fx_n, fz_n);
  s.tension_u_n = std::hypot(fx_n, fz_n - w * l0_m);
  const double run = model.axis_points[cable].z() - model.winch_heights_m[cable];
  const double mean_tension = s.tension_u_n - 0.5 * w * run;
  s.payout_m =
      l0_m + pulleyWrapLength(s.alpha_rad, model.pulley_radius_m) + run / (1.0 + mean_tension / ea);
  return s;
}

void cablePoints(const KinematicsModel& model, int cable, const Eigen::Vector3d& b, double fx_n,
                 double fz_n, double l0_m, int n, Eigen::Vector3d* points)
{
  const CablePlane plane = cablePlane(model.axis_points[cable], b);
  const double alpha = pulleyExitAngle(fx_n, fz_n, l0_m, model.cable.weight_per_length_n_per_m);
  const Eigen::Vector2d u = pulleyExitPoint(alpha, model.pulley_radius_m);
  const Eigen::Vector3d horizontal(plane.cos_beta, plane.sin_beta, 0.0);
  for (int k = 0; k < n; ++k)
  {
    const double s = l0_m * k / (n - 1);
    const Eigen::Vector2d p = u + catenaryPoint(fx_n, fz_n, l0_m, s, model.cable);
    points[k] = model.axis_points[cable] + p.x() * horizontal + p.y() * Eigen::Vector3d::UnitZ();
  }
}

Eigen::Matrix<double, kNumCables, 3> inverseJacobian(const KinematicsModel& model,
                                                     const RobotState& state)
{
  Eigen::Matrix<double, kNumCables, 3> jinv;
  for (int i = 0; i < kNumCables; ++i)
  {
    const CablePlane plane = cablePlane(model.axis_points[i], state.b_m);
    const double t = std::hypot(state.fx_n[i], state.fz_n[i]);
    // Tangent at B (s = L0) is (fx, V(L0) = fz) / T in the plane.
    jinv(i, 0) = state.fx_n[i] * plane.cos_beta / t;
    jinv(i, 1) = state.fx_n[i] * plane.sin_beta / t;
    jinv(i, 2) = state.fz_n[i] / t;
  }
  return jinv;
}

}  // namespace core
}  // namespace cdpr_printer
