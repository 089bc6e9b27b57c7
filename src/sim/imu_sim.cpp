#include "cdpr_printer/sim/imu_sim.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace sim
{
namespace
{
bool finite(const DrumKinematics& k)
{
  return std::isfinite(k.time_s) && k.pose.b_world.allFinite() &&
         k.pose.drum_to_world.coeffs().allFinite() && k.b_acceleration_world.allFinite() &&
         k.angular_velocity_world.allFinite() && k.angular_acceleration_world.allFinite();
}

Eigen::Vector3d saturate(const Eigen::Vector3d& v, double range)
{
  return v.cwiseMax(-range).cwiseMin(range);
}
}  // namespace

ImuSim::ImuSim(const ImuConfig& config, double gravity_m_per_s2, std::uint64_t seed)
  : config_(config), g_(gravity_m_per_s2), rng_(seed), clock_(config.rate_hz)
{
  config_.imu_to_drum.normalize();
  for (int k = 0; k < 3; ++k)
  {
    accel_bias_[k] = GaussMarkov::randomWalk(config.accel_bias_random_walk, config.accel_bias[k]);
    gyro_bias_[k] = GaussMarkov::randomWalk(config.gyro_bias_random_walk, config.gyro_bias[k]);
  }
}

Eigen::Vector3d ImuSim::accelBias() const
{
  return Eigen::Vector3d(accel_bias_[0].value(), accel_bias_[1].value(), accel_bias_[2].value());
}

Eigen::Vector3d ImuSim::gyroBias() const
{
  return Eigen::Vector3d(gyro_bias_[0].value(), gyro_bias_[1].value(), gyro_bias_[2].value());
}

void ImuSim::ideal(const DrumKinematics& kin, Eigen::Vector3d* specific_force,
                   Eigen::Vector3d* rate) const
{
  const Eigen::Quaterniond imu_to_world = kin.pose.drum_to_world * config_.imu_to_drum;
  // Acceleration of the IMU point of the rigid drum: a_B + alpha x r + w x (w x r).
  const Eigen::Vector3d r = kin.pose.drum_to_world * config_.position_drum;
  const Eigen::Vector3d& w = kin.angular_velocity_world;
  const Eigen::Vector3d a =
      kin.b_acceleration_world + kin.angular_acceleration_world.cross(r) + w.cross(w.cross(r));
  // Specific force = a - g_vector, g_vector = (0, 0, -g): +g up at rest.
  const Eigen::Vector3d f_world = a + Eigen::Vector3d(0.0, 0.0, g_);
  *specific_force = imu_to_world.conjugate() * f_world;
  *rate = imu_to_world.conjugate() * w;
}

bool ImuSim::step(const DrumKinematics& kin, ImuSample* out)
{
  if (!finite(kin))
  {
    return false;
  }
  if (!clock_.due(kin.time_s))
  {
    return false;
  }
  if (!started_)
  {
    started_ = true;
    last_t_s_ = kin.time_s;
  }
  const double dt = kin.time_s - last_t_s_;
  last_t_s_ = kin.time_s;
  for (int k = 0; k < 3; ++k)
  {
    accel_bias_[k].step(dt, rng_);
    gyro_bias_[k].step(dt, rng_);
  }
  Eigen::Vector3d f, w;
  ideal(kin, &f, &w);
  // Discrete white noise of a continuous density sampled at rate: sigma = density*sqrt(rate).
  const double sa = config_.accel_noise_density * std::sqrt(config_.rate_hz);
  const double sg = config_.gyro_noise_density * std::sqrt(config_.rate_hz);
  Eigen::Vector3d na, ng, no;
  for (int k = 0; k < 3; ++k)
  {
    na[k] = rng_.gaussian(sa);
    ng[k] = rng_.gaussian(sg);
    no[k] = rng_.gaussian(config_.orientation_sigma_rad);
  }
  out->stamp_s = kin.time_s;
  out->linear_acceleration = saturate(f + accelBias() + na + spike_, config_.accel_range);
  out->angular_velocity = saturate(w + gyroBias() + ng, config_.gyro_range);
  spike_.setZero();
  const Eigen::Quaterniond imu_to_world = kin.pose.drum_to_world * config_.imu_to_drum;
  const double angle = no.norm();
  const Eigen::Quaterniond err = angle > 0.0
                                     ? Eigen::Quaterniond(Eigen::AngleAxisd(angle, no / angle))
                                     : Eigen::Quaterniond::Identity();
  out->orientation = (imu_to_world * err).normalized();
  out->accel_sigma = sa;
  out->gyro_sigma = sg;
  out->orientation_sigma_rad = config_.orientation_sigma_rad;
  return true;
}

}  // namespace sim
}  // namespace cdpr_printer
