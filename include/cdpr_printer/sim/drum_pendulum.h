// The drum hanging from B: a rigid body pivoting freely about B (a damped spherical pendulum)
// driven by B's acceleration, plus a limited, slowly varying rotation about the vertical
// (the cables twisting), which follows a seeded target within +- yaw_amplitude.
// Drum frame: origin B, z along the drum axis pointing up; the centre of mass is on the axis
// below B. Fixed-step RK4 on (attitude quaternion, body angular velocity).
#ifndef CDPR_PRINTER_SIM_DRUM_PENDULUM_H
#define CDPR_PRINTER_SIM_DRUM_PENDULUM_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/plant_config.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>

namespace cdpr_printer
{
namespace sim
{
struct DrumMassProperties
{
  double mass_kg = 1.0;
  /// Distance of the centre of mass below B along the drum axis (m).
  double com_below_pivot_m = 0.35;
  /// Moments of inertia about B: about a horizontal axis through B, and about the drum axis.
  double inertia_transverse_kg_m2 = 1.0;
  double inertia_axial_kg_m2 = 1.0;
};

/// Empty drum as a uniform solid cylinder (radius, height of the platform, top at B) plus
/// the powder as a cylinder of height m / (density pi R^2) resting on the bottom.
DrumMassProperties drumMassProperties(const core::PlatformConfig& platform, double powder_kg,
                                      double bulk_density_kg_per_m3);

class DrumPendulum
{
public:
  DrumPendulum(const DrumDynamicsConfig& config, double gravity_m_per_s2, std::uint64_t seed);

  void setMassProperties(const DrumMassProperties& properties) { mass_ = properties; }
  /// Attitude drum -> world and body-frame angular velocity.
  void reset(const Eigen::Quaterniond& attitude, const Eigen::Vector3d& angular_velocity_body);

  /// Advances from t_s to t_s + dt_s with the pivot acceleration (world frame) held constant.
  /// Non-finite input: nothing moves, returns false.
  bool step(double t_s, double dt_s, const Eigen::Vector3d& pivot_acceleration_world);

  const Eigen::Quaterniond& attitude() const { return q_; }
  Eigen::Vector3d angularVelocityWorld() const { return q_ * omega_body_; }
  /// At the end of the last step (world frame).
  const Eigen::Vector3d& angularAccelerationWorld() const { return alpha_world_; }
  /// Angle of the drum axis from the vertical (rad).
  double tilt() const;
  /// Rotation about the vertical (twist part of the attitude), rad in (-pi, pi].
  double yaw() const;
  /// The slowly varying rotation the drum follows, |yawTarget| <= yaw_amplitude.
  double yawTarget(double t_s) const;
  double yawTargetRate(double t_s) const;
  double yawTargetAcceleration(double t_s) const;

private:
  struct State
  {
    Eigen::Vector4d q;  // w, x, y, z
    Eigen::Vector3d omega;
  };
  State derivative(const State& s, double t_s, const Eigen::Vector3d& a_pivot) const;

  DrumDynamicsConfig config_;
  double gravity_;
  DrumMassProperties mass_;
  double yaw_phase_[2];
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d omega_body_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d alpha_world_ = Eigen::Vector3d::Zero();
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_DRUM_PENDULUM_H
