// Irvine's elastic catenary of one cable span (ROS-free, allocation-free).
//
// Plane coordinates (x horizontal away from the near end, z up), near end at s = 0,
// far end B at s = L0 (unstrained arc length). (fx, fz) is the force applied TO THE
// CABLE at its far end: fx > 0, fz < 0 for a cable pulled down at B. With w = weight per
// unstrained length and EA the axial stiffness, V(s) = fz - w (L0 - s), T(s) = |(fx, V)|:
//   x(s) = fx s / EA + (fx / w) [asinh(V(s)/fx) - asinh(V(0)/fx)]
//   z(s) = ((fz - w L0) s + w s^2 / 2) / EA + (T(s) - T(0)) / w
// Everything is written without the 1/w cancellation, so w = 0 (straight elastic bar) and
// tiny w are exact limits, not special cases.
#ifndef CDPR_PRINTER_CORE_CATENARY_H
#define CDPR_PRINTER_CORE_CATENARY_H

#include <Eigen/Core>

namespace cdpr_printer
{
namespace core
{
struct CableParameters
{
  /// E * cross-section (N). Must be > 0.
  double axial_stiffness_n;
  /// Weight per unstrained length, mu * g (N/m). Must be >= 0.
  double weight_per_length_n_per_m;
};

/// Derivatives of the far end (x, z) of a span.
struct CatenaryJacobian
{
  /// d(x, z) / d(fx, fz); symmetric.
  Eigen::Matrix2d d_force;
  /// d(x, z) / d L0 at fixed (fx, fz).
  Eigen::Vector2d d_length;
};

/// Point at unstrained arc length s in [0, L0] (relative to the near end). Requires fx > 0.
Eigen::Vector2d catenaryPoint(double fx_n, double fz_n, double l0_m, double s_m,
                              const CableParameters& cable);

/// Far end (s = L0) relative to the near end; fills `jacobian` when non-null.
Eigen::Vector2d catenaryEnd(double fx_n, double fz_n, double l0_m, const CableParameters& cable,
                            CatenaryJacobian* jacobian = nullptr);

/// Angle of the cable tangent with the horizontal at arc length s (direction of increasing
/// s): atan2(V(s), fx).
double catenaryTangentAngle(double fx_n, double fz_n, double l0_m, double s_m,
                            const CableParameters& cable);

enum class CatenaryStatus
{
  kOk,
  kInvalidInput,
  kNoConvergence
};

struct CatenarySolution
{
  CatenaryStatus status = CatenaryStatus::kInvalidInput;
  /// Static string, never null.
  const char* message = "";
  double fx_n = 0.0;
  double fz_n = 0.0;
  int iterations = 0;
  bool ok() const { return status == CatenaryStatus::kOk; }
};

/// Two-point problem: far end at (span_x, span_z) from the near end (span_x > 0), unstrained
/// length L0 > 0 -> (fx, fz). Works without a guess from strongly slack (L0 = 1.3 chord and
/// more) to stretched (L0 < chord). Relative tolerance ~1e-13 on the end point.
CatenarySolution solveCatenaryTwoPoint(double span_x_m, double span_z_m, double l0_m,
                                       const CableParameters& cable);

/// The guess-free starting point used above.
Eigen::Vector2d catenaryInitialGuess(double span_x_m, double span_z_m, double l0_m,
                                     const CableParameters& cable);

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_CATENARY_H
