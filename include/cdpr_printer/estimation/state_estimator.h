// The state estimator of the kinematics node (DESIGN.md, "How the state is known", points 4
// and 5). ROS-free; nothing is allocated on the 100 Hz path.
//
// On each winch state: each cable's pay-out advances by its encoder increment (drum turns) x
// its current drum-radius estimate; the free span L0 is the pay-out minus the pulley wrap
// and the winch-side run (core::cableStateFromForces, at the previous state's forces, then
// once more at the new ones when they moved); the certified FK warm-starts from the last
// state. On each lidar fix (x, y from the wall localiser, z from the height estimator, each
// with its own stamp and variance): the estimated B at the fix's time (a short history of
// states) is corrected towards the fix by a Kalman gain per axis, the cables are re-anchored
// there (IK of the triplet without the slack cable; the slack cable from its measured extra
// length dL0), and the drum radii are updated from the pay-outs at successive raw fixes.
//
// Load mass: not measured. It starts at `initial_mass` and decreases by the valve's flow
// (opening x powder_flow_rate) integrated from the valve commands; setLoadMass() overrides
// it (after a refill). Its effect on B is small (cable stretch: ~0.03 mm per kg).
#ifndef CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_H
#define CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_H

#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/kinematics.h"
#include "cdpr_printer/core/ring_buffer.h"
#include "cdpr_printer/core/yaml_reader.h"
#include "cdpr_printer/estimation/drum_radius_estimator.h"
#include "cdpr_printer/estimation/state_estimator_config.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>

namespace cdpr_printer
{
namespace estimation
{
enum class StateStatus
{
  kOk,
  kDegraded,
  kInvalid
};
const char* toString(StateStatus status);

/// Why the state is not OK, as bits (several at once).
enum StateFlag : std::uint32_t
{
  kFlagNoFix = 1u << 0,            // waiting for the first lidar fix (x-y and z)
  kFlagFkNotCertified = 1u << 1,   // this FK did not certify (or jumped): last state kept
  kFlagFkInvalid = 1u << 2,        // too many in a row
  kFlagLidarSilent = 1u << 3,      // x-y fix older than fix_degraded_age
  kFlagLidarLost = 1u << 4,        // older than fix_invalid_age
  kFlagHeightSilent = 1u << 5,     // z fix older than fix_degraded_age
  kFlagHeightLost = 1u << 6,       // older than height_fix_invalid_age
  kFlagSlackLost = 1u << 7,        // no confident slack answer
  kFlagDrivesStale = 1u << 8,      // drives' encoders did not answer for several SYNCs
  kFlagFixRejected = 1u << 9,      // the last fix was refused (too far from the estimate)
  kFlagProvisional = 1u << 10,     // anchored before any slack answer: slack length assumed
  kFlagEncoderGlitch = 1u << 11    // an encoder stepped beyond the motor's speed: step dropped
};

struct WinchSample
{
  double stamp_s = 0.0;
  std::uint64_t sequence = 0;
  core::CableArray motor_angle_rad{};
  /// Every drive's encoder answered this SYNC.
  bool fresh = true;
};

/// x, y of B (wall localiser), stamp of the scans it comes from.
struct PoseFix
{
  double stamp_s = 0.0;
  double x_m = 0.0, y_m = 0.0;
  double var_x_m2 = 4e-6, var_y_m2 = 4e-6;
  double yaw_rad = 0.0;
};

/// z of B (vertical lidar).
struct HeightFix
{
  double stamp_s = 0.0;
  double z_m = 0.0;
  double var_m2 = 4e-6;
};

/// The slack detector's answer (SlackState): its slack cable and the measured angles.
struct SlackInput
{
  double stamp_s = 0.0;
  int slack_cable = -1;
  bool confident = false;
  bool from_accelerometers = false;
  /// dL0 of the slack cable (m), NaN when unknown (informative: the estimator inverts the
  /// angles itself at the fixed pose).
  double extra_length_m = 0.0;
  core::CableArray gamma_m_rad{};
  std::array<bool, core::kNumCables> sensor_ok{};
};

enum class FixOutcome
{
  kStored,     // waiting for the other half of the first fix
  kAnchored,   // first anchor (or re-anchor after rejections)
  kUpdated,
  kRejected,   // too far from the estimate
  kTooOld,     // older than the state history
  kInvalid     // non-finite or failed IK at the fix
};
const char* toString(FixOutcome outcome);

struct FixResult
{
  FixOutcome outcome = FixOutcome::kInvalid;
  const char* message = "";
  /// Fix minus the estimate at the fix's time (m).
  Eigen::Vector3d innovation_m = Eigen::Vector3d::Zero();
  /// What the fix moved the estimate by: gain x innovation (m).
  Eigen::Vector3d correction_m = Eigen::Vector3d::Zero();
  /// The outlier weight on its gain (1: none).
  double outlier_weight = 1.0;
  std::array<RadiusUpdate, core::kNumCables> radius{};
};

struct EstimatedState
{
  double stamp_s = 0.0;
  std::uint64_t sequence = 0;
  StateStatus status = StateStatus::kInvalid;
  std::uint32_t flags = kFlagNoFix;
  /// Human-readable summary of the flags (fixed buffer, no allocation).
  std::array<char, 200> text{};
  core::RobotState robot;  // B and the cable forces
  Eigen::Vector3d b_velocity_m_s = Eigen::Vector3d::Zero();
  /// Sum of the steps that the fixes put into B: b - anchor_offset moves with the encoders
  /// only (no step at a fix, a slow drift instead), for what needs B's motion, not B.
  Eigen::Vector3d anchor_offset_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d b_covariance_m2 = Eigen::Matrix3d::Identity();
  double yaw_rad = 0.0;
  double load_mass_kg = 0.0;
  core::CableArray free_length_m{};
  core::CableArray payout_m{};
  core::CableArray drum_radius_m{};
  core::CableArray tension_n{};
  Eigen::Matrix<double, core::kNumCables, 3> inverse_jacobian =
      Eigen::Matrix<double, core::kNumCables, 3>::Zero();
  int slack_cable = -1;
  bool slack_from_accelerometers = false;
  bool fk_certified = false;
  double fk_radius_m = 0.0;
  double fk_time_us = 0.0;
  /// The same on the thread's CPU clock (preemption excluded).
  double fk_cpu_time_us = 0.0;
  int fk_iterations = 0;
  std::uint32_t fk_uncertified_count = 0;
  double lidar_fix_age_s = 0.0;
  double height_fix_age_s = 0.0;
  /// Time of the whole update (pay-outs, FK, certificate, Jacobian), for diagnostics.
  double update_time_us = 0.0;
  bool valid() const { return status != StateStatus::kInvalid; }
};

/// Counters for diagnostics.
struct EstimatorCounters
{
  long winch_states = 0;
  long fk_uncertified_total = 0;
  long pose_fixes = 0, height_fixes = 0;
  long fixes_rejected = 0, fixes_too_old = 0, reanchors = 0;
  long slack_inconsistent = 0;  // slack answer incompatible with the pose: other triplet used
  long fk_implausible = 0;      // certified, but B jumped beyond the speed bound
  long stale_states = 0;        // winch states where a drive had not answered
  long encoder_glitches = 0;    // encoder steps beyond the motor's speed, dropped
  long anchor_refused = 0;      // anchor pay-outs far from the encoders' (a wrong IK branch)
  double update_time_max_us = 0.0;
  double update_time_sum_us = 0.0;
};

class StateEstimator
{
public:
  StateEstimator(const core::Geometry& geometry, const StateEstimatorConfig& config);

  /// The 100 Hz path. Returns the new state (also state()).
  const EstimatedState& onWinchState(const WinchSample& sample);
  FixResult onPoseFix(const PoseFix& fix);
  FixResult onHeightFix(const HeightFix& fix);
  void onSlack(const SlackInput& slack);
  /// Valve opening in [0, 1] from `stamp_s` on (the mass decreases by its flow).
  void onValve(double stamp_s, double opening);
  void setLoadMass(double mass_kg);

  const EstimatedState& state() const { return state_; }
  const EstimatorCounters& counters() const { return counters_; }
  const DrumRadiusEstimator& radii() const { return radius_; }
  const core::KinematicsModel& model() const { return model_; }
  const StateEstimatorConfig& config() const { return config_; }
  double loadMass() const { return mass_kg_; }
  bool anchored() const { return anchored_; }

private:
  struct HistoryEntry
  {
    double t = 0.0;
    core::CableArray turns{};
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    bool has_b = false;
  };
  static constexpr int kHistory = 512;

  bool historyAt(double t, HistoryEntry* out) const;
  /// Sets the cable pay-outs so that B was `b` at the history entry `at` (the slack cable
  /// from dL0 when `slack_known`, else left as it is when `keep_slack`).
  /// A fix's correction: every pay-out shifted along its cable's tangent (the slack cable's
  /// from its measured angle); `at`: the history entry of the fix.
  bool shiftAnchor(const HistoryEntry& at, const Eigen::Vector3d& correction, const char** why);
  bool anchorAt(const HistoryEntry& at, const Eigen::Vector3d& b, bool initial, const char** why);
  /// What a fix at B says about each cable's pay-out.
  struct AnchorPayouts
  {
    core::CableArray payout_m{};
    /// False: no trustworthy length for this cable at B (it keeps its encoder length).
    std::array<bool, core::kNumCables> known{};
    core::RobotState forces;
    /// The cable left out of the IK triplet, and whether it is the detector's slack cable.
    int slack_cable = -1;
    bool consistent = true;
  };
  /// Taut cables: IK of the triplet without the slack cable (if well loaded and their
  /// accelerometer agrees); the others: their taut length plus the extra length that their
  /// measured angle gives. `initial`: cables without a measurement start just taut.
  bool anchorPayouts(const Eigen::Vector3d& b, const SlackInput* slack, bool initial,
                     AnchorPayouts* out) const;
  /// The confident slack answer that describes time t (null when none).
  const SlackInput* slackAt(double t) const;
  FixResult applyFix(double stamp_s, const Eigen::Vector3d& measured,
                     const Eigen::Vector3d& variance, bool xy);
  void tryFirstAnchor(FixResult* result);
  void updateMass(double t);
  /// The steps of onWinchState: the encoders' increments (drum turns; a glitch taken out),
  /// then, once anchored, the pay-outs, the FK at them and the state it gives.
  core::CableArray advanceEncoders(const WinchSample& sample);
  void solveState(double stamp_s, const core::CableArray& d_turns);
  /// FK at the free spans `l0_io`, solved once more at the new forces' wrap and stretch when
  /// they moved L0 (then `l0_io` holds the lengths of the result).
  core::FkResult solveCables(core::CableArray* l0_io) const;
  static bool fkAccepted(const core::FkResult& result);
  /// A certified, plausible FK result becomes the state: B, forces, velocity, Jacobian.
  void acceptFk(const core::FkResult& fk, const core::CableArray& l0, double stamp_s);
  void updateStatus(double t);
  void updateCovariance(double t);
  void shiftHistory(const Eigen::Vector3d& delta);

  core::KinematicsModel model_;
  StateEstimatorConfig config_;
  DrumRadiusEstimator radius_;
  EstimatedState state_;
  EstimatorCounters counters_;

  // Encoders.
  bool have_turns_ = false;
  core::CableArray turns_{};      // drum turns, glitches taken out
  core::CableArray raw_turns_{};  // the last encoder reading (drum turns)
  double last_t_ = 0.0;
  double fresh_t_ = 0.0;  // of the last winch state where every drive answered
  // Cables.
  bool anchored_ = false;
  core::CableArray payout_m_{};
  std::array<core::CableState, core::kNumCables> cable_{};
  core::RobotState fk_state_;  // last certified
  double accepted_t_ = 0.0;     // its time
  bool anchor_step_pending_ = false;  // a fix moved the cables since the last accepted FK
  // Drift of each pay-out since the last x-y / z fix (m, 1-sigma, accumulated linearly).
  core::CableArray drift_xy_m_{};
  core::CableArray drift_z_m_{};
  // Covariance at the last fixes (per axis) and their times.
  Eigen::Vector3d fix_variance_m2_ = Eigen::Vector3d::Constant(1.0);
  double pose_fix_t_ = -1e300, height_fix_t_ = -1e300;
  bool have_pose_fix_ = false, have_height_fix_ = false;
  // The first anchor needs both halves.
  bool pending_pose_ = false, pending_height_ = false;
  PoseFix first_pose_;
  HeightFix first_height_;
  // Per kind of fix: x-y, z.
  std::array<int, 2> consecutive_rejections_{};
  std::array<int, 2> consecutive_outliers_{};  // x-y, z: fixes in a row beyond outlier_sigma
  int stale_states_ = 0;
  double glitch_t_ = -1e300;  // time of the last encoder glitch
  bool provisional_ = false;
  std::array<bool, 2> last_fix_rejected_{};
  // Slack.
  SlackInput slack_;
  bool have_slack_ = false;
  static constexpr int kSlackHistory = 256;
  core::RingBuffer<SlackInput> slack_history_{kSlackHistory};
  // Mass.
  double mass_kg_;
  double valve_opening_ = 0.0;
  double valve_t_ = 0.0;
  bool have_valve_ = false;
  // History of states for fixes stamped in the past.
  core::RingBuffer<HistoryEntry> history_{kHistory};
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_H
