// The state estimator's settings: the `kinematics:` section of an estimation file, checked at
// load against the geometry.
#ifndef CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_CONFIG_H
#define CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_CONFIG_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"
#include "cdpr_printer/estimation/drum_radius_estimator.h"

#include <cmath>
#include <string>

namespace cdpr_printer
{
namespace estimation
{
struct StateEstimatorConfig
{
  DrumRadiusConfig radius;
  /// false: the radii stay at their initial value (to show what the estimator brings).
  bool estimate_radius = true;
  double initial_mass_kg = 60.0;
  /// Empty drum: the mass never goes below it.
  double empty_mass_kg = 10.0;
  double powder_flow_rate_kg_s = 0.0056;
  /// Consecutive uncertified FK results (the last certified state is kept) before invalid.
  int max_uncertified = 10;
  /// Age of the last x-y (or z) fix beyond which the state is degraded / invalid (s).
  double fix_degraded_age_s = 3.0;
  double fix_invalid_age_s = 10.0;
  /// The same for z: longer, because the floor can be hidden by the print itself for a while
  /// (the vertical lidar along the ridge), and the encoders with the x-y fixes keep z (the
  /// three taut lengths fix B; the radii are estimated on the x-y fixes).
  double height_fix_invalid_age_s = 60.0;
  /// No confident slack answer for this long: slack detection lost (s).
  double slack_timeout_s = 0.5;
  /// A fix further than this from the estimate is refused (m) ...
  double max_innovation_m = 0.05;
  /// ... unless this many in a row were: then the state is re-anchored on it.
  int reanchor_after_rejections = 3;
  /// Random walk of B between fixes (m^2/s), beyond the drum-radius drift.
  double process_noise_m2_s = 1e-8;
  /// Floor of a fix's standard deviation (m).
  double min_fix_sigma_m = 0.002;
  /// A taut cable is re-anchored on a fix only when its IK tension is at least this (N): a
  /// barely loaded cable's length is hypersensitive to B (5 mm of sag at 1 N on 3.8 m).
  double min_anchor_tension_n = 10.0;
  /// A cable of the IK triplet whose gamma_t - gamma_m exceeds this is not taut (rad).
  double taut_gamma_tolerance_rad = 2.0 * M_PI / 180.0;
  /// The slack detector's answers describe the cables this much earlier (its low-pass) (s).
  double slack_lag_s = 0.3;
  /// Search range of the extra-length inversion (m).
  double max_extra_length_m = 0.3;
  /// Extra length given to the cable outside the IK triplet on a first anchor made before any
  /// slack answer (m): slack enough to carry nothing, so that B stays where the fix is.
  double provisional_extra_length_m = 0.01;
  /// Floor of the Kalman gain of a fix: the encoders' drift is systematic, not a random walk.
  double min_fix_gain = 0.3;
  /// A fix whose innovation exceeds this many standard deviations (state and fix together)
  /// has its gain scaled by outlier_sigma / (its number of sigmas), a Huber weight: one bad
  /// scan moves B a little. From the third such fix in a row it is drift: full gain. 0: off.
  double outlier_sigma = 2.5;
  /// Consecutive winch states with a drive that did not answer, before the state is degraded.
  int max_stale_states = 3;
  /// An FK result further than speed_bound x dt + this from the last state is refused (m).
  double max_step_jump_m = 0.01;
  /// Bound of B's speed (m/s): how far the older half of the first fix may be off.
  double speed_bound_m_s = 0.1;
  /// Geometry-derived: drum turns per motor turn.
  double reduction = 4.0 / 459.0;
  /// Geometry-derived: the motors' top speed (rad/s); an encoder step beyond it (with a
  /// margin) is a glitch (a drive that restarted, a corrupt frame), not motion.
  double max_motor_speed_rad_s = 4000.0 * 2.0 * M_PI / 60.0;
  std::string source;
};

/// The `kinematics:` section of an estimation file, checked against the geometry (drum
/// radii, masses). Throws core::ConfigError naming file, key, value and reason.
StateEstimatorConfig loadStateEstimatorConfig(const core::YamlReader& root,
                                              const core::Geometry& geometry);
StateEstimatorConfig loadStateEstimatorConfigFile(const std::string& path,
                                                  const core::Geometry& geometry);

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_STATE_ESTIMATOR_CONFIG_H
