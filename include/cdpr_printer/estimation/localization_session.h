// The wall localiser's life: scans kept per lidar (the latest few revolutions), the IMU's
// gravity averaged over each scan, the state between fixes for de-skew and prediction;
// start-up (ranked candidates from scans_per_fix scans per lidar, no pose until one is
// confirmed by the operator's measurement or by the unattended start), then tracking.
// ROS-free; the wall_localizer node only wires it to topics.
#ifndef CDPR_PRINTER_ESTIMATION_LOCALIZATION_SESSION_H
#define CDPR_PRINTER_ESTIMATION_LOCALIZATION_SESSION_H

#include "cdpr_printer/estimation/gravity_history.h"
#include "cdpr_printer/estimation/motion_history.h"
#include "cdpr_printer/estimation/wall_localizer.h"

#include <deque>
#include <limits>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace estimation
{
class LocalizationSession
{
public:
  enum class Event
  {
    kNone,        // waiting for scans
    kCandidates,  // start-up: a new ranked list (possibly empty)
    kConfirmed,   // a candidate was chosen (unattended start); a first fix too
    kFix,         // tracking: a new fix
    kNoFix,       // tracking: no fix from these scans (see message())
  };

  LocalizationSession(const core::Geometry& geometry, const LidarModelConfig& lidar,
                      const WallLocalizerConfig& config);

  /// Unattended start: the best candidate, or the one nearest to a measurement if given.
  void setUnattended(bool has_x, double x, bool has_y, double y);

  void addGravity(double t_s, const Eigen::Vector3d& gravity_drum) { gravity_.add(t_s, gravity_drum); }
  /// B from the state between fixes (the encoder-driven /cdpr/state) and the sum of the
  /// steps the fixes put into it: only the encoders' motion (b - anchor_offset) de-skews and
  /// predicts, since a step of the state at a fix is no motion of the drum.
  void addState(double t_s, const Eigen::Vector3d& b_world,
                const Eigen::Vector3d& anchor_offset = Eigen::Vector3d::Zero())
  {
    motion_.add(t_s, b_world - anchor_offset);
  }
  /// z of B when known (the vertical lidar): the EAST window's recess, z of the pose.
  void setBHeight(double z_m, double variance_m2);

  /// A scan of a horizontal lidar; scan_time_s = its revolution period.
  Event addScan(LaserScan scan, double scan_time_s);

  /// The operator's measurement: the nearest candidate is chosen, or refused with the reason.
  bool confirm(double x, double y, bool has_x, bool has_y, std::string* message);

  bool confirmed() const { return chosen_ >= 0; }
  int chosen() const { return chosen_; }
  const std::vector<Candidate>& candidates() const { return candidates_; }
  double candidatesTime() const { return candidates_t_; }
  const PlanarPose& lastFix() const { return last_fix_; }
  const Eigen::Matrix3d& lastCovariance() const { return last_covariance_; }
  double lastFixTime() const { return last_fix_t_; }
  const std::string& message() const { return message_; }
  const ScanStatistics& statistics() const { return stats_; }
  long fixes() const { return fixes_; }
  /// Scans with (almost) no return; the lidar's older scans are then dropped.
  long darkScans() const { return dark_scans_; }
  long consecutiveFailures() const { return failures_; }
  /// Fixes found by the start-up search after tracking failures (a wrong prior recovered).
  long relocalisations() const { return relocalisations_; }
  /// Times the state history started anew (a state stamped far ahead of the others).
  long stateHistoryResets() const { return motion_.resets(); }
  bool tiltCorrected() const { return tilt_corrected_; }
  /// The IMU's levelling at rest (GravityHistory::levelAtStart).
  const GravityHistory& gravity() const { return gravity_; }
  double bHeight() const { return b_height_; }
  double bHeightVariance() const { return b_height_variance_; }
  const WallLocalizer& localizer() const { return localizer_; }

private:
  struct Stored
  {
    LaserScan scan;
    Eigen::Vector3d gravity;
  };
  void choose(int index, const std::string& message);
  /// Start-up: the ranked candidates of these scans; the unattended start chooses one.
  Event startUp(const std::vector<ScanInput>& inputs, const LocalizeOptions& options);
  /// Tracking: the fix refined from the prediction (or re-localised after failures).
  Event trackScans(const std::vector<ScanInput>& inputs, const LocalizeOptions& options, double t_ref);
  void accept(const PlanarPose& pose, const Eigen::Matrix3d& covariance, double yaw_rate, double t_s);
  /// After tracking failures: the start-up search, the candidate nearest to the last fix.
  bool relocalize(const std::vector<ScanInput>& inputs, const LocalizeOptions& options,
                  const PlanarPose& predicted);

  WallLocalizerConfig config_;
  WallLocalizer localizer_;
  GravityHistory gravity_{1024};
  MotionHistory motion_{2048};
  std::deque<Stored> scans_[2];
  bool unattended_ = false, has_ux_ = false, has_uy_ = false;
  double ux_ = 0.0, uy_ = 0.0;
  std::vector<Candidate> candidates_;
  double candidates_t_ = 0.0;
  int chosen_ = -1;
  PlanarPose last_fix_;
  Eigen::Matrix3d last_covariance_ = Eigen::Matrix3d::Identity();
  double last_rate_ = 0.0, last_fix_t_ = -std::numeric_limits<double>::infinity();
  double b_height_ = std::numeric_limits<double>::quiet_NaN(), b_height_variance_ = 1e6;
  long fixes_ = 0, failures_ = 0, dark_scans_ = 0, relocalisations_ = 0;
  bool tilt_corrected_ = true;
  bool tilt_correction_ = true;
  std::string message_;
  ScanStatistics stats_;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_LOCALIZATION_SESSION_H
