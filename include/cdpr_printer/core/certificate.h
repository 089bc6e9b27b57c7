// Kantorovich certificate of an FK solution (ROS-free, allocation-free).
//
// Scaled unknowns y = D^-1 x (D = 1 for B in metres; fx in units of itself, fz in units of
// the cable's tension)
// and scaled residuals G = S F (cable rows in metres, equilibrium rows / (M g / 2)). In the
// infinity norm, with
//   beta0 >= |G'(y0)^-1|,  eta >= |G'(y0)^-1 G(y0)|,
//   K >= sup over the box |y - y0| <= 2 eta of max_i sum_jk |d2 G_i / dy_j dy_k|
// (a Lipschitz constant of G' there), h = beta0 K eta <= 1/2 proves that exactly one root
// lies in the box of radius t* = (1 - sqrt(1 - 2h)) / (beta0 K) around y0.
//
// What is rigorous: eta and K are computed with Boost.Interval (outward rounding; the only
// transcendental function, asinh in the residual, is widened by 8 ulp beyond libm's
// documented 2-ulp error); beta0 bounds the inverse through a computed inverse R with
// |I - R J| <= delta (floating-point product error bounded a priori), beta0 = |R|/(1-delta),
// times a 1 % safety factor for the rounding of J's own entries (not enclosed).
#ifndef CDPR_PRINTER_CORE_CERTIFICATE_H
#define CDPR_PRINTER_CORE_CERTIFICATE_H

#include "cdpr_printer/core/kinematics.h"

namespace cdpr_printer
{
namespace core
{
struct KantorovichCertificate
{
  bool certified = false;
  /// Static string, never null: why it was refused, or "certified".
  const char* message = "not computed";
  double beta0 = 0.0;
  double eta = 0.0;
  double lipschitz = 0.0;  // K
  double h = 0.0;          // beta0 K eta
  /// Radius of the box holding the unique root, in scaled units.
  double radius_scaled = 0.0;
  /// The same box in physical units: on B (m), and on the largest force (N).
  double radius_m = 0.0;
  double radius_n = 0.0;
};

/// Certifies that an FK root (11 equations: 4 cables + equilibrium) lies near `state` for
/// the free-span lengths `l0_m` and the load. Does not iterate: a point that is not a root
/// is refused.
KantorovichCertificate certifyFk(const KinematicsModel& model, const CableArray& l0_m,
                                 double mass_kg, const RobotState& state);

/// The K of the certificate over the box |y - y0|_inf <= radius_scaled around `state`
/// (scaling of fkScaling): an upper bound of max_i sum_jk |d2 G_i / dy_j dy_k| there, hence a
/// Lipschitz constant of G'. +inf when the box leaves the domain. Exposed for tests.
double fkLipschitzBound(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                        const RobotState& state, double radius_scaled);

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_CERTIFICATE_H
