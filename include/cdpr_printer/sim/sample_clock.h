// When a simulated sensor with its own rate samples, driven by the simulation's steps.
#ifndef CDPR_PRINTER_SIM_SAMPLE_CLOCK_H
#define CDPR_PRINTER_SIM_SAMPLE_CLOCK_H

namespace cdpr_printer
{
namespace sim
{
/// Sample times of a sensor with its own rate, driven by the simulation's steps: the first
/// call samples, then one sample per period (a late step samples once and re-phases).
class SampleClock
{
public:
  explicit SampleClock(double rate_hz = 100.0) : period_s_(1.0 / rate_hz) {}
  bool due(double t_s)
  {
    if (!started_)
    {
      started_ = true;
      next_s_ = t_s;
    }
    // 1 ns tolerance: step times are sums of 10 ms and carry rounding.
    if (t_s + 1e-9 < next_s_)
    {
      return false;
    }
    next_s_ += period_s_;
    if (next_s_ <= t_s + 1e-9)
    {
      next_s_ = t_s + period_s_;
    }
    return true;
  }

private:
  double period_s_;
  double next_s_ = 0.0;
  bool started_ = false;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_SAMPLE_CLOCK_H
