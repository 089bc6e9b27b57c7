#include "cdpr_printer/estimation/slack_detector.h"

#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/core/pulley.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cdpr_printer
{
namespace estimation
{
namespace
{
constexpr double kDeg = M_PI / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double sensorAngle(double fx, double fz, double l0, const core::KinematicsModel& model)
{
  const double w = model.cable.weight_per_length_n_per_m;
  const double d = std::min(model.sensor_distance_m, l0);
  return std::atan2(-(fz - w * d), fx);
}

/// gamma at the sensor of cable `cable` with free span l0 at B; NaN when unsolvable.
double gammaForLength(const core::KinematicsModel& model, const core::CablePlane& plane, double l0)
{
  const core::CatenarySolution s =
      core::solvePulleyCable(plane, l0, model.pulley_radius_m, model.cable);
  return s.ok() ? sensorAngle(s.fx_n, s.fz_n, l0, model) : kNaN;
}

/// The cable's vibration is transverse (sensor y, z; aliased modes can land near 0 Hz), so
/// the angle comes from the axial component alone over the sensor's own mean magnitude.
double gammaMeasured(double axial_low_pass, double magnitude)
{
  return std::asin(std::max(-1.0, std::min(1.0, axial_low_pass / magnitude)));
}
}  // namespace

SlackDetectorConfig loadSlackDetectorConfig(const core::YamlReader& root)
{
  const core::YamlReader r = root.child("slack_detector");
  SlackDetectorConfig c;
  c.source = root.file();
  c.sample_rate_hz = r.inRange("sample_rate", 10.0, 10000.0, c.sample_rate_hz);
  c.low_pass_time_constant_s =
      r.inRange("low_pass_time_constant", 0.01, 10.0, c.low_pass_time_constant_s);
  c.enter_threshold_rad =
      r.inRange("enter_threshold_deg", 0.1, 45.0, c.enter_threshold_rad / kDeg) * kDeg;
  c.exit_threshold_rad =
      r.inRange("exit_threshold_deg", 0.0, 45.0, c.exit_threshold_rad / kDeg) * kDeg;
  if (!(c.exit_threshold_rad < c.enter_threshold_rad))
  {
    r.fail("exit_threshold_deg", "must be below enter_threshold_deg (the hysteresis)");
  }
  c.magnitude_time_constant_s =
      r.inRange("magnitude_time_constant", 0.1, 3600.0, c.magnitude_time_constant_s);
  c.stuck_time_s = r.inRange("stuck_time", 0.02, 60.0, c.stuck_time_s);
  c.sensor_timeout_s = r.inRange("sensor_timeout", 0.02, 60.0, c.sensor_timeout_s);
  c.settle_time_s = r.inRange("settle_time", 0.0, 60.0, c.settle_time_s);
  c.vibration_high_pass_hz = r.inRange("vibration_high_pass", 0.01, 0.45 * c.sample_rate_hz,
                                       c.vibration_high_pass_hz);
  c.max_extra_length_m = r.inRange("max_extra_length", 0.001, 5.0, c.max_extra_length_m);
  c.max_state_age_s = r.inRange("max_state_age", 0.01, 10.0, c.max_state_age_s);
  r.rejectUnknownKeys();
  return c;
}

SlackDetectorConfig loadSlackDetectorConfigFile(const std::string& path)
{
  return loadSlackDetectorConfig(core::YamlReader::fromFile(path));
}

TautCableModel tautCableModel(const core::KinematicsModel& model, const Eigen::Vector3d& b,
                              double mass_kg)
{
  TautCableModel m;
  const core::IkResult ik = core::solveIkAnywhere(model, b, mass_kg);
  if (ik.count == 0)
  {
    m.message = ik.message;
    return m;
  }
  // Each cable from the feasible triplet in which it is the most loaded relative to the
  // others (its angle barely depends on which: the sag of a 370 N cable is < 1 mrad).
  std::array<double, kNumCables> best_tension{};
  for (int s = 0; s < ik.count; ++s)
  {
    const core::TripletIkSolution& sol = ik.solutions[s];
    for (int j = 0; j < 3; ++j)
    {
      const int c = sol.taut[j];
      const core::CableState& cs = sol.cables[j];
      if (!m.known[c] || cs.tension_b_n > best_tension[c])
      {
        m.known[c] = true;
        best_tension[c] = cs.tension_b_n;
        m.gamma_t_rad[c] = cs.gamma_sensor_rad;
        m.l0_taut_m[c] = cs.l0_m;
        m.fx_n[c] = cs.fx_n;
        m.fz_n[c] = cs.fz_n;
      }
    }
  }
  m.ok = true;
  m.message = "ok";
  return m;
}

double slackExtraLength(const core::KinematicsModel& model, const Eigen::Vector3d& b, int cable,
                        double l0_taut_m, double gamma_m_rad, double max_extra_m, bool* saturated)
{
  if (saturated)
  {
    *saturated = false;
  }
  if (cable < 0 || cable >= kNumCables || !std::isfinite(gamma_m_rad) || !(l0_taut_m > 0.0) ||
      !b.allFinite())
  {
    return kNaN;
  }
  const core::CablePlane plane = core::cablePlane(model.axis_points[cable], b);
  // g(dL) = gamma(l0_taut + dL) - gamma_m decreases with dL (more slack, flatter at B).
  auto g = [&](double dl) { return gammaForLength(model, plane, l0_taut_m + dl) - gamma_m_rad; };
  double lo = 0.0, hi = max_extra_m;
  double g_lo = g(lo), g_hi = g(hi);
  if (!std::isfinite(g_lo) || !std::isfinite(g_hi))
  {
    return kNaN;
  }
  if (g_lo <= 0.0)
  {
    return 0.0;
  }
  if (g_hi >= 0.0)
  {
    if (saturated)
    {
      *saturated = true;
    }
    return max_extra_m;
  }
  // Illinois regula falsi: bracketed, superlinear; 1e-6 m is far below the sensor's noise.
  int side = 0;
  double x = lo;
  for (int it = 0; it < 60 && hi - lo > 1e-6; ++it)
  {
    x = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
    if (!(x > lo && x < hi))
    {
      x = 0.5 * (lo + hi);
    }
    const double gx = g(x);
    if (!std::isfinite(gx))
    {
      return kNaN;
    }
    if (gx > 0.0)
    {
      lo = x;
      g_lo = gx;
      if (side == -1)
      {
        g_hi *= 0.5;
      }
      side = -1;
    }
    else
    {
      hi = x;
      g_hi = gx;
      if (side == 1)
      {
        g_lo *= 0.5;
      }
      side = 1;
    }
  }
  return x;
}

SlackAnswer classifySlack(const core::KinematicsModel& model, const Eigen::Vector3d& b,
                          double mass_kg, const CableArray& gamma_m_rad, double threshold_rad,
                          double max_extra_m)
{
  SlackAnswer a;
  if (!b.allFinite() || !std::isfinite(mass_kg) || !(mass_kg > 0.0))
  {
    a.message = "pose must be finite and mass > 0";
    return a;
  }
  if (!(threshold_rad > 0.0))
  {
    a.message = "threshold must be > 0";
    return a;
  }
  const TautCableModel m = tautCableModel(model, b, mass_kg);
  if (!m.ok)
  {
    a.message = m.message;
    return a;
  }
  a.gamma_t_rad = m.gamma_t_rad;
  int best = -1;
  int measured = 0;
  for (int c = 0; c < kNumCables; ++c)
  {
    a.gamma_error_rad[c] = kNaN;
    if (!m.known[c] || !std::isfinite(gamma_m_rad[c]))
    {
      continue;
    }
    ++measured;
    a.gamma_error_rad[c] = m.gamma_t_rad[c] - gamma_m_rad[c];
    if (best < 0 || a.gamma_error_rad[c] > a.gamma_error_rad[best])
    {
      best = c;
    }
  }
  if (measured == 0)
  {
    a.message = "no measured angle";
    return a;
  }
  a.ok = true;
  a.message = "ok";
  if (best >= 0 && a.gamma_error_rad[best] > threshold_rad)
  {
    a.slack_cable = best;
    a.extra_length_m =
        slackExtraLength(model, b, best, m.l0_taut_m[best], gamma_m_rad[best], max_extra_m);
  }
  return a;
}

const char* toString(SensorStatus status)
{
  switch (status)
  {
    case SensorStatus::kNoData:
      return "no data";
    case SensorStatus::kSettling:
      return "settling";
    case SensorStatus::kOk:
      return "ok";
    case SensorStatus::kInvalid:
      return "reports invalid";
    case SensorStatus::kNonFinite:
      return "non-finite readings";
    case SensorStatus::kStuck:
      return "stuck";
    case SensorStatus::kSilent:
      return "silent";
  }
  return "unknown";
}

SlackDetector::SlackDetector(const core::KinematicsModel& model, const SlackDetectorConfig& config)
  : model_(model), config_(config)
{
  for (Sensor& s : sensors_)
  {
    s.vibration = VibrationAnalyzer(config.sample_rate_hz, config.vibration_high_pass_hz);
    s.magnitude = model.gravity_m_per_s2;
  }
  for (int c = 0; c < kNumCables; ++c)
  {
    estimate_.gamma_t_rad[c] = estimate_.gamma_m_rad[c] = estimate_.gamma_error_rad[c] = kNaN;
    estimate_.sensor_status[c] = SensorStatus::kNoData;
  }
  estimate_.extra_length_m = kNaN;
}

void SlackDetector::addSample(double stamp_s,
                              const std::array<Eigen::Vector3d, kNumCables>& specific_force,
                              const CableFlags& valid)
{
  if (!std::isfinite(stamp_s))
  {
    return;
  }
  for (int c = 0; c < kNumCables; ++c)
  {
    Sensor& s = sensors_[c];
    const Eigen::Vector3d& f = specific_force[c];
    const double dt = stamp_s - s.last_sample_s;
    s.last_sample_s = stamp_s;
    if (!valid[c] || !f.allFinite())
    {
      s.status = valid[c] ? SensorStatus::kNonFinite : SensorStatus::kInvalid;
      s.primed = false;
      s.have_raw = false;
      s.vibration.add(Eigen::Vector3d::Constant(kNaN));
      continue;
    }
    // A real accelerometer always has noise in its last bits: identical readings are stuck.
    if (s.have_raw && f == s.last_raw)
    {
      if (stamp_s - s.unchanged_since_s >= config_.stuck_time_s)
      {
        s.status = SensorStatus::kStuck;
        s.primed = false;
      }
      continue;
    }
    s.have_raw = true;
    s.unchanged_since_s = stamp_s;
    s.last_raw = f;
    if (!s.primed || !(dt > 0.0) || dt > config_.sensor_timeout_s)
    {
      s.low_pass = f;
      s.primed = true;
      s.good_since_s = stamp_s;
      s.status = SensorStatus::kSettling;
      s.vibration.add(f);
      continue;
    }
    const double a = 1.0 - std::exp(-dt / config_.low_pass_time_constant_s);
    s.low_pass += a * (f - s.low_pass);
    const double am = 1.0 - std::exp(-dt / config_.magnitude_time_constant_s);
    s.magnitude += am * (f.norm() - s.magnitude);
    s.vibration.add(f);
    s.status = stamp_s - s.good_since_s >= config_.settle_time_s ? SensorStatus::kOk
                                                                  : SensorStatus::kSettling;
  }
}

void SlackDetector::setRobotState(double stamp_s, const Eigen::Vector3d& b, double mass_kg,
                                  const CableArray& tension_n, bool valid)
{
  have_state_ = true;
  state_valid_ = valid && b.allFinite() && std::isfinite(mass_kg) && mass_kg > 0.0;
  state_stamp_s_ = stamp_s;
  b_ = b;
  mass_kg_ = mass_kg;
  tension_n_ = tension_n;
}

const SlackEstimate& SlackDetector::evaluate(double now_s)
{
  SlackEstimate& e = estimate_;
  e.stamp_s = now_s;
  const int ok_count = readSensors(now_s);

  const bool state_usable =
      have_state_ && state_valid_ && std::abs(now_s - state_stamp_s_) <= config_.max_state_age_s;
  e.extra_length_m = kNaN;
  e.extra_length_saturated = false;
  e.confident = false;
  if (!state_usable)
  {
    for (int c = 0; c < kNumCables; ++c)
    {
      e.gamma_t_rad[c] = e.gamma_error_rad[c] = kNaN;
    }
    e.source = SlackSource::kNone;
    e.slack_cable = -1;
    e.text = have_state_ ? "robot state invalid or stale: no model angle"
                         : "no robot state yet: no model angle";
    held_slack_ = -1;
    return e;
  }

  const TautCableModel m = tautCableModel(model_, b_, mass_kg_);
  int usable = 0;
  bool clear = false;
  const int candidate = slackCandidate(m, &usable, &clear);
  decide(m, candidate, clear, usable, ok_count);

  ++decisions_;
  for (int c = 0; c < kNumCables; ++c)
  {
    taut_count_[c] += (c != e.slack_cable) ? 1 : 0;
    e.taut_fraction[c] = static_cast<double>(taut_count_[c]) / decisions_;
  }
  e.evaluations = decisions_;
  return e;
}

int SlackDetector::readSensors(double now_s)
{
  SlackEstimate& e = estimate_;
  int ok_count = 0;
  for (int c = 0; c < kNumCables; ++c)
  {
    Sensor& s = sensors_[c];
    if (s.status != SensorStatus::kNoData && now_s - s.last_sample_s > config_.sensor_timeout_s)
    {
      s.status = SensorStatus::kSilent;
      s.primed = false;
    }
    e.sensor_status[c] = s.status;
    e.sensor_ok[c] = s.status == SensorStatus::kOk;
    e.gamma_m_rad[c] = e.sensor_ok[c] ? gammaMeasured(s.low_pass.x(), s.magnitude) : kNaN;
    e.vibration[c] = s.vibration.features();
    ok_count += e.sensor_ok[c] ? 1 : 0;
  }
  return ok_count;
}

int SlackDetector::slackCandidate(const TautCableModel& m, int* usable_out, bool* clear_out)
{
  SlackEstimate& e = estimate_;
  int best = -1;
  for (int c = 0; c < kNumCables; ++c)
  {
    e.gamma_t_rad[c] = m.known[c] ? m.gamma_t_rad[c] : kNaN;
    e.gamma_error_rad[c] = kNaN;
    if (!m.known[c] || !e.sensor_ok[c])
    {
      continue;
    }
    e.gamma_error_rad[c] = e.gamma_t_rad[c] - e.gamma_m_rad[c];
    if (best < 0 || e.gamma_error_rad[c] > e.gamma_error_rad[best])
    {
      best = c;
    }
  }
  int usable = 0;
  for (int c = 0; c < kNumCables; ++c)
  {
    usable += (m.known[c] && e.sensor_ok[c]) ? 1 : 0;
  }

  // Hysteresis: a cable becomes slack above the enter threshold, and stays slack until it
  // falls below the exit threshold or another cable rises above both.
  const double err_best = best >= 0 ? e.gamma_error_rad[best] : -1.0;
  const bool held_ok = held_slack_ >= 0 && e.sensor_ok[held_slack_] && m.known[held_slack_];
  const double err_held = held_ok ? e.gamma_error_rad[held_slack_] : -1.0;
  int candidate = -1;
  bool clear = false;  // decided by a reading above the enter threshold
  if (best >= 0 && err_best > config_.enter_threshold_rad && (!held_ok || err_best > err_held))
  {
    candidate = best;
    clear = true;
  }
  else if (held_ok && err_held > config_.exit_threshold_rad)
  {
    candidate = held_slack_;
    clear = err_held > config_.enter_threshold_rad;
  }
  *usable_out = usable;
  *clear_out = clear;
  return candidate;
}

void SlackDetector::decide(const TautCableModel& m, int candidate, bool clear, int usable,
                           int ok_count)
{
  SlackEstimate& e = estimate_;
  if (m.ok && usable == kNumCables)
  {
    e.source = SlackSource::kAccelerometers;
    e.slack_cable = candidate;
    e.confident = true;
    e.text = candidate >= 0 ? "slack cable from the accelerometers"
                            : "all four cables look taut (accelerometers)";
  }
  else if (m.ok && candidate >= 0 && clear)
  {
    // One slack cable at a time: a working sensor that clearly sees it settles the question.
    e.source = SlackSource::kAccelerometers;
    e.slack_cable = candidate;
    e.confident = true;
    e.text = "slack cable from the accelerometers (some sensors failed)";
  }
  else
  {
    // The sensors cannot tell: the least loaded cable of the robot state, not confident.
    int least = 0;
    for (int c = 1; c < kNumCables; ++c)
    {
      if (tension_n_[c] < tension_n_[least])
      {
        least = c;
      }
    }
    e.source = SlackSource::kFk;
    e.slack_cable = std::isfinite(tension_n_[least]) ? least : -1;
    e.text = ok_count < kNumCables
                 ? "cable sensor failed: slack cable from the FK forces (least loaded)"
                 : "no taut-cable model for some cable: slack cable from the FK forces";
  }
  held_slack_ = e.source == SlackSource::kAccelerometers ? e.slack_cable : -1;

  if (e.source == SlackSource::kAccelerometers)
  {
    e.extra_length_m =
        e.slack_cable >= 0
            ? slackExtraLength(model_, b_, e.slack_cable, m.l0_taut_m[e.slack_cable],
                               e.gamma_m_rad[e.slack_cable], config_.max_extra_length_m,
                               &e.extra_length_saturated)
            : 0.0;
    if (!std::isfinite(e.extra_length_m))
    {
      e.confident = false;
      e.text = "slack cable from the accelerometers, extra length not solvable";
    }
  }
}

}  // namespace estimation
}  // namespace cdpr_printer
