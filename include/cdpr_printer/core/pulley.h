// Swivel pulley of one cable: the vertical plane through the swivel axis and B, the exit
// point U on the wheel and the closure equations of the free span (ROS-free).
//
// Plane coordinates (rho, z) with origin A (axis point at wheel-centre height), rho the
// horizontal distance towards B. Wheel centre C = (r, 0); exit point U = C + r (cos a, sin a)
// with a = atan2(fx, w L0 - fz) (the tangent at U is the force direction at s = 0).
#ifndef CDPR_PRINTER_CORE_PULLEY_H
#define CDPR_PRINTER_CORE_PULLEY_H

#include "cdpr_printer/core/catenary.h"

#include <Eigen/Core>

namespace cdpr_printer
{
namespace core
{
/// Vertical plane of a cable through its swivel axis and B.
struct CablePlane
{
  /// Azimuth beta of B seen from the axis: (cos, sin).
  double cos_beta;
  double sin_beta;
  /// Horizontal distance from the axis to B (m).
  double rho_m;
  /// B_z - A_z (m), negative below the pulley.
  double height_m;
};

/// Plane of the cable whose swivel axis passes through `axis_point`, for B.
/// rho = 0 (B on the axis) gives cos = 1, sin = 0; callers reject it.
CablePlane cablePlane(const Eigen::Vector3d& axis_point, const Eigen::Vector3d& b);

/// Exit angle alpha = atan2(fx, w L0 - fz).
double pulleyExitAngle(double fx_n, double fz_n, double l0_m, double weight_per_length);

/// Exit point U relative to A in plane coordinates: (r + r cos a, r sin a).
Eigen::Vector2d pulleyExitPoint(double alpha_rad, double radius_m);

/// Cable length wrapped on the wheel from the vertical run (at angle pi) to U: r (pi - a).
double pulleyWrapLength(double alpha_rad, double radius_m);

/// Straight (weightless, rigid) cable from B tangent to the wheel: the initial guess.
struct IdealPulleyCable
{
  bool ok = false;  // false when B is inside the wheel's circle
  double alpha_rad = 0.0;
  Eigen::Vector2d exit_point = Eigen::Vector2d::Zero();
  /// |B - U| (m).
  double length_m = 0.0;
  /// Unit vector from U to B in the plane (the tangent at B).
  Eigen::Vector2d direction = Eigen::Vector2d::Zero();
};
IdealPulleyCable idealPulleyCable(const CablePlane& plane, double radius_m);

/// Closure residual of a span leaving the wheel:
///   (x_cat + r + r cos a - rho,  z_cat + r sin a - height)
/// and, when `jacobian` is non-null, its derivatives with respect to (fx, fz, L0).
Eigen::Vector2d pulleyCableResidual(double fx_n, double fz_n, double l0_m, const CablePlane& plane,
                                    double radius_m, const CableParameters& cable,
                                    Eigen::Matrix<double, 2, 3>* jacobian = nullptr);

/// B (through its plane) and L0 -> (fx, fz) of the span, pulley included. Starts from the
/// two-point solution on the ideal exit point; works for slack and taut cables.
CatenarySolution solvePulleyCable(const CablePlane& plane, double l0_m, double radius_m,
                                  const CableParameters& cable);

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_PULLEY_H
