// Static equilibrium of B with the four chain cables (cable_chain.h) and the point load M g:
// the total potential energy  E(B) = sum_i E_i(B) + M g z_B  (E_i: minimum energy of chain i
// with its ends at U_i and B) is minimised over B with NLopt's L-BFGS, with the analytic
// gradient dE/dB = sum_i F_i + M g e_z (F_i: force applied to cable i at B), warm-started
// from the previous solution, then polished by Newton steps on the net force with a
// finite-difference stiffness (L-BFGS stalls at ~1e-4 N, where the energy decrease of a step
// is lost in the ~1e-13 J rounding of the chain energies; the force is smooth to ~1e-10 N).
// A warm solve (the plant's next step) first tries those Newton steps alone, with the
// stiffness of the last solution, and minimises only if they do not reach the polish target.
// This code shares nothing with the controller's Irvine/Newton
// kinematics; it only follows the conventions of DESIGN.md ("Kinematics conventions").
//
// Pulley: cable i arrives vertically up the swivel axis, wraps over the wheel (centre C at
// horizontal distance r from A_i in the vertical plane through A_i and B) and leaves at
// U = C + r (cos a, sin a); a = atan2(Fx, w L0 - Fz), the direction of the pulley reaction on
// the chain. U depends on the solution, so the minimisation is repeated with U updated from
// the last solution until U moves less than the tolerance (a fixed point that contracts by
// ~r / L0 per round: 1-2 rounds warm, 2-4 cold).
//
// Pay-out mode: the winch fixes the unstrained cable P from A0 to B; how much of it is in the
// free span (L0) and how much on the pulley side (vertical run + wrap, L_nf) follows from the
// tension. That split is NOT an outer iteration (it is a stiff coupled fixed point, very slow
// and unstable when four cables are taut): each energy evaluation finds it exactly per cable,
// as the minimum over L0 of E_chain(L0) + E_nf(P - L0). The pulley side is a cable on a fixed
// path whose material slides freely (frictionless wheel): at equilibrium its "chemical
// potential" mu = dE/dL (= -T - T^2 / 2 EA + w z, uniform along the cable) equals the free
// span's dE_chain/dL0 (cable_chain.h), i.e. the tension is continuous over the pulley.
// E(B) then is the true potential energy of the whole cable from A0 to B, and its gradient is
// still sum F_i + M g e_z.
#ifndef CDPR_PRINTER_SIM_EQUILIBRIUM_H
#define CDPR_PRINTER_SIM_EQUILIBRIUM_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/cable_chain.h"
#include "cdpr_printer/sim/plant_config.h"

#include <Eigen/Core>
#include <Eigen/Dense>

#include <array>

namespace cdpr_printer
{
namespace sim
{
constexpr int kNumCables = core::kNumCables;
using CableArray = std::array<double, kNumCables>;

enum class EquilibriumStatus
{
  kOk,
  /// NLopt or the pulley iteration stopped before the tolerances; the result is the best
  /// point found (see residual_force_n).
  kNotConverged,
  /// NaN / non-positive lengths / mass: nothing was changed.
  kInvalidInput,
};

struct EquilibriumResult
{
  EquilibriumStatus status = EquilibriumStatus::kInvalidInput;
  /// Static string, never null.
  const char* message = "not solved";
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  /// |sum_i F_i + M g e_z| at the solution (N).
  double residual_force_n = 0.0;
  int pulley_iterations = 0;
  int evaluations = 0;
  bool ok() const { return status == EquilibriumStatus::kOk; }
};

/// Everything known about one cable at the last equilibrium.
struct CableState
{
  /// Unstrained free span U..B (m).
  double free_length_m = 0.0;
  /// Total unstrained cable from the winch point A0 to B: free span + wrap + vertical run.
  double payout_m = 0.0;
  /// (Fx, Fz) applied to the cable at B in its plane (kinematics conventions).
  Eigen::Vector2d force_plane = Eigen::Vector2d::Zero();
  /// Same force in the world frame.
  Eigen::Vector3d force_world = Eigen::Vector3d::Zero();
  double tension_at_b_n = 0.0;
  double tension_at_u_n = 0.0;
  /// Exit angle alpha, pulley exit point U, azimuth beta of B seen from the swivel axis.
  double exit_angle_rad = 0.0;
  Eigen::Vector3d exit_point = Eigen::Vector3d::Zero();
  double azimuth_rad = 0.0;
  /// Tension at B below ChainConfig::slack_tension_threshold_n.
  bool slack = false;
};

class EquilibriumSolver
{
public:
  EquilibriumSolver(const core::Geometry& geometry, const ChainConfig& config);
  ~EquilibriumSolver();
  EquilibriumSolver(const EquilibriumSolver&) = delete;
  EquilibriumSolver& operator=(const EquilibriumSolver&) = delete;

  /// Equilibrium for given unstrained free spans L0 (the quantity of the kinematics).
  EquilibriumResult solveFreeSpans(const CableArray& free_length_m, double load_mass_kg,
                                   const Eigen::Vector3d& guess);
  /// Equilibrium for given pay-outs (unstrained cable from A0 to B, what the winches set).
  EquilibriumResult solvePayouts(const CableArray& payout_m, double load_mass_kg,
                                 const Eigen::Vector3d& guess);

  /// Unstrained cable between A0 and U for an exit angle and the tension at U: the wrap
  /// r (pi - alpha) and the vertical run |A - A0|, both stretched by the tension.
  double nonFreeLength(int cable, double exit_angle_rad, double tension_at_u_n) const;

  /// Pulley exit point of `cable` for B at `b` and exit angle alpha (kinematics conventions);
  /// `azimuth` (optional) receives beta.
  Eigen::Vector3d exitPoint(int cable, const Eigen::Vector3d& b, double alpha,
                            double* azimuth) const;

  /// Forget every warm start (the next solve starts from the guess and straight cables).
  void resetWarmStart();

  const CableState& cable(int i) const { return cables_[i]; }
  const CableChain& chain(int i) const { return chains_[i]; }
  const Eigen::Vector3d& pose() const { return pose_; }
  const core::Geometry& geometry() const { return geometry_; }

private:
  enum class Mode
  {
    kFreeSpan,
    kPayout
  };
  EquilibriumResult solve(Mode mode, const CableArray& lengths, double load_mass_kg,
                          const Eigen::Vector3d& guess);
  // The steps of solve(): exit angles to start from (straight cables, or the last solution,
  // extrapolated in the pay-out mode); the pulley sides fixed for one round (false: a
  // pay-out too short for them); B settled with the pulley sides fixed (Newton on the last
  // stiffness first when try_newton_first, else or then L-BFGS and Newton; false when a
  // chain failed); the exit angles taken from the chains, returning how far U moved (m).
  void startExitAngles(Mode mode, const Eigen::Vector3d& b);
  bool fixPulleySides(Mode mode, const Eigen::Vector3d& b, const CableArray& lengths);
  bool settle(bool try_newton_first, Eigen::Vector3d* b, Eigen::Vector3d* grad,
              Eigen::Matrix3d* stiffness, bool* have_stiffness);
  double followExitAngles(const Eigen::Vector3d& b);
  /// Pulley side of `cable` (vertical run + wrap of length wrap_m, U at u_above_a_m above A)
  /// for a chemical potential mu measured with heights from A: unstrained length,
  /// d length / d mu and the complementary energy Phi (energy = Phi + mu * length).
  struct NonFree
  {
    double length_m;
    double dlength_dmu;
    double phi_j;
  };
  NonFree nonFree(int cable, double wrap_m, double u_above_a_m, double mu) const;
  /// Chains solved at b; net force sum F_i + M g e_z (the energy gradient). False when a
  /// chain failed.
  bool netForce(const Eigen::Vector3d& b, Eigen::Vector3d* force);
  /// Newton steps on the net force from b (stiffness by finite differences unless given);
  /// each step is kept only if it lowers |force|. Leaves the chains at the returned b.
  bool polish(Eigen::Vector3d* b, Eigen::Vector3d* force, Eigen::Matrix3d* stiffness,
              bool* have_stiffness, double target_n);
  // Pay-out mode, inside energy(): free span and pulley side of cable i sharing its pay-out.
  bool solvePayoutSplit(int i, const Eigen::Vector3d& b, double* energy_j);
  static double energyCallback(unsigned n, const double* x, double* grad, void* data);
  double energy(const Eigen::Vector3d& b, Eigen::Vector3d* grad);
  void updateCableStates();

  core::Geometry geometry_;
  ChainConfig config_;
  std::array<CableChain, kNumCables> chains_;
  std::array<CableState, kNumCables> cables_;
  std::array<double, kNumCables> vertical_run_m_;
  // Values held fixed during one NLopt minimisation.
  std::array<Eigen::Vector3d, kNumCables> u_fixed_;
  CableArray l0_fixed_;
  double load_weight_n_ = 0.0;
  double reference_height_m_ = 0.0;
  int evaluations_ = 0;
  bool chain_failed_ = false;
  bool have_solution_ = false;
  std::array<double, kNumCables> alpha_;
  std::array<double, kNumCables> tension_u_;
  // Exit angles of the solve before the last one, and whether to extrapolate from them.
  std::array<double, kNumCables> alpha_before_{};
  bool extrapolate_alpha_ = false;
  // Stiffness d(net force)/dB of the last solution: warm solves start with Newton steps on
  // it (B moves ~0.3 mm per plant step, the stiffness hardly changes) and only minimise
  // when they do not converge.
  Eigen::Matrix3d last_stiffness_ = Eigen::Matrix3d::Zero();
  bool have_last_stiffness_ = false;
  // Pay-out mode: pay-outs, pulley-side chemical potential per cable (heights from A_i; the
  // warm start of the split), wrap length and height of U above A_i during one minimisation.
  Mode mode_ = Mode::kFreeSpan;
  CableArray payout_fixed_{};
  CableArray mu_{};
  CableArray wrap_fixed_{};
  CableArray u_above_a_fixed_{};
  Eigen::Vector3d pose_ = Eigen::Vector3d::Zero();
  void* opt_ = nullptr;  // nlopt_opt, created once
};

const char* toString(EquilibriumStatus status);

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_EQUILIBRIUM_H
