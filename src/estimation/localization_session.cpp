#include "cdpr_printer/estimation/localization_session.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace cdpr_printer
{
namespace estimation
{
LocalizationSession::LocalizationSession(const core::Geometry& geometry,
                                         const LidarModelConfig& lidar,
                                         const WallLocalizerConfig& config)
  : config_(config), localizer_(geometry, lidar, config), tilt_correction_(lidar.tilt_correction)
{
  gravity_.levelAtStart(lidar.level_at_start_s, lidar.level_time_constant_s);
}

void LocalizationSession::setUnattended(bool has_x, double x, bool has_y, double y)
{
  unattended_ = true;
  has_ux_ = has_x;
  has_uy_ = has_y;
  ux_ = x;
  uy_ = y;
}

void LocalizationSession::setBHeight(double z_m, double variance_m2)
{
  if (std::isfinite(z_m) && std::isfinite(variance_m2))
  {
    b_height_ = z_m;
    b_height_variance_ = variance_m2;
  }
}

LocalizationSession::Event LocalizationSession::addScan(LaserScan scan, double scan_time_s)
{
  if (scan.lidar == LidarId::kVertical || scan.size() == 0)
  {
    return Event::kNone;
  }
  const double period = std::max(0.1, std::isfinite(scan_time_s) ? scan_time_s : 1.0);
  Stored s;
  const double t0 = scan.stamp_s;
  tilt_corrected_ = tilt_correction_ && gravity_.mean(t0, t0 + period, &s.gravity);
  if (!tilt_corrected_)
  {
    s.gravity = Eigen::Vector3d(0.0, 0.0, -1.0);  // no IMU yet: taken as level
  }
  s.scan = std::move(scan);
  std::deque<Stored>& q = scans_[s.scan.lidar == LidarId::kSouth ? 1 : 0];
  int returns = 0;
  for (float r : s.scan.ranges)
  {
    returns += (std::isfinite(r) && r > s.scan.range_min && r <= s.scan.range_max) ? 1 : 0;
  }
  if (returns < config_.min_points_per_direction)
  {
    // A dark lidar (blackout, covered): its older scans must not stand in for it.
    q.clear();
    ++dark_scans_;
    message_ = std::string(lidarName(s.scan.lidar)) + " lidar: " + std::to_string(returns) +
               " returns in its last scan";
    if (confirmed())
    {
      ++failures_;
      return Event::kNoFix;
    }
    return Event::kNone;
  }
  q.push_back(std::move(s));
  while (static_cast<int>(q.size()) > config_.scans_per_fix)
  {
    q.pop_front();
  }
  // Only the last few revolutions: after a blackout older scans would mislead.
  const double window = (config_.scans_per_fix + 0.5) * period;
  std::vector<ScanInput> inputs;
  int per_lidar[2] = {0, 0};
  double t_ref = -std::numeric_limits<double>::infinity();
  for (int l = 0; l < 2; ++l)
  {
    for (const Stored& st : scans_[l])
    {
      if (t0 - st.scan.stamp_s <= window)
      {
        inputs.push_back(ScanInput{&st.scan, st.gravity});
        t_ref = std::max({t_ref, st.scan.rayTime(0), st.scan.rayTime(st.scan.size() - 1)});
        ++per_lidar[l];
      }
    }
  }
  LocalizeOptions o;
  o.reference_time_s = t_ref;
  o.b_height_m = b_height_;
  const MotionAtTime motion = [this](double t, DrumMotionSample* m) { return motion_.at(t, m); };
  if (motion_.size() > 0)
  {
    o.motion = &motion;
  }
  if (!confirmed())
  {
    if (per_lidar[0] < config_.scans_per_fix || per_lidar[1] < config_.scans_per_fix)
    {
      return Event::kNone;
    }
    return startUp(inputs, o);
  }
  return trackScans(inputs, o, t_ref);
}

LocalizationSession::Event LocalizationSession::startUp(const std::vector<ScanInput>& inputs,
                                                        const LocalizeOptions& o)
{
  const LocalizeResult r = localizer_.localize(inputs, o);
  stats_ = r.stats;
  message_ = r.message;
  candidates_ = r.candidates;
  candidates_t_ = r.reference_time_s;
  if (!r.ok || !unattended_)
  {
    return Event::kCandidates;
  }
  std::string why = "unattended start on the best candidate";
  double distance = 0.0;
  int index = 0;
  if (has_ux_ || has_uy_)
  {
    index = localizer_.choose(candidates_, ux_, uy_, has_ux_, has_uy_, &distance, &why);
  }
  if (index < 0)
  {
    message_ = "unattended start: " + why;
    return Event::kCandidates;
  }
  choose(index, "unattended start: " + why);
  return Event::kConfirmed;
}

LocalizationSession::Event LocalizationSession::trackScans(const std::vector<ScanInput>& inputs,
                                                           const LocalizeOptions& o, double t_ref)
{
  // Prediction: the last fix moved by what the state says B did since.
  PlanarPose predicted = last_fix_;
  DrumMotionSample then, now;
  if (motion_.at(last_fix_t_, &then) && motion_.at(t_ref, &now))
  {
    predicted.x += now.b_world.x() - then.b_world.x();
    predicted.y += now.b_world.y() - then.b_world.y();
  }
  predicted.yaw += last_rate_ * (t_ref - last_fix_t_);
  const Fix fix = localizer_.track(inputs, predicted, o);
  stats_ = fix.stats;
  message_ = fix.message;
  if (!fix.ok)
  {
    ++failures_;
    if (failures_ >= config_.relocalize_after_failures && relocalize(inputs, o, predicted))
    {
      return Event::kFix;
    }
    return Event::kNoFix;
  }
  accept(fix.pose, fix.covariance, fix.yaw_rate, fix.reference_time_s);
  return Event::kFix;
}

void LocalizationSession::accept(const PlanarPose& pose, const Eigen::Matrix3d& covariance,
                                 double yaw_rate, double t_s)
{
  failures_ = 0;
  ++fixes_;
  last_fix_ = pose;
  last_covariance_ = covariance;
  last_rate_ = yaw_rate;
  last_fix_t_ = t_s;
}

bool LocalizationSession::relocalize(const std::vector<ScanInput>& inputs, const LocalizeOptions& options,
                                     const PlanarPose& predicted)
{
  // The prediction comes from the state, which may be what is wrong: the start-up search
  // needs no prior. Its de-skew still uses the state's motion when there is one; without it
  // the scans are taken as static (a second try, when the motion itself misleads).
  const std::string failure = message_;
  for (const bool with_motion : {true, false})
  {
    if (with_motion && options.motion == nullptr)
    {
      continue;
    }
    LocalizeOptions o = options;
    if (!with_motion)
    {
      o.motion = nullptr;
    }
    // The newest scan of each lidar: the older ones smear a moving drum when the motion is
    // wrong, and they were all taken while the track was failing.
    std::vector<ScanInput> newest;
    for (int l = 0; l < 2; ++l)
    {
      const ScanInput* last = nullptr;
      for (const ScanInput& in : inputs)
      {
        const bool south = in.scan->lidar == LidarId::kSouth;
        if ((l == 1) == south && (!last || in.scan->stamp_s > last->scan->stamp_s))
        {
          last = &in;
        }
      }
      if (last)
      {
        newest.push_back(*last);
      }
    }
    const LocalizeResult r = localizer_.localize(with_motion ? inputs : newest, o);
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < r.candidates.size(); ++k)
    {
      const Candidate& c = r.candidates[k];
      // The fix's residuals are the judge: a pose that explains the walls poorly is no fix.
      if (!c.plausible || !(c.rms_m <= config_.relocalize_max_rms_m))
      {
        continue;
      }
      const double d = std::min(std::hypot(c.pose.x - last_fix_.x, c.pose.y - last_fix_.y),
                                std::hypot(c.pose.x - predicted.x, c.pose.y - predicted.y));
      if (d <= config_.relocalize_max_distance_m && d < best_d)
      {
        best = static_cast<int>(k);
        best_d = d;
      }
    }
    if (best >= 0)
    {
      const Candidate& c = r.candidates[best];
      accept(c.pose, c.covariance, c.yaw_rate, r.reference_time_s);
      ++relocalisations_;
      char text[200];
      std::snprintf(text, sizeof(text),
                    "re-localised after %s: candidate %d of %zu, %.3f m from the last fix, "
                    "residuals %.1f mm RMS%s",
                    failure.c_str(), best, r.candidates.size(), best_d, 1e3 * c.rms_m,
                    with_motion ? "" : " (scans taken as static)");
      message_ = text;
      return true;
    }
  }
  message_ = failure + "; re-localisation: no candidate within " +
             std::to_string(config_.relocalize_max_distance_m) + " m of the last fix";
  return false;
}

bool LocalizationSession::confirm(double x, double y, bool has_x, bool has_y, std::string* message)
{
  if (confirmed())
  {
    *message = "already confirmed";
    return false;
  }
  double distance = 0.0;
  const int index = localizer_.choose(candidates_, x, y, has_x, has_y, &distance, message);
  if (index < 0)
  {
    return false;
  }
  choose(index, *message);
  return true;
}

void LocalizationSession::choose(int index, const std::string& message)
{
  chosen_ = index;
  const Candidate& c = candidates_[index];
  last_fix_ = c.pose;
  last_covariance_ = c.covariance;
  last_rate_ = c.yaw_rate;
  last_fix_t_ = candidates_t_;
  message_ = message;
}

}  // namespace estimation
}  // namespace cdpr_printer
