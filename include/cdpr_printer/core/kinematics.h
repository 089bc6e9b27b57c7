// Common types of the robot's kinematics (IK, FK, certificate, inverse Jacobian).
// Conventions: DESIGN.md "Kinematics conventions". ROS-free, allocation-free.
#ifndef CDPR_PRINTER_CORE_KINEMATICS_H
#define CDPR_PRINTER_CORE_KINEMATICS_H

#include "cdpr_printer/core/catenary.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/pulley.h"

#include <Eigen/Core>

#include <array>
#include <cmath>

namespace cdpr_printer
{
namespace core
{
using CableArray = std::array<double, kNumCables>;

/// The numbers of the geometry the kinematics need, in plain fixed-size form.
struct KinematicsModel
{
  /// A_i: swivel axis point at wheel-centre height (m).
  std::array<Eigen::Vector3d, kNumCables> axis_points;
  /// z of the winch drum points A0_i (m).
  CableArray winch_heights_m;
  double pulley_radius_m;
  CableParameters cable;
  double gravity_m_per_s2;
  /// Unstrained cable length between B and each cable's accelerometer (m).
  double sensor_distance_m;
  Eigen::Vector3d workspace_min_m;
  Eigen::Vector3d workspace_max_m;
  /// Working limits (cable.max_tension, platform.mass_range of the geometry).
  double max_tension_n = kDefaultMaxTensionN;
  double min_mass_kg = 0.0;
  double max_mass_kg = HUGE_VAL;

  static KinematicsModel fromGeometry(const Geometry& geometry);
  bool inWorkspace(const Eigen::Vector3d& b) const;
  bool massInRange(double mass_kg) const
  {
    return mass_kg >= min_mass_kg && mass_kg <= max_mass_kg;
  }
  /// First axis (0 x, 1 y, 2 z) on which b leaves the workspace box, -1 if inside; `limit`
  /// gets the bound it crosses.
  int workspaceViolation(const Eigen::Vector3d& b, double* limit) const;
};

enum class KinematicsStatus
{
  kOk,
  kInvalidInput,      // NaN, L0 <= 0, mass <= 0, ...
  kOutsideWorkspace,  // B outside the workspace box (IK)
  kInfeasible,        // no triplet with all tensions positive
  kNoConvergence,     // Newton (and its fallbacks) failed
  kNotCertified,      // a solution was found but the Kantorovich test failed
  kBeyondLimits       // mass outside platform.mass_range or a tension above cable.max_tension
};
const char* toString(KinematicsStatus status);

/// State of the robot: B and the force (fx, fz) applied to each cable at B, in that cable's
/// plane (fx > 0 away from the axis, fz < 0 for a taut cable pulling B up).
struct RobotState
{
  Eigen::Vector3d b_m = Eigen::Vector3d::Zero();
  CableArray fx_n{};
  CableArray fz_n{};
};

/// Everything about one cable at a solution.
struct CableState
{
  double l0_m = 0.0;  // free-span unstrained length U..B
  double fx_n = 0.0;
  double fz_n = 0.0;
  double alpha_rad = 0.0;         // exit angle on the wheel
  double gamma_sensor_rad = 0.0;  // angle with the horizontal at the accelerometer
  double payout_m = 0.0;          // unstrained cable from the winch point A0 to B
  double tension_b_n = 0.0;       // |(fx, fz)|
  double tension_u_n = 0.0;       // tension at U (= on the wheel and the vertical run top)
};

/// Fills alpha, gamma at the sensor, pay-out and tensions of cable i from (fx, fz, L0).
/// Pay-out = L0 + r (pi - alpha) + (z_A - z_A0) / (1 + T_mean / EA), T_mean the mean
/// tension of the vertical run (T at U minus half its weight); the wrap's own stretch
/// (< 0.1 mm) is neglected.
CableState cableStateFromForces(const KinematicsModel& model, int cable, double fx_n, double fz_n,
                                double l0_m);

/// Points of cable i's free span, from its exit point U (k = 0) to B (k = n - 1), in world
/// coordinates, for the force (fx, fz) on the cable at B and its unstrained length L0
/// (for drawing the catenaries; n >= 2).
void cablePoints(const KinematicsModel& model, int cable, const Eigen::Vector3d& b, double fx_n,
                 double fz_n, double l0_m, int n, Eigen::Vector3d* points);

/// 4x3 inverse Jacobian: row i is the unit tangent of cable i at B (direction of increasing
/// arc length, i.e. away from the pulley), in world coordinates, slack cable included:
/// L0dot ~= Jinv * Bdot.
Eigen::Matrix<double, kNumCables, 3> inverseJacobian(const KinematicsModel& model,
                                                     const RobotState& state);

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_KINEMATICS_H
