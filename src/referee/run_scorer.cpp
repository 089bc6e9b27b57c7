#include "cdpr_printer/referee/run_scorer.h"

#include "cdpr_printer/core/angles.h"
#include "cdpr_printer/core/ik.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cdpr_printer
{
namespace referee
{
namespace
{
constexpr double kTruthHistoryS = 10.0;
constexpr double kMaxSlackExtraM = 0.3;
constexpr double kSpeedWindowS = 1.0;

}  // namespace

RunScorer::RunScorer(const core::KinematicsModel& model, const control::Trajectory& trajectory,
                     double speed_m_s, const ScoreGoals& goals)
  : model_(model)
  , trajectory_(trajectory)
  , speed_m_s_(speed_m_s)
  , goals_(goals)
  , tracker_(trajectory, 0.15)
{
}

void RunScorer::setPrinting(bool printing, bool full_speed)
{
  if (printing && !tracker_started_ && !truth_.empty())
  {
    // The first layer starts at the curve's start point: arc length 0.
    tracker_.reset(0.0);
    tracker_.update(truth_.back().b_m.head<2>());
    last_track_s_ = tracker_.unwrappedS_m();
    tracker_started_ = true;
  }
  printing_ = printing;
  full_speed_ = full_speed;
}

void RunScorer::addTruth(const TruthSample& truth)
{
  if (truth.stamp_s <= last_truth_s_)
  {
    return;  // a repeat (or out of order): pair each stamp once
  }
  const double dt = last_truth_s_ >= 0.0 ? truth.stamp_s - last_truth_s_ : 0.0;
  last_truth_s_ = truth.stamp_s;
  truth_.push_back(truth);
  while (truth_.size() > 2 && truth_.back().stamp_s - truth_.front().stamp_s > kTruthHistoryS)
  {
    truth_.pop_front();
  }
  if (deposited_start_kg_ < 0.0)
  {
    deposited_start_kg_ = truth.deposited_kg;
  }
  deposited_kg_ = truth.deposited_kg - deposited_start_kg_;
  if (!tracker_started_)
  {
    return;
  }
  // The tracker follows true B at every sample (it must not lose its branch while paused).
  tracker_.update(truth.b_m.head<2>());
  const double ds = tracker_.unwrappedS_m() - last_track_s_;
  last_track_s_ = tracker_.unwrappedS_m();
  if (!printing_)
  {
    return;
  }
  const double error = tracker_.lateralError_m();
  if (std::abs(error) > tracking_.maxAbs())
  {
    worst_at_s_m_ = tracker_.s_m();
    worst_at_xy_ = truth.b_m.head<2>();
  }
  tracking_.add(error);
  if (layer_ >= 1)
  {
    if (layer_tracking_.size() < static_cast<std::size_t>(layer_))
    {
      layer_tracking_.resize(static_cast<std::size_t>(layer_));  // once per layer
    }
    layer_tracking_[static_cast<std::size_t>(layer_ - 1)].add(error);
  }
  if (full_speed_ && dt > 0.0 && dt < 0.1)
  {
    printed_distance_m_ += ds;
    printed_time_s_ += dt;
    window_distance_m_ += ds;
    window_time_s_ += dt;
    if (window_time_s_ >= kSpeedWindowS)
    {
      speed_windows_.add(window_distance_m_ / window_time_s_);
      window_distance_m_ = 0.0;
      window_time_s_ = 0.0;
    }
  }
}

bool RunScorer::truthAt(double stamp_s, TruthSample* out) const
{
  if (truth_.size() < 2 || stamp_s < truth_.front().stamp_s || stamp_s > truth_.back().stamp_s)
  {
    return false;
  }
  for (std::size_t i = truth_.size() - 1; i > 0; --i)
  {
    const TruthSample& a = truth_[i - 1];
    const TruthSample& b = truth_[i];
    if (stamp_s >= a.stamp_s && stamp_s <= b.stamp_s)
    {
      const double span = b.stamp_s - a.stamp_s;
      const double w = span > 0.0 ? (stamp_s - a.stamp_s) / span : 0.0;
      *out = w < 0.5 ? a : b;
      out->stamp_s = stamp_s;
      out->b_m = (1.0 - w) * a.b_m + w * b.b_m;
      out->yaw_rad = a.yaw_rad + w * core::wrapAngle(b.yaw_rad - a.yaw_rad);
      return true;
    }
  }
  return false;
}

double RunScorer::slackExtra(const TruthSample& truth) const
{
  const int k = truth.slack_cable;
  if (k < 0 || k >= core::kNumCables)
  {
    return std::nan("");
  }
  const core::IkResult ik = core::solveIk(model_, truth.b_m, truth.load_mass_kg);
  for (int n = 0; n < ik.count; ++n)
  {
    for (int j = 0; j < 3; ++j)
    {
      if (ik.solutions[n].taut[j] == k)
      {
        return truth.free_length_m[k] - ik.solutions[n].cables[j].l0_m;
      }
    }
  }
  return std::nan("");
}

void RunScorer::addEstimate(const EstimateSample& e)
{
  ++states_;
  certified_ += e.fk_certified ? 1 : 0;
  fk_time_us_.add(e.fk_time_us);
  fk_cpu_time_us_.add(e.fk_cpu_time_us);
  fk_quantiles_us_.add(e.fk_time_us);
  if (!e.valid)
  {
    ++invalid_;
    return;
  }
  TruthSample truth;
  if (!truthAt(e.stamp_s, &truth))
  {
    return;
  }
  const Eigen::Vector3d error = e.b_m - truth.b_m;
  if (error.norm() > estimate_error_.maxAbs())
  {
    estimate_worst_t_s_ = e.stamp_s;
    estimate_worst_m_ = error;
  }
  estimate_error_.add(error.norm());
  for (int i = 0; i < core::kNumCables; ++i)
  {
    radius_error_.add(e.drum_radius_m[i] - truth.drum_radius_m[i]);
  }
  const double extra = slackExtra(truth);
  // Beyond 0.3 m the IK's taut length comes from another branch of the triplet (no cable of
  // this machine hangs that slack while printing): not a length of the slack cable.
  if (std::isfinite(extra) && printing_ && std::abs(extra) <= kMaxSlackExtraM)
  {
    slack_extra_.add(extra);
  }
  if (std::isfinite(extra) && extra >= goals_.slack_min_extra_m)
  {
    ++slack_checked_;
    slack_right_ += e.slack_cable == truth.slack_cable ? 1 : 0;
  }
}

void RunScorer::addLidarFix(double stamp_s, double x_m, double y_m, double yaw_rad)
{
  TruthSample truth;
  if (truthAt(stamp_s, &truth))
  {
    const double error = std::hypot(x_m - truth.b_m.x(), y_m - truth.b_m.y());
    localisation_worst_t_s_ = error > localisation_.maxAbs() ? stamp_s : localisation_worst_t_s_;
    localisation_.add(error);
    yaw_error_.add(core::wrapAngle(yaw_rad - truth.yaw_rad));
  }
}

void RunScorer::addHeightFix(double stamp_s, double z_m)
{
  TruthSample truth;
  if (truthAt(stamp_s, &truth))
  {
    const double error = z_m - truth.b_m.z();
    height_worst_t_s_ = std::abs(error) > height_.maxAbs() ? stamp_s : height_worst_t_s_;
    height_.add(error);
  }
}

void RunScorer::addStop(const std::string& reason) { ++stops_[reason]; }

void RunScorer::setLayers(int printed, int requested)
{
  layers_printed_ = printed;
  layers_requested_ = requested;
}

core::RunningStatistics RunScorer::layerTracking(int layer) const
{
  return layer >= 1 && static_cast<std::size_t>(layer) <= layer_tracking_.size()
             ? layer_tracking_[static_cast<std::size_t>(layer - 1)]
             : core::RunningStatistics();
}

double RunScorer::meanSpeed_m_s() const
{
  return printed_time_s_ > 0.0 ? printed_distance_m_ / printed_time_s_ : 0.0;
}

bool RunScorer::passed() const { return missedGoals().empty(); }

std::vector<std::string> RunScorer::missedGoals() const
{
  std::vector<std::string> missed;
  char text[160];
  auto miss = [&](bool ok, const char* format, double value, double goal)
  {
    if (!ok)
    {
      std::snprintf(text, sizeof(text), format, value, goal);
      missed.emplace_back(text);
    }
  };
  if (tracking_.count() == 0)
  {
    missed.emplace_back("tracking: nothing printed");
  }
  else
  {
    miss(std::abs(tracking_.mean()) <= goals_.tracking_mean_m, "tracking mean %.2f mm (|mean| <= %.0f mm)",
         1e3 * tracking_.mean(), 1e3 * goals_.tracking_mean_m);
    miss(tracking_.maxAbs() <= goals_.tracking_max_m, "tracking max %.2f mm (<= %.0f mm)",
         1e3 * tracking_.maxAbs(), 1e3 * goals_.tracking_max_m);
    const double speed = meanSpeed_m_s();
    miss(std::abs(speed - speed_m_s_) <= goals_.speed_tolerance * speed_m_s_,
         "speed %+.2f %% off (within %.1f %%)", 100.0 * (speed - speed_m_s_) / speed_m_s_,
         100.0 * goals_.speed_tolerance);
  }
  miss(estimate_error_.maxAbs() <= goals_.estimate_max_m, "B estimate max %.2f mm (<= %.0f mm)",
       1e3 * estimate_error_.maxAbs(), 1e3 * goals_.estimate_max_m);
  miss(slackRate() >= goals_.slack_rate, "slack cable identified %.2f %% (>= %.0f %%)",
       100.0 * slackRate(), 100.0 * goals_.slack_rate);
  miss(localisation_.rms() <= goals_.localisation_rms_m, "lidar fix RMS %.2f mm (<= %.0f mm)",
       1e3 * localisation_.rms(), 1e3 * goals_.localisation_rms_m);
  miss(localisation_.maxAbs() <= goals_.localisation_max_m, "lidar fix max %.2f mm (<= %.0f mm)",
       1e3 * localisation_.maxAbs(), 1e3 * goals_.localisation_max_m);
  miss(height_.maxAbs() <= goals_.height_max_m, "height fix max %.2f mm (<= %.0f mm)",
       1e3 * height_.maxAbs(), 1e3 * goals_.height_max_m);
  if (layers_printed_ < layers_requested_)
  {
    missed.push_back("layers printed " + std::to_string(layers_printed_) + " of " +
                     std::to_string(layers_requested_));
  }
  return missed;
}

std::vector<std::pair<std::string, double>> RunScorer::values() const
{
  const double speed = printed_time_s_ > 0.0 ? printed_distance_m_ / printed_time_s_ : 0.0;
  return {{"tracking_mean_m", tracking_.mean()},
          {"tracking_std_m", tracking_.stddev()},
          {"tracking_max_m", tracking_.maxAbs()},
          {"tracking_max_at_s_m", worst_at_s_m_},
          {"speed_mean_m_s", speed},
          {"speed_std_m_s", speed_windows_.stddev()},
          {"layers_printed", double(layers_printed_)},
          {"powder_laid_kg", deposited_kg_},
          {"slack_identified_fraction", slackRate()},
          {"estimate_error_mean_m", estimate_error_.mean()},
          {"estimate_error_max_m", estimate_error_.maxAbs()},
          {"localisation_rms_m", localisation_.rms()},
          {"localisation_max_m", localisation_.maxAbs()},
          {"yaw_error_max_rad", yaw_error_.maxAbs()},
          {"height_error_max_m", height_.maxAbs()},
          {"drum_radius_error_rms_m", radius_error_.rms()},
          {"fk_time_mean_us", fk_time_us_.mean()},
          {"fk_time_max_us", fk_time_us_.maxAbs()},
          {"fk_cpu_time_mean_us", fk_cpu_time_us_.mean()},
          {"fk_cpu_time_max_us", fk_cpu_time_us_.maxAbs()},
          {"passed", passed() ? 1.0 : 0.0}};
}

std::string RunScorer::summary(double sim_s, double wall_s) const
{
  const double speed = printed_time_s_ > 0.0 ? printed_distance_m_ / printed_time_s_ : 0.0;
  std::string out;
  char line[256];
  auto add = [&](const char* format, auto... args)
  {
    std::snprintf(line, sizeof(line), format, args...);
    out += line;
    out += '\n';
  };
  add("simulated time              %9.1f s in %.1f s of wall clock (%.1fx)", sim_s, wall_s,
      wall_s > 0.0 ? sim_s / wall_s : 0.0);
  add("layers printed              %9d of %d (curve %.2f m)", layers_printed_, layers_requested_,
      trajectory_.length_m());
  if (tracking_.count() == 0)
  {
    add("distance B-curve (truth)    nothing printed (no true B while printing)");
  }
  else
  {
    add("distance B-curve (truth)    %9.2f mm mean, %.2f mm std, %.2f mm max at s = %.2f m "
        "(%.2f, %.2f)",
        1e3 * tracking_.mean(), 1e3 * tracking_.stddev(), 1e3 * tracking_.maxAbs(), worst_at_s_m_,
        worst_at_xy_.x(), worst_at_xy_.y());
  }
  if (printed_time_s_ > 0.0)
  {
    add("speed along the curve       %9.3f cm/s mean (%+.2f %%), %.3f cm/s std over 1 s",
        100.0 * speed, speed_m_s_ > 0 ? 100.0 * (speed - speed_m_s_) / speed_m_s_ : 0.0,
        100.0 * speed_windows_.stddev());
  }
  else
  {
    add("speed along the curve       nothing printed at full speed");
  }
  add("powder laid                 %9.2f kg", deposited_kg_);
  add("B estimate vs truth         %9.2f mm mean, %.2f mm max (%ld states, %ld invalid)",
      1e3 * estimate_error_.mean(), 1e3 * estimate_error_.maxAbs(), states_, invalid_);
  add("  worst estimate            t = %.2f s, error (%.2f, %.2f, %.2f) mm", estimate_worst_t_s_,
      1e3 * estimate_worst_m_.x(), 1e3 * estimate_worst_m_.y(), 1e3 * estimate_worst_m_.z());
  add("lidar fix vs truth (x, y)   %9.2f mm mean, %.2f mm RMS, %.2f mm max (%ld fixes)",
      1e3 * localisation_.mean(), 1e3 * localisation_.rms(), 1e3 * localisation_.maxAbs(),
      localisation_.count());
  add("  worst lidar fix           t = %.2f s", localisation_worst_t_s_);
  add("drum yaw vs truth           %9.3f deg max", yaw_error_.maxAbs() * 180.0 / M_PI);
  add("height fix vs truth         %9.2f mm mean, %.2f mm max (%ld fixes)", 1e3 * height_.mean(),
      1e3 * height_.maxAbs(), height_.count());
  add("  worst height fix          t = %.2f s", height_worst_t_s_);
  add("drum radius vs truth        %9.3f mm RMS, %.3f mm max", 1e3 * radius_error_.rms(),
      1e3 * radius_error_.maxAbs());
  add("slack cable identified      %9.2f %% of %ld states (extra length >= %.0f mm)",
      100.0 * slackRate(), slack_checked_, 1e3 * goals_.slack_min_extra_m);
  add("FK                          %9.1f us mean, %.1f us max, %.2f %% certified",
      fk_time_us_.mean(), fk_time_us_.maxAbs(), states_ ? 100.0 * certified_ / states_ : 0.0);
  add("FK on the thread's CPU      %9.1f us mean, %.1f us max (the line above is wall clock)",
      fk_cpu_time_us_.mean(), fk_cpu_time_us_.maxAbs());
  std::string stops;
  int total = 0;
  for (const auto& s : stops_)
  {
    stops += (stops.empty() ? "" : ", ") + s.first + " x" + std::to_string(s.second);
    total += s.second;
  }
  add("stops                       %9d %s", total, stops.c_str());
  const std::vector<std::string> missed = missedGoals();
  std::string result = missed.empty() ? "PASS" : "FAIL (missed: ";
  for (std::size_t i = 0; i < missed.size(); ++i)
  {
    result += (i > 0 ? "; " : "") + missed[i];
  }
  out += "result                      " + result + (missed.empty() ? "\n" : ")\n");
  return out;
}

std::string mainJobHeader(const std::string& trajectory_name, int layers, int file_layers)
{
  std::string text = "=== cdpr_printer main job: \"" + trajectory_name + "\", " +
                     std::to_string(layers) + " layer(s)";
  if (layers != file_layers)
  {
    text += " (the trajectory file has " + std::to_string(file_layers) + ")";
  }
  return text + " on the simulated machine ===\n";
}

}  // namespace referee
}  // namespace cdpr_printer
