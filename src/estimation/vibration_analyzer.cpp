#include "cdpr_printer/estimation/vibration_analyzer.h"

#include <cmath>

namespace cdpr_printer
{
namespace estimation
{
VibrationAnalyzer::VibrationAnalyzer(double sample_rate_hz, double high_pass_hz)
  : rate_hz_(sample_rate_hz > 0.0 ? sample_rate_hz : 100.0)
{
  const double fc = (high_pass_hz > 0.0 && high_pass_hz < 0.5 * rate_hz_) ? high_pass_hz : 2.0;
  // Exact discretisation of a first-order low-pass.
  alpha_ = 1.0 - std::exp(-2.0 * M_PI * fc / rate_hz_);
}

void VibrationAnalyzer::reset()
{
  primed_ = false;
  count_ = 0;
  sum_sq_ = 0.0;
  features_ = VibrationFeatures();
}

void VibrationAnalyzer::add(const Eigen::Vector3d& f)
{
  if (!f.allFinite())
  {
    primed_ = false;
    count_ = 0;
    sum_sq_ = 0.0;
    return;
  }
  if (!primed_)
  {
    low_pass_ = f;
    primed_ = true;
    return;
  }
  low_pass_ += alpha_ * (f - low_pass_);
  const Eigen::Vector3d hp = f - low_pass_;
  y_[count_] = hp.y();
  z_[count_] = hp.z();
  sum_sq_ += hp.squaredNorm();
  if (++count_ == kVibrationWindow)
  {
    analyse();
    count_ = 0;
    sum_sq_ = 0.0;
  }
}

void VibrationAnalyzer::analyse()
{
  features_.rms_m_s2 = std::sqrt(sum_sq_ / kVibrationWindow);
  // Hann-windowed DFT of both transverse axes, power summed; bins 1 .. N/2.
  constexpr int n = kVibrationWindow;
  struct Tables
  {
    std::array<double, n> cos, sin, hann;
    Tables()
    {
      for (int i = 0; i < n; ++i)
      {
        cos[i] = std::cos(2.0 * M_PI * i / n);
        sin[i] = std::sin(2.0 * M_PI * i / n);
        hann[i] = 0.5 - 0.5 * std::cos(2.0 * M_PI * i / (n - 1));
      }
    }
  };
  static const Tables t;
  std::array<double, n> wy, wz;
  for (int i = 0; i < n; ++i)
  {
    wy[i] = y_[i] * t.hann[i];
    wz[i] = z_[i] * t.hann[i];
  }
  std::array<double, n / 2 + 1> power{};
  for (int k = 1; k <= n / 2; ++k)
  {
    double yr = 0.0, yi = 0.0, zr = 0.0, zi = 0.0;
    for (int i = 0; i < n; ++i)
    {
      const int m = (k * i) % n;
      yr += wy[i] * t.cos[m];
      yi -= wy[i] * t.sin[m];
      zr += wz[i] * t.cos[m];
      zi -= wz[i] * t.sin[m];
    }
    power[k] = yr * yr + yi * yi + zr * zr + zi * zi;
  }
  int best = 1;
  for (int k = 2; k <= n / 2; ++k)
  {
    if (power[k] > power[best])
    {
      best = k;
    }
  }
  // Parabolic interpolation of the log power around the peak.
  double offset = 0.0;
  if (best > 1 && best < n / 2 && power[best] > 0.0)
  {
    const double a = std::log(power[best - 1] + 1e-300);
    const double b = std::log(power[best]);
    const double c = std::log(power[best + 1] + 1e-300);
    const double d = a - 2.0 * b + c;
    if (d < 0.0)
    {
      offset = 0.5 * (a - c) / d;
    }
  }
  features_.dominant_frequency_hz = (best + offset) * rate_hz_ / n;
  ++features_.windows;
}

}  // namespace estimation
}  // namespace cdpr_printer
