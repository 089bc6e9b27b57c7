// Simulated drum IMU (MPU-9250 / BNO055 class): accelerometer = specific force in
// the IMU frame including gravity, gyroscope, both with a bias random walk and
// white noise; a fused orientation with its own noise.
#ifndef CDPR_PRINTER_SIM_IMU_SIM_H
#define CDPR_PRINTER_SIM_IMU_SIM_H

#include "cdpr_printer/sim/gauss_markov.h"
#include "cdpr_printer/sim/noise.h"
#include "cdpr_printer/sim/sample_clock.h"
#include "cdpr_printer/sim/sensor_types.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>

namespace cdpr_printer
{
namespace sim
{
struct ImuConfig
{
  double rate_hz = 100.0;
  /// IMU centre in the drum frame and rotation IMU -> drum.
  Eigen::Vector3d position_drum = Eigen::Vector3d(0.0, 0.0, -0.05);
  Eigen::Quaterniond imu_to_drum = Eigen::Quaterniond::Identity();
  /// White noise densities (MPU-9250: 300 ug/sqrt(Hz), 0.01 deg/s/sqrt(Hz)).
  double accel_noise_density = 2.94e-3;  // m/s^2/sqrt(Hz)
  double gyro_noise_density = 1.75e-4;   // rad/s/sqrt(Hz)
  /// Bias random walks.
  double accel_bias_random_walk = 1.0e-4;  // m/s^3/sqrt(Hz)
  double gyro_bias_random_walk = 2.0e-5;   // rad/s^2/sqrt(Hz)
  /// Bias at start (IMU frame).
  Eigen::Vector3d accel_bias = Eigen::Vector3d(0.03, -0.02, 0.05);
  Eigen::Vector3d gyro_bias = Eigen::Vector3d(0.002, -0.001, 0.0015);
  /// Full scales (+-16 g, +-2000 deg/s): readings saturate.
  double accel_range = 156.9;
  double gyro_range = 34.9;
  /// Fused orientation noise (BNO055: ~1 deg), per axis.
  double orientation_sigma_rad = 0.0175;
};

class ImuSim
{
public:
  ImuSim(const ImuConfig& config, double gravity_m_per_s2, std::uint64_t seed);
  /// Samples when kin.time_s reaches the next sample time (rate_hz); returns true and
  /// fills *out then. Non-finite inputs give no sample (false). No allocation.
  bool step(const DrumKinematics& kin, ImuSample* out);
  /// Exact (noise- and bias-free) specific force and rate in the IMU frame.
  void ideal(const DrumKinematics& kin, Eigen::Vector3d* specific_force,
             Eigen::Vector3d* rate) const;
  Eigen::Vector3d accelBias() const;
  Eigen::Vector3d gyroBias() const;
  /// Fault injection: adds `spike` (IMU frame, m/s^2) to the next sample's acceleration.
  void injectAccelSpike(const Eigen::Vector3d& spike) { spike_ = spike; }

private:
  ImuConfig config_;
  double g_;
  NoiseRng rng_;
  std::array<GaussMarkov, 3> accel_bias_, gyro_bias_;
  SampleClock clock_;
  double last_t_s_ = 0.0;
  bool started_ = false;
  Eigen::Vector3d spike_ = Eigen::Vector3d::Zero();
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_IMU_SIM_H
