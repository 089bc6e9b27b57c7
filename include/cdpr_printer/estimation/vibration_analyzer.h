// Vibration features of one cable accelerometer, for wear monitoring: the high-pass part of
// the specific force (what is left after a first-order low-pass), its RMS and its dominant
// frequency over fixed windows. The DFT runs once per full window over a fixed buffer, so a
// sample costs a few operations and nothing is allocated. ROS-free.
#ifndef CDPR_PRINTER_ESTIMATION_VIBRATION_ANALYZER_H
#define CDPR_PRINTER_ESTIMATION_VIBRATION_ANALYZER_H

#include <Eigen/Core>

#include <array>

namespace cdpr_printer
{
namespace estimation
{
/// Samples per analysis window (1.28 s at 100 Hz: 0.78 Hz bins).
constexpr int kVibrationWindow = 128;

struct VibrationFeatures
{
  /// RMS of the high-pass specific force over the last complete window (m/s^2).
  double rms_m_s2 = 0.0;
  /// Frequency of the largest spectral peak of its transverse part (Hz), 0 before the first
  /// window. Cable modes above the Nyquist frequency appear aliased, as the sensor samples them.
  double dominant_frequency_hz = 0.0;
  /// Complete windows analysed so far.
  long windows = 0;
};

class VibrationAnalyzer
{
public:
  /// high_pass_hz: the low-pass whose residual is the vibration (> 0, < rate / 2).
  VibrationAnalyzer(double sample_rate_hz = 100.0, double high_pass_hz = 2.0);

  /// One sample of the specific force in the sensor frame (x along the cable). Non-finite
  /// samples restart the window (a gap would fake a spectrum).
  void add(const Eigen::Vector3d& specific_force);
  void reset();
  const VibrationFeatures& features() const { return features_; }

private:
  void analyse();

  double rate_hz_;
  double alpha_;
  bool primed_ = false;
  Eigen::Vector3d low_pass_ = Eigen::Vector3d::Zero();
  int count_ = 0;
  double sum_sq_ = 0.0;
  // Transverse (y, z) high-pass components of the window.
  std::array<double, kVibrationWindow> y_{};
  std::array<double, kVibrationWindow> z_{};
  VibrationFeatures features_;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_VIBRATION_ANALYZER_H
