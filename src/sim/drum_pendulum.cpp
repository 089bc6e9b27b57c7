#include "cdpr_printer/sim/drum_pendulum.h"

#include "cdpr_printer/sim/split_mix64.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace sim
{
namespace
{
// Ratio of the second yaw component's period to the first (incommensurate: no repetition).
constexpr double kYawSecondPeriodRatio = 0.2917;
constexpr double kYawWeights[2] = {0.7, 0.3};

Eigen::Quaterniond toQuaternion(const Eigen::Vector4d& v)
{
  return Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
}
}  // namespace

DrumMassProperties drumMassProperties(const core::PlatformConfig& platform, double powder_kg,
                                      double bulk_density_kg_per_m3)
{
  const double r = platform.drum_radius_m;
  const double h = platform.drum_height_m;
  const double me = platform.empty_mass_kg;
  const double mp = std::max(powder_kg, 0.0);
  const double hp = std::min(mp / (bulk_density_kg_per_m3 * M_PI * r * r), h);
  const double de = 0.5 * h;       // empty drum's centre below B
  const double dp = h - 0.5 * hp;  // powder column's centre below B
  DrumMassProperties p;
  p.mass_kg = me + mp;
  p.com_below_pivot_m = (me * de + mp * dp) / p.mass_kg;
  p.inertia_transverse_kg_m2 = me * ((3.0 * r * r + h * h) / 12.0 + de * de) +
                               mp * ((3.0 * r * r + hp * hp) / 12.0 + dp * dp);
  p.inertia_axial_kg_m2 = 0.5 * p.mass_kg * r * r;
  return p;
}

DrumPendulum::DrumPendulum(const DrumDynamicsConfig& config, double gravity_m_per_s2,
                           std::uint64_t seed)
  : config_(config), gravity_(gravity_m_per_s2)
{
  SplitMix64 rng(seed ^ 0xD1B54A32D192ED03ULL);
  yaw_phase_[0] = 2.0 * M_PI * rng.uniform();
  yaw_phase_[1] = 2.0 * M_PI * rng.uniform();
}

void DrumPendulum::reset(const Eigen::Quaterniond& attitude,
                         const Eigen::Vector3d& angular_velocity_body)
{
  q_ = attitude.normalized();
  omega_body_ = angular_velocity_body;
  alpha_world_.setZero();
}

double DrumPendulum::yawTarget(double t_s) const
{
  const double w0 = 2.0 * M_PI / config_.yaw_period_s;
  const double w1 = w0 / kYawSecondPeriodRatio;
  return config_.yaw_amplitude_rad * (kYawWeights[0] * std::sin(w0 * t_s + yaw_phase_[0]) +
                                      kYawWeights[1] * std::sin(w1 * t_s + yaw_phase_[1]));
}

double DrumPendulum::yawTargetRate(double t_s) const
{
  const double w0 = 2.0 * M_PI / config_.yaw_period_s;
  const double w1 = w0 / kYawSecondPeriodRatio;
  return config_.yaw_amplitude_rad * (kYawWeights[0] * w0 * std::cos(w0 * t_s + yaw_phase_[0]) +
                                      kYawWeights[1] * w1 * std::cos(w1 * t_s + yaw_phase_[1]));
}

double DrumPendulum::yawTargetAcceleration(double t_s) const
{
  const double w0 = 2.0 * M_PI / config_.yaw_period_s;
  const double w1 = w0 / kYawSecondPeriodRatio;
  return -config_.yaw_amplitude_rad *
         (kYawWeights[0] * w0 * w0 * std::sin(w0 * t_s + yaw_phase_[0]) +
          kYawWeights[1] * w1 * w1 * std::sin(w1 * t_s + yaw_phase_[1]));
}

double DrumPendulum::tilt() const
{
  const Eigen::Vector3d axis = q_ * Eigen::Vector3d::UnitZ();
  return std::acos(std::min(std::max(axis.z(), -1.0), 1.0));
}

double DrumPendulum::yaw() const
{
  // Swing-twist decomposition about the vertical.
  return std::remainder(2.0 * std::atan2(q_.z(), q_.w()), 2.0 * M_PI);
}

DrumPendulum::State DrumPendulum::derivative(const State& s, double t_s,
                                             const Eigen::Vector3d& a_pivot) const
{
  const Eigen::Quaterniond q = toQuaternion(s.q).normalized();
  const Eigen::Matrix3d rot = q.toRotationMatrix();
  const Eigen::Vector3d omega_world = rot * s.omega;

  // Gravity and the pivot's acceleration act at the centre of mass (d'Alembert).
  const Eigen::Vector3d r_com = rot * Eigen::Vector3d(0.0, 0.0, -mass_.com_below_pivot_m);
  const Eigen::Vector3d g_eff = Eigen::Vector3d(0.0, 0.0, -gravity_) - a_pivot;
  Eigen::Vector3d torque = r_com.cross(mass_.mass_kg * g_eff);

  // Swing damping (air, cable bending): a damping ratio of the small oscillation.
  const double it = mass_.inertia_transverse_kg_m2;
  const double c = 2.0 * config_.swing_damping_ratio *
                   std::sqrt(mass_.mass_kg * gravity_ * mass_.com_below_pivot_m * it);
  const Eigen::Vector3d horizontal(omega_world.x(), omega_world.y(), 0.0);
  torque -= c * horizontal;

  // Rotation about the vertical: the slow yaw target with its feed-forward, plus critically
  // damped correction (stays within the amplitude once on the target).
  const double wn = 1.0 / config_.yaw_response_time_s;
  const double yaw = std::remainder(2.0 * std::atan2(s.q[3], s.q[0]), 2.0 * M_PI);
  const double yaw_error = std::remainder(yawTarget(t_s) - yaw, 2.0 * M_PI);
  torque.z() += mass_.inertia_axial_kg_m2 * (yawTargetAcceleration(t_s) + wn * wn * yaw_error +
                                             2.0 * wn * (yawTargetRate(t_s) - omega_world.z()));

  const Eigen::Vector3d tau_body = rot.transpose() * torque;
  const Eigen::Vector3d inertia(it, it, mass_.inertia_axial_kg_m2);
  const Eigen::Vector3d l_body = inertia.cwiseProduct(s.omega);
  State d;
  d.omega = (tau_body - s.omega.cross(l_body)).cwiseQuotient(inertia);
  // q_dot = 1/2 q (x) (0, omega_body)
  const Eigen::Quaterniond qd = q * Eigen::Quaterniond(0.0, s.omega.x(), s.omega.y(), s.omega.z());
  d.q = 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
  return d;
}

bool DrumPendulum::step(double t_s, double dt_s, const Eigen::Vector3d& pivot_acceleration_world)
{
  if (!std::isfinite(t_s) || !(dt_s > 0.0) || !std::isfinite(dt_s) ||
      !pivot_acceleration_world.allFinite())
  {
    return false;
  }
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / config_.integrator_step_s - 1e-9)));
  const double h = dt_s / n;
  State s{Eigen::Vector4d(q_.w(), q_.x(), q_.y(), q_.z()), omega_body_};
  auto add = [](const State& a, const State& k, double f) {
    return State{a.q + f * k.q, a.omega + f * k.omega};
  };
  double t = t_s;
  for (int i = 0; i < n; ++i)
  {
    const State k1 = derivative(s, t, pivot_acceleration_world);
    const State k2 = derivative(add(s, k1, 0.5 * h), t + 0.5 * h, pivot_acceleration_world);
    const State k3 = derivative(add(s, k2, 0.5 * h), t + 0.5 * h, pivot_acceleration_world);
    const State k4 = derivative(add(s, k3, h), t + h, pivot_acceleration_world);
    s.q += (h / 6.0) * (k1.q + 2.0 * k2.q + 2.0 * k3.q + k4.q);
    s.omega += (h / 6.0) * (k1.omega + 2.0 * k2.omega + 2.0 * k3.omega + k4.omega);
    s.q.normalize();
    t += h;
  }
  q_ = toQuaternion(s.q);
  omega_body_ = s.omega;
  alpha_world_ = q_ * derivative(s, t, pivot_acceleration_world).omega;
  return true;
}

}  // namespace sim
}  // namespace cdpr_printer
