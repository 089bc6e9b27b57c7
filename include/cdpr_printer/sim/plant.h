// The simulated machine, stepped by its user (winch_sim node, headless closed loop, tests):
// four winches with irregular coiling, the quasi-static chain equilibrium of B, the drum as a
// damped pendulum below B, and the powder. ROS-free, no wall time, deterministic for a seed.
//
// Per step: valve -> powder mass; motor angles -> pay-outs (winch_drum.h) -> equilibrium of B
// (equilibrium.h, warm-started, every `equilibrium_every_n_steps` steps) -> B's velocity and
// acceleration by filtered finite differences -> drum pendulum driven by that acceleration.
#ifndef CDPR_PRINTER_SIM_PLANT_H
#define CDPR_PRINTER_SIM_PLANT_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/drum_pendulum.h"
#include "cdpr_printer/sim/equilibrium.h"
#include "cdpr_printer/sim/plant_config.h"
#include "cdpr_printer/sim/sensor_types.h"
#include "cdpr_printer/sim/winch_drum.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>

namespace cdpr_printer
{
namespace sim
{
struct PlantStepStatus
{
  /// False: bad input (nothing advanced) or the equilibrium failed even after sub-stepping
  /// (previous pose and cable states kept).
  bool ok = true;
  /// Static string, never null.
  const char* message = "ok";
  EquilibriumStatus equilibrium = EquilibriumStatus::kOk;
  /// Whether the equilibrium was solved in this step.
  bool solved = false;
  /// A winch ran past its empty or full drum (pay-out clamped).
  bool payout_clamped = false;
  /// 0: the equilibrium was solved directly. n > 0: it failed, and was recovered from the
  /// last equilibrium by splitting this step's pay-out change into n increments.
  int substeps = 0;
};

class Plant
{
public:
  Plant(const core::Geometry& geometry, const PlantConfig& config);

  /// Starts at the equilibrium at pose `b`, the drum hanging still and vertical: the three
  /// other cables are taut (their free spans found by Newton on this plant's own
  /// equilibrium), cable `slack_cable` gets its chord |U B| plus `slack_extra_m`. Each winch
  /// is referenced so that the current pay-out corresponds to `motor_angles_rad` (the drives'
  /// initial positions). Time restarts at 0. Fails (kInvalidInput/kNotConverged) if that
  /// triplet cannot hold B.
  EquilibriumResult resetAtPose(const Eigen::Vector3d& b, int slack_cable, double slack_extra_m,
                                const CableArray& motor_angles_rad);

  /// Advances by dt_s (> 0, <= 1 s). motor_angles_rad: absolute motor shaft angles from the
  /// drives (positive pays out). valve_opening in [0, 1] (clamped; NaN -> rejected).
  PlantStepStatus step(double dt_s, const CableArray& motor_angles_rad, double valve_opening);

  /// Refills the drum to the platform's powder capacity / to mass_kg (clamped to capacity).
  void refill();
  void refill(double mass_kg);

  // --- true state --------------------------------------------------------------------------
  double time() const { return time_s_; }
  const Eigen::Vector3d& position() const { return b_; }
  const Eigen::Vector3d& velocity() const { return v_; }
  /// Drum frame (origin B, z along the drum axis, up) to world.
  const Eigen::Quaterniond& drumAttitude() const { return pendulum_.attitude(); }
  Eigen::Vector3d angularVelocityWorld() const { return pendulum_.angularVelocityWorld(); }
  double drumTilt() const { return pendulum_.tilt(); }

  /// Per cable (0-based, geometry order).
  double freeLength(int i) const { return solver_.cable(i).free_length_m; }
  double payout(int i) const { return payout_m_[i]; }
  double effectiveDrumRadius(int i) const { return winches_[i].effectiveRadius(motor_rad_[i]); }
  double tensionAtB(int i) const { return solver_.cable(i).tension_at_b_n; }
  bool slack(int i) const { return solver_.cable(i).slack; }
  /// Index of the cable with the lowest tension at B.
  int slackestCable() const;
  const CableState& cable(int i) const { return solver_.cable(i); }
  /// Chain shape: nodes from B (0) to U (segments()).
  const CableChain& chain(int i) const { return solver_.chain(i); }
  const WinchDrum& winch(int i) const { return winches_[i]; }
  const CableArray& motorAngles() const { return motor_rad_; }

  double powderMass() const { return powder_kg_; }
  /// Empty drum + powder: the load of the equilibrium.
  double loadMass() const { return geometry_.platform.empty_mass_kg + powder_kg_; }
  double valveOpening() const { return valve_opening_; }

  /// What the drum sensors need (sensor_types.h): pose, B motion, drum rates, the cables at
  /// the accelerometers (platform.cable_sensor_distance from B).
  void fillDrumKinematics(DrumKinematics* out) const;

  const EquilibriumResult& lastEquilibrium() const { return last_equilibrium_; }
  const PlantConfig& config() const { return config_; }

private:
  EquilibriumResult finishReset(const EquilibriumResult& result,
                                const CableArray& motor_angles_rad);
  void updateMassProperties();
  /// After a failed solve: from the last equilibrium to the current pay-outs in increments.
  /// On failure the solver is left at the last equilibrium.
  EquilibriumResult recoverEquilibrium(int* substeps);

  core::Geometry geometry_;
  PlantConfig config_;
  EquilibriumSolver solver_;
  std::array<WinchDrum, kNumCables> winches_;
  DrumPendulum pendulum_;
  EquilibriumResult last_equilibrium_;

  double time_s_ = 0.0;
  long step_count_ = 0;
  double since_solve_s_ = 0.0;
  CableArray motor_rad_{};
  CableArray payout_m_{};
  // Pay-outs of the last converged equilibrium (pose b_), and B's last move (warm start).
  CableArray solved_payout_m_{};
  Eigen::Vector3d last_displacement_ = Eigen::Vector3d::Zero();
  double last_solve_interval_s_ = 0.0;
  double powder_kg_ = 0.0;
  double valve_opening_ = 0.0;
  Eigen::Vector3d b_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d a_ = Eigen::Vector3d::Zero();
  bool initialised_ = false;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_PLANT_H
