// One cable of the plant as a chain of N elastic, tension-only segments (lumped weights at the
// nodes) hanging between the pulley exit U and B. This is the simulator's own cable model,
// independent of the controller's Irvine catenary: it converges to it as N grows.
//
// With the two end points fixed, the chain's potential energy (elastic + gravity) is minimised
// over the interior nodes EXACTLY through its convex dual: for a force F applied to the cable
// at B, node equilibrium gives the tension vector of segment j (counted from B) as
//   G_j = -F + w (j + 1/2) l e_z        (l = L0 / N, w = weight per unstrained length),
// and the segment is straight with length l (1 + |G_j| / EA) (tension-only: a segment never
// carries compression; it is stretched whenever |G_j| > 0). F is the minimiser of the convex
// complementary energy
//   Psi(F) = sum_j l (|G_j| + |G_j|^2 / (2 EA)) + F . (U - B),
// whose gradient is (U - B) - span(F): at the minimum the chain closes on U. Psi is strictly
// convex, so a damped Newton iteration converges from any start, slack or taut. The minimum
// potential energy of the chain and its gradient with respect to B (which is F, by the
// envelope theorem) feed the NLopt minimisation over B (equilibrium.h).
#ifndef CDPR_PRINTER_SIM_CABLE_CHAIN_H
#define CDPR_PRINTER_SIM_CABLE_CHAIN_H

#include "cdpr_printer/sim/plant_config.h"

#include <Eigen/Core>


namespace cdpr_printer
{
namespace sim
{
/// Position and unit tangent of the cable at some unstrained arc length from B.
struct CablePoint
{
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  /// Unit tangent, world frame, pointing from B towards the pulley (direction of the tension).
  Eigen::Vector3d tangent = Eigen::Vector3d::UnitZ();
  double tension_n = 0.0;
};

/// Equilibrium shape of one chain between U and B.
class CableChain
{
public:
  CableChain() = default;
  CableChain(double axial_stiffness_n, double weight_per_length_n_per_m, int segments);

  void setSegments(int segments);
  int segments() const { return segments_; }

  /// Solves the chain of unstrained length `free_length_m` from `u` (pulley exit) to `b`.
  /// `fallback_plane_dir` (horizontal unit) is used when B is vertically below U.
  /// Warm-starts from the previous solution moved to first order to the new ends and length
  /// (then from the previous solution itself, then cold). Returns false on bad input or no
  /// convergence (the previous solution is then kept only if the input was bad).
  /// `reference_height_m` only shifts the gravity energy by a constant (heights measured from
  /// it), which keeps energy differences exact to rounding in the outer minimisation.
  bool solve(const Eigen::Vector3d& u, const Eigen::Vector3d& b, double free_length_m,
             const Eigen::Vector3d& fallback_plane_dir, double reference_height_m = 0.0);

  /// Forget the warm start (next solve starts from a straight-line estimate).
  void resetWarmStart() { have_solution_ = false; }

  /// (Fx, Fz) applied to the cable at B, in the cable plane: Fx along the horizontal from U
  /// towards B (away from the pulley axis), Fz up. Fz < 0 for a taut cable.
  const Eigen::Vector2d& forcePlane() const { return force_; }
  /// Same force in the world frame (this is also d(energy)/dB).
  Eigen::Vector3d forceWorld() const { return force_.x() * plane_dir_ + force_.y() * kUp(); }
  double tensionAtB() const { return force_.norm(); }
  /// Tension where the cable leaves the pulley (whole-chain force balance).
  double tensionAtU() const;
  /// Exit angle alpha of the kinematics conventions: the tangent at U, perpendicular to CU,
  /// is the direction of the pulley's reaction on the chain, alpha = atan2(Fx, w L0 - Fz).
  double exitAngle() const;
  /// Minimum potential energy of the chain (elastic + weight of its nodes, heights from the
  /// reference height of the last solve), J.
  double energy() const { return energy_j_; }
  /// Derivatives of energy() with respect to the unstrained length, the ends fixed and the
  /// chain re-equilibrated: dE/dL0 (J/m), the "chemical potential" of cable material added
  /// at the U end (-T_U - T_U^2 / 2 EA + w z_U in the continuum limit), and d2E/dL0^2 (N/m,
  /// > 0: a longer cable pulls less). By the envelope theorem on Psi:
  ///   dE/dL0 = w z_U - dPsi/dL0,  d2E/dL0^2 = -Psi_LL + Psi_FL' Psi_FF^-1 Psi_FL.
  /// The pay-out mode of the equilibrium uses them to share a pay-out between the free span
  /// and the pulley side exactly (equilibrium.h).
  void lengthDerivatives(double* first_j_per_m, double* second_n_per_m) const;
  /// Closure error |span(F) - (U - B)| of the last solve (m).
  double residual() const { return residual_m_; }

  /// Node k (k = 0 at B, k = segments() at U), world frame. Summed from B on each call
  /// (O(k)): the equilibrium itself never needs the nodes.
  Eigen::Vector3d node(int k) const;
  /// Horizontal unit vector from U towards B (the cable plane).
  const Eigen::Vector3d& planeDirection() const { return plane_dir_; }
  double freeLength() const { return free_length_m_; }
  /// Stretched length of the chain (m).
  double stretchedLength() const;

  /// Point at unstrained arc length s from B (clamped to [0, L0]): position interpolated on
  /// the chain, tangent and tension from the segment force balance at s.
  CablePoint pointAt(double s_from_b_m) const;

private:
  static Eigen::Vector3d kUp() { return Eigen::Vector3d::UnitZ(); }
  // Everything one pass over the segments gives at a force F: Psi, its gradient
  // (-closure residual) and Hessian Psi_FF, and what solve() keeps of the accepted point
  // (elastic energy, node heights, the derivatives with respect to L0).
  struct DualEval
  {
    double psi = 0.0;
    // Sum of the magnitudes of Psi's terms (for rounding-aware comparisons).
    double scale = 0.0;
    Eigen::Vector2d grad = Eigen::Vector2d::Zero();
    Eigen::Matrix2d hess = Eigen::Matrix2d::Zero();
    double elastic_j = 0.0;
    // sum over the interior nodes (weight 1) and U (weight 1/2) of the height above B.
    double weighted_rise_m = 0.0;
    double psi_l = 0.0;
    double psi_ll = 0.0;
    Eigen::Vector2d psi_fl = Eigen::Vector2d::Zero();
  };
  void dual(const Eigen::Vector2d& f, const Eigen::Vector2d& d, DualEval* out) const;
  Eigen::Vector2d coldStart(const Eigen::Vector2d& d) const;
  // Damped Newton on Psi from *f_io; true when the chain closes. *eval: the last point.
  bool newton(const Eigen::Vector2d& d, Eigen::Vector2d* f_io, DualEval* eval) const;

  double ea_n_ = 1.0;
  double w_n_per_m_ = 0.0;
  int segments_ = 20;
  double free_length_m_ = 0.0;
  bool have_solution_ = false;
  Eigen::Vector2d force_ = Eigen::Vector2d::Zero();
  Eigen::Vector3d plane_dir_ = Eigen::Vector3d::UnitX();
  double energy_j_ = 0.0;
  // Height of U above the reference height of the last solve (m).
  double u_height_rel_m_ = 0.0;
  double residual_m_ = 0.0;
  // Of the last solve: plane coordinates of U - B, Psi_FF and Psi_FL (the first-order
  // prediction of the next solve's force), dE/dL0 and d2E/dL0^2.
  Eigen::Vector2d d_plane_ = Eigen::Vector2d::Zero();
  Eigen::Matrix2d psi_ff_ = Eigen::Matrix2d::Identity();
  Eigen::Vector2d psi_fl_ = Eigen::Vector2d::Zero();
  double d_energy_dl0_ = 0.0;
  double d2_energy_dl0_ = 0.0;
  // B of the last solve (node 0).
  Eigen::Vector3d b_ = Eigen::Vector3d::Zero();
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_CABLE_CHAIN_H
