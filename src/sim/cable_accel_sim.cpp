#include "cdpr_printer/sim/cable_accel_sim.h"

#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace sim
{
bool cableSensorFrame(const Eigen::Vector3d& tangent_world, double roll_rad,
                      Eigen::Matrix3d* sensor_to_world)
{
  const double n = tangent_world.norm();
  if (!std::isfinite(n) || n < 1e-9)
  {
    return false;
  }
  const Eigen::Vector3d x = tangent_world / n;
  // Horizontal normal to the cable; a vertical cable falls back to world y.
  Eigen::Vector3d y0 = Eigen::Vector3d::UnitZ().cross(x);
  if (y0.norm() < 1e-9)
  {
    y0 = Eigen::Vector3d::UnitY();
  }
  y0.normalize();
  const Eigen::Vector3d z0 = x.cross(y0);
  const Eigen::Vector3d y = std::cos(roll_rad) * y0 + std::sin(roll_rad) * z0;
  const Eigen::Vector3d z = x.cross(y);
  sensor_to_world->col(0) = x;
  sensor_to_world->col(1) = y;
  sensor_to_world->col(2) = z;
  return true;
}

CableAccelSim::CableAccelSim(const CableAccelConfig& config, const core::Geometry& geometry,
                             std::uint64_t seed)
  : config_(config)
  , g_(geometry.gravity_m_per_s2)
  , mu_(geometry.cable.linear_density_kg_per_m)
  , sensor_distance_m_(geometry.platform.cable_sensor_distance_m)
  , rng_(seed)
  , clock_(config.rate_hz)
{
  for (int c = 0; c < core::kNumCables; ++c)
  {
    for (int a = 0; a < 3; ++a)
    {
      bias_[a][c] = rng_.gaussian(config.bias_sigma);
    }
    for (int m = 0; m < kCableModes; ++m)
    {
      phase_[c][m][0] = rng_.uniform(0.0, 2.0 * M_PI);
      phase_[c][m][1] = rng_.uniform(0.0, 2.0 * M_PI);
    }
    modulation_[c] =
        GaussMarkov(config.vibration_modulation_sigma, config.vibration_modulation_tau_s, 0.0);
  }
}

double CableAccelSim::naturalFrequency(int n, double tension_n, double length_m) const
{
  if (!(tension_n > 0.0) || !(length_m > 0.0))
  {
    return 0.0;
  }
  return n / (2.0 * length_m) * std::sqrt(tension_n / mu_);
}

bool CableAccelSim::step(const DrumKinematics& kin, CableAccelSample* out)
{
  if (!std::isfinite(kin.time_s) || !clock_.due(kin.time_s))
  {
    return false;
  }
  const double dt = started_ ? kin.time_s - last_t_s_ : 0.0;
  started_ = true;
  last_t_s_ = kin.time_s;
  const double sigma = config_.noise_density * std::sqrt(config_.rate_hz);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out->stamp_s = kin.time_s;
  // The sensors sit 20 cm from B: their rigid-body acceleration is B's (the cable's own
  // transverse motion is the vibration term).
  const Eigen::Vector3d a_b =
      kin.b_acceleration_world.allFinite() ? kin.b_acceleration_world : Eigen::Vector3d::Zero();
  const Eigen::Vector3d f_world = a_b + Eigen::Vector3d(0.0, 0.0, g_);
  for (int c = 0; c < core::kNumCables; ++c)
  {
    const CableSensorState& cs = kin.cables[c];
    const double mod = std::max(0.0, 1.0 + modulation_[c].step(dt, rng_));
    // Noise drawn for every cable every sample: the random stream never depends on faults.
    const Eigen::Vector3d noise(rng_.gaussian(sigma), rng_.gaussian(sigma), rng_.gaussian(sigma));
    Eigen::Matrix3d r;
    if (failed_[c] || !cableSensorFrame(cs.tangent_world, config_.roll_deg[c] * M_PI / 180.0, &r))
    {
      out->valid[c] = false;
      out->specific_force[c] = Eigen::Vector3d::Constant(nan);
      continue;
    }
    Eigen::Vector3d f = r.transpose() * f_world;
    const double length = std::isfinite(cs.free_length_m) ? cs.free_length_m : 0.0;
    const double tension = std::isfinite(cs.tension_n) ? cs.tension_n : 0.0;
    for (int m = 0; m < kCableModes; ++m)
    {
      const int n = m + 1;
      const double fn = naturalFrequency(n, tension, length);
      if (!(fn > 0.0) || length <= sensor_distance_m_)
      {
        continue;
      }
      // Mode shape sin(n pi s / L) at the sensor, acceleration (2 pi f)^2 * displacement,
      // attenuated by the on-chip low-pass; sampled (so modes above Nyquist alias).
      const double omega = 2.0 * M_PI * fn;
      const double shape = std::sin(n * M_PI * sensor_distance_m_ / length);
      const double lp = 1.0 / std::sqrt(1.0 + std::pow(fn / config_.low_pass_hz, 2));
      const double amp = mod * config_.vibration_amplitude_m / n * shape * omega * omega * lp;
      for (int d = 0; d < 2; ++d)
      {
        phase_[c][m][d] = std::fmod(phase_[c][m][d] + omega * dt, 2.0 * M_PI);
        f[1 + d] += amp * std::sin(phase_[c][m][d]);
      }
    }
    out->specific_force[c] = f + Eigen::Vector3d(bias_[0][c], bias_[1][c], bias_[2][c]) + noise;
    out->valid[c] = true;
  }
  return true;
}

}  // namespace sim
}  // namespace cdpr_printer
