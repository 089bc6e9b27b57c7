// Which cable is slack, and by how much, from the cable accelerometers (DESIGN.md, "How the
// state is known", point 3). ROS-free; nothing is allocated per sample.
//
// Each accelerometer sits `cable_sensor_distance` of cable from B; its frame has x along the
// cable towards the pulley, so at rest it reads g with x-component g sin(gamma), whatever its
// roll: gamma_m = asin(f_x / |f|), f_x low-passed, |f| averaged over a long time. The cable's
// vibration is transverse (y, z) and its modes alias, some near 0 Hz: f_y, f_z are not used.
// The Irvine model of the cable taut at B (IK of a feasible triplet holding it) gives gamma_t.
// A slack cable sags and leaves B flatter: gamma_t - gamma_m > 0 grows with the extra length
// (about 12 deg per cm on a 2.5 m cable), while a taut cable stays within the sensor bias
// (~0.3 deg).
#ifndef CDPR_PRINTER_ESTIMATION_SLACK_DETECTOR_H
#define CDPR_PRINTER_ESTIMATION_SLACK_DETECTOR_H

#include "cdpr_printer/core/kinematics.h"
#include "cdpr_printer/core/yaml_reader.h"
#include "cdpr_printer/estimation/vibration_analyzer.h"

#include <Eigen/Core>

#include <array>
#include <string>

namespace cdpr_printer
{
namespace estimation
{
using core::CableArray;
using core::kNumCables;
using CableFlags = std::array<bool, kNumCables>;

struct SlackDetectorConfig
{
  /// Nominal rate of the accelerometers (Hz): the vibration analysis assumes it.
  double sample_rate_hz = 100.0;
  /// First-order low-pass of the specific force before gamma_m (s).
  double low_pass_time_constant_s = 0.3;
  /// Low-pass of the magnitude of the specific force (the sensor's own g, scale error
  /// included), long enough to average the transverse vibration out (s).
  double magnitude_time_constant_s = 30.0;
  /// gamma_t - gamma_m above this: the cable is slack (rad).
  double enter_threshold_rad = 2.0 * M_PI / 180.0;
  /// The slack cable is taut again when its gamma_t - gamma_m falls below this (rad).
  double exit_threshold_rad = 1.0 * M_PI / 180.0;
  /// Bit-identical readings for this long: the sensor is stuck (s).
  double stuck_time_s = 0.3;
  /// No sample for this long: the sensor is silent (s).
  double sensor_timeout_s = 0.25;
  /// A sensor that (re)starts is trusted after its low-pass settled for this long (s).
  double settle_time_s = 1.0;
  /// The vibration is what a low-pass at this frequency leaves (Hz).
  double vibration_high_pass_hz = 2.0;
  /// Search range of the extra-length inversion (m).
  double max_extra_length_m = 0.3;
  /// A robot state older than this is not used for gamma_t (s).
  double max_state_age_s = 0.5;
  std::string source;
};

/// The `slack_detector:` section of an estimation file (every value checked).
SlackDetectorConfig loadSlackDetectorConfig(const core::YamlReader& root);
SlackDetectorConfig loadSlackDetectorConfigFile(const std::string& path);

/// gamma_t of each cable as if it were taut at B: from the IK of a feasible triplet that
/// contains it (every cable is in one when B is inside the workspace's rectangle of axes).
struct TautCableModel
{
  bool ok = false;
  const char* message = "";
  CableArray gamma_t_rad{};
  /// Free span of the cable taut at B (m).
  CableArray l0_taut_m{};
  /// Forces of the cable taut at B (fallback tensions of the model).
  CableArray fx_n{};
  CableArray fz_n{};
  CableFlags known{};
};
TautCableModel tautCableModel(const core::KinematicsModel& model, const Eigen::Vector3d& b,
                              double mass_kg);

/// Extra unstrained length dL0 >= 0 of cable `cable` over `l0_taut_m` for which the elastic
/// catenary from its pulley to B has the angle `gamma_m_rad` at the sensor. 0 when gamma_m is
/// at or above the taut angle; `saturated` when it needs more than `max_extra_m`. NaN when
/// the cable problem cannot be solved.
double slackExtraLength(const core::KinematicsModel& model, const Eigen::Vector3d& b, int cable,
                        double l0_taut_m, double gamma_m_rad, double max_extra_m,
                        bool* saturated = nullptr);

/// The stateless classification, for the command-line op "slack": pose, mass and the four
/// measured angles (non-finite: no sensor) -> the slack cable (-1 when all measured cables
/// look taut), gamma_t and dL0 of the slack cable (0 when none).
struct SlackAnswer
{
  bool ok = false;
  const char* message = "";
  int slack_cable = -1;
  CableArray gamma_t_rad{};
  CableArray gamma_error_rad{};
  double extra_length_m = 0.0;
};
SlackAnswer classifySlack(const core::KinematicsModel& model, const Eigen::Vector3d& b,
                          double mass_kg, const CableArray& gamma_m_rad, double threshold_rad,
                          double max_extra_m = 0.3);

enum class SensorStatus
{
  kNoData,      // nothing received yet
  kSettling,    // (re)started, low-pass not settled
  kOk,
  kInvalid,     // the sensor says valid = false
  kNonFinite,   // NaN / inf readings
  kStuck,       // identical readings
  kSilent       // no sample within sensor_timeout
};
const char* toString(SensorStatus status);

enum class SlackSource
{
  kAccelerometers,
  kFk,    // sensors cannot tell: the least loaded cable of the robot state
  kNone   // no robot state
};

struct SlackEstimate
{
  double stamp_s = 0.0;
  SlackSource source = SlackSource::kNone;
  /// -1: all four look taut (accelerometers) or unknown.
  int slack_cable = -1;
  /// True only when the answer comes from working sensors on a known pose.
  bool confident = false;
  /// Static text, never null.
  const char* text = "no data";
  CableArray gamma_t_rad{};
  CableArray gamma_m_rad{};
  CableArray gamma_error_rad{};
  /// dL0 of the slack cable (m): 0 when all look taut, NaN when not measured.
  double extra_length_m = 0.0;
  bool extra_length_saturated = false;
  CableFlags sensor_ok{};
  std::array<SensorStatus, kNumCables> sensor_status{};
  std::array<VibrationFeatures, kNumCables> vibration{};
  /// Share of the decided evaluations in which each cable was taut, since start.
  CableArray taut_fraction{};
  long evaluations = 0;
};

class SlackDetector
{
public:
  SlackDetector(const core::KinematicsModel& model, const SlackDetectorConfig& config);

  /// One accelerometer sample (sensor frames, m/s^2) with the sensors' own valid flags.
  void addSample(double stamp_s, const std::array<Eigen::Vector3d, kNumCables>& specific_force,
                 const CableFlags& valid);
  /// The robot state gamma_t is computed at (B, load), with its cable tensions (fallback).
  /// `valid` false (the estimator does not know B): no gamma_t.
  void setRobotState(double stamp_s, const Eigen::Vector3d& b, double mass_kg,
                     const CableArray& tension_n, bool valid);
  /// The decision at time now_s (the stamp of the latest sample, usually).
  const SlackEstimate& evaluate(double now_s);
  const SlackEstimate& estimate() const { return estimate_; }
  const SlackDetectorConfig& config() const { return config_; }

private:
  /// The steps of evaluate. Each sensor's status, measured angle and vibration (a silent one
  /// marked); returns how many are OK.
  int readSensors(double now_s);
  /// The cable that looks slack (largest gamma_t - gamma_m, with hysteresis; -1: none), how
  /// many cables have both a model angle and a sensor, and whether a reading above the enter
  /// threshold decided it.
  int slackCandidate(const TautCableModel& m, int* usable, bool* clear);
  /// Who answers (the accelerometers, or the FK forces when they cannot tell), and the slack
  /// cable's extra length.
  void decide(const TautCableModel& m, int candidate, bool clear, int usable, int ok_count);

  struct Sensor
  {
    Eigen::Vector3d low_pass = Eigen::Vector3d::Zero();
    Eigen::Vector3d last_raw = Eigen::Vector3d::Zero();
    double magnitude = 9.81;
    bool primed = false;
    bool have_raw = false;
    double last_sample_s = -1e300;
    double good_since_s = 0.0;
    double unchanged_since_s = 0.0;
    SensorStatus status = SensorStatus::kNoData;
    VibrationAnalyzer vibration;
  };

  core::KinematicsModel model_;
  SlackDetectorConfig config_;
  std::array<Sensor, kNumCables> sensors_;
  bool have_state_ = false;
  bool state_valid_ = false;
  double state_stamp_s_ = 0.0;
  Eigen::Vector3d b_ = Eigen::Vector3d::Zero();
  double mass_kg_ = 0.0;
  CableArray tension_n_{};
  int held_slack_ = -1;
  std::array<long, kNumCables> taut_count_{};
  long decisions_ = 0;
  SlackEstimate estimate_;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_SLACK_DETECTOR_H
