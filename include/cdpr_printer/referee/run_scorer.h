// Scores a print on the simulated machine against its ground truth: the numbers of the main
// job's summary (and of the exhibition report). Truth is only ever read here, to score: no
// part that steers sees it. ROS-free; fed sample by sample, paired by stamp.
#ifndef CDPR_PRINTER_REFEREE_RUN_SCORER_H
#define CDPR_PRINTER_REFEREE_RUN_SCORER_H

#include "cdpr_printer/control/closest_point_tracker.h"
#include "cdpr_printer/control/trajectory.h"
#include "cdpr_printer/core/kinematics.h"
#include "cdpr_printer/core/running_statistics.h"
#include "cdpr_printer/referee/quantile_histogram.h"

#include <Eigen/Core>

#include <array>
#include <deque>
#include <map>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace referee
{
struct TruthSample
{
  double stamp_s = 0.0;
  Eigen::Vector3d b_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  core::CableArray free_length_m{};
  core::CableArray drum_radius_m{};
  int slack_cable = -1;
  double load_mass_kg = 0.0;
  double deposited_kg = 0.0;
};

struct EstimateSample
{
  double stamp_s = 0.0;
  bool valid = false;
  Eigen::Vector3d b_m = Eigen::Vector3d::Zero();
  core::CableArray drum_radius_m{};
  int slack_cable = -1;
  bool fk_certified = false;
  double fk_time_us = 0.0;
  double fk_cpu_time_us = 0.0;  // the same on the thread's CPU clock
};

/// The goals every run is judged by (DESIGN.md and the controller's goals).
struct ScoreGoals
{
  double tracking_mean_m = 0.002;
  double tracking_max_m = 0.02;
  double speed_tolerance = 0.003;  // relative, of the mean speed
  double estimate_max_m = 0.01;
  double slack_rate = 0.99;
  double slack_min_extra_m = 0.005;
  double localisation_rms_m = 0.005;
  double localisation_max_m = 0.02;
  double height_max_m = 0.005;
};

class RunScorer
{
public:
  RunScorer(const core::KinematicsModel& model, const control::Trajectory& trajectory, double speed_m_s,
            const ScoreGoals& goals = ScoreGoals());

  void addTruth(const TruthSample& truth);
  /// `printing`: the controller is on a layer at full speed (what tracking is judged on).
  void setPrinting(bool printing, bool full_speed);
  void addEstimate(const EstimateSample& estimate);
  void addLidarFix(double stamp_s, double x_m, double y_m, double yaw_rad);
  void addHeightFix(double stamp_s, double z_m);
  void addStop(const std::string& reason);
  void setLayers(int printed, int requested);
  /// The layer the controller is on (1-based; 0: none yet): tracking is also kept per layer.
  void setLayer(int layer) { layer_ = layer; }

  /// The summary, one quantity a line, ending with "result  PASS" or "result  FAIL (missed:
  /// the goals missed)".
  std::string summary(double sim_s, double wall_s) const;
  bool passed() const;
  /// The goals this run misses so far, each as "what = value, goal" (empty: PASS).
  std::vector<std::string> missedGoals() const;
  /// Key / value pairs of the summary (for a latched diagnostic).
  std::vector<std::pair<std::string, double>> values() const;

  const core::RunningStatistics& tracking() const { return tracking_; }
  /// Tracking of layer k (1-based) while printing; an empty statistic when not printed.
  core::RunningStatistics layerTracking(int layer) const;
  /// Mean speed along the curve at full speed (m/s; 0 before any).
  double meanSpeed_m_s() const;
  double speedSet_m_s() const { return speed_m_s_; }
  /// FK: states scored, certified ones, time per FK (us).
  long states() const { return states_; }
  long certifiedStates() const { return certified_; }
  const core::RunningStatistics& fkTime_us() const { return fk_time_us_; }
  const core::RunningStatistics& fkCpuTime_us() const { return fk_cpu_time_us_; }
  const QuantileHistogram& fkTimeQuantiles_us() const { return fk_quantiles_us_; }
  /// Stops by reason (a reason counts again once it has cleared).
  const std::map<std::string, int>& stops() const { return stops_; }
  int layersPrinted() const { return layers_printed_; }
  int layersRequested() const { return layers_requested_; }
  const core::RunningStatistics& estimateError() const { return estimate_error_; }
  /// True extra length of the slack cable over its taut length (m), states while printing
  /// (within 0.3 m: beyond, the IK answered for another branch).
  const core::RunningStatistics& slackExtraLength() const { return slack_extra_; }
  double slackRate() const { return slack_checked_ ? double(slack_right_) / slack_checked_ : 1.0; }

private:
  /// Truth at `stamp_s` (linear between the two samples around it); false when not held.
  bool truthAt(double stamp_s, TruthSample* out) const;
  /// Extra unstrained length of the slack cable over its taut length at true B.
  double slackExtra(const TruthSample& truth) const;

  core::KinematicsModel model_;
  const control::Trajectory& trajectory_;
  double speed_m_s_;
  ScoreGoals goals_;
  std::deque<TruthSample> truth_;
  control::ClosestPointTracker tracker_;
  bool tracker_started_ = false;
  bool printing_ = false, full_speed_ = false;
  double last_truth_s_ = -1.0, last_track_s_ = 0.0;

  core::RunningStatistics tracking_;
  double worst_at_s_m_ = 0.0;
  Eigen::Vector2d worst_at_xy_ = Eigen::Vector2d::Zero();
  double printed_distance_m_ = 0.0, printed_time_s_ = 0.0;
  core::RunningStatistics speed_windows_;
  double window_distance_m_ = 0.0, window_time_s_ = 0.0;
  core::RunningStatistics slack_extra_;
  core::RunningStatistics fk_cpu_time_us_;
  core::RunningStatistics estimate_error_, radius_error_, fk_time_us_, localisation_, yaw_error_, height_;
  // Where the worst estimate, lidar fix and height fix were (stamp, s), to look there.
  double estimate_worst_t_s_ = 0.0, localisation_worst_t_s_ = 0.0, height_worst_t_s_ = 0.0;
  Eigen::Vector3d estimate_worst_m_ = Eigen::Vector3d::Zero();
  long states_ = 0, certified_ = 0, invalid_ = 0;
  long slack_checked_ = 0, slack_right_ = 0;
  double deposited_start_kg_ = -1.0, deposited_kg_ = 0.0;
  std::map<std::string, int> stops_;
  int layers_printed_ = 0, layers_requested_ = 0;
  int layer_ = 0;
  std::vector<core::RunningStatistics> layer_tracking_;
  QuantileHistogram fk_quantiles_us_{0.1, 1e6};
};

/// The first line of the main job's summary (sim_score and cdpr_simulate): the curve's name
/// and the layers to print, with the file's count when the run asks for another.
std::string mainJobHeader(const std::string& trajectory_name, int layers, int file_layers);

}  // namespace referee
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_REFEREE_RUN_SCORER_H
