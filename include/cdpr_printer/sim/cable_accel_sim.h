// The 4 accelerometers clipped on the cables near B: they measure the specific
// force in a frame attached along the cable (so the cable's inclination through
// gravity), plus the transverse vibration of the cable at its natural frequencies
// f_n = n / (2 L) sqrt(T / mu), plus noise and bias.
#ifndef CDPR_PRINTER_SIM_CABLE_ACCEL_SIM_H
#define CDPR_PRINTER_SIM_CABLE_ACCEL_SIM_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/gauss_markov.h"
#include "cdpr_printer/sim/noise.h"
#include "cdpr_printer/sim/sample_clock.h"
#include "cdpr_printer/sim/sensor_types.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>

namespace cdpr_printer
{
namespace sim
{
constexpr int kCableModes = 4;

struct CableAccelConfig
{
  double rate_hz = 100.0;
  /// MPU-6050 class: 400 ug/sqrt(Hz).
  double noise_density = 3.9e-3;  // m/s^2/sqrt(Hz)
  /// Constant bias per axis drawn once from N(0, sigma) (m/s^2).
  double bias_sigma = 0.05;
  /// Transverse displacement amplitude of mode 1 at its antinode (m); mode n: /n.
  double vibration_amplitude_m = 5e-5;
  /// The excitation varies slowly (Gauss-Markov on the amplitude factor, mean 1).
  double vibration_modulation_sigma = 0.3;
  double vibration_modulation_tau_s = 5.0;
  /// On-chip low-pass (first order) cut-off (Hz).
  double low_pass_hz = 44.0;
  /// Mounting roll of each sensor about the cable (deg): sensor y is the horizontal normal
  /// to the cable rotated by this angle about the cable.
  std::array<double, core::kNumCables> roll_deg = {0.0, 0.0, 0.0, 0.0};
};

/// Sensor frame (x along the cable towards the pulley, y, z) in the world, or false for a
/// degenerate tangent.
bool cableSensorFrame(const Eigen::Vector3d& tangent_world, double roll_rad,
                      Eigen::Matrix3d* sensor_to_world);

class CableAccelSim
{
public:
  CableAccelSim(const CableAccelConfig& config, const core::Geometry& geometry, std::uint64_t seed);
  /// Samples at rate_hz (true when *out was filled). A cable with a non-finite or zero
  /// tangent, or marked failed, gets valid = false and a NaN reading.
  bool step(const DrumKinematics& kin, CableAccelSample* out);
  /// Natural frequency of mode n (1-based) for a tension and length (Hz).
  double naturalFrequency(int n, double tension_n, double length_m) const;
  /// Fault injection: a failed sensor stops answering (valid = false).
  void setFailed(int cable, bool failed) { failed_[cable] = failed; }

private:
  CableAccelConfig config_;
  double g_, mu_, sensor_distance_m_;
  NoiseRng rng_;
  SampleClock clock_;
  bool started_ = false;
  double last_t_s_ = 0.0;
  std::array<std::array<double, core::kNumCables>, 3> bias_;
  /// Phases of each mode in the two transverse directions.
  std::array<std::array<std::array<double, 2>, kCableModes>, core::kNumCables> phase_;
  std::array<GaussMarkov, core::kNumCables> modulation_;
  std::array<bool, core::kNumCables> failed_ = {false, false, false, false};
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_CABLE_ACCEL_SIM_H
