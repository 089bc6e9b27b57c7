#include "cdpr_printer/estimation/state_estimator_config.h"

#include <cmath>

namespace cdpr_printer
{
namespace estimation
{
StateEstimatorConfig loadStateEstimatorConfig(const core::YamlReader& root,
                                              const core::Geometry& geometry)
{
  const core::YamlReader r = root.child("kinematics");
  StateEstimatorConfig c;
  c.source = root.file();
  c.reduction = geometry.winch.reduction;
  c.max_motor_speed_rad_s = geometry.motor.max_speed_rpm * 2.0 * M_PI / 60.0;
  const double core_radius = geometry.winch.drum_core_radius_m;
  Eigen::Vector2d range(core_radius, core_radius + 0.12);
  if (r.has("drum_radius_range"))
  {
    range = r.interval("drum_radius_range");
    if (range[0] < 0.5 * core_radius)
    {
      r.fail("drum_radius_range", "must not start below half the drum core radius (" +
                                      core::formatNumber(core_radius) + " m, geometry)");
    }
  }
  c.radius.min_radius_m = range[0];
  c.radius.max_radius_m = range[1];
  c.radius.initial_radius_m = r.inRange("initial_drum_radius", range[0], range[1]);
  c.estimate_radius = r.boolean("estimate_radius", true);
  if (r.has("radius_estimator"))
  {
    const core::YamlReader e = r.child("radius_estimator");
    c.radius.initial_relative_sigma =
        e.inRange("initial_relative_sigma", 1e-4, 1.0, c.radius.initial_relative_sigma);
    c.radius.min_payout_change_m =
        e.inRange("min_payout_change", 0.005, 5.0, c.radius.min_payout_change_m);
    c.radius.payout_sigma_m = e.inRange("payout_sigma", 1e-5, 0.1, c.radius.payout_sigma_m);
    c.radius.window =
        static_cast<int>(e.integer("window", 3, kMaxRadiusWindow, c.radius.window));
    c.radius.min_fixes =
        static_cast<int>(e.integer("min_fixes", 2, c.radius.window, c.radius.min_fixes));
    c.radius.max_relative_step =
        e.inRange("max_relative_step", 1e-4, 1.0, c.radius.max_relative_step);
  }
  c.empty_mass_kg = geometry.platform.empty_mass_kg;
  const double full = geometry.platform.empty_mass_kg + geometry.platform.powder_capacity_kg;
  c.initial_mass_kg = r.inRange("initial_mass", c.empty_mass_kg, full, full);
  c.powder_flow_rate_kg_s = r.inRange("powder_flow_rate", 0.0, 10.0, c.powder_flow_rate_kg_s);
  c.max_uncertified = static_cast<int>(r.integer("max_uncertified", 1, 100000, c.max_uncertified));
  c.fix_degraded_age_s = r.inRange("fix_degraded_age", 0.1, 600.0, c.fix_degraded_age_s);
  c.fix_invalid_age_s = r.inRange("fix_invalid_age", 0.1, 3600.0, c.fix_invalid_age_s);
  if (!(c.fix_invalid_age_s > c.fix_degraded_age_s))
  {
    r.fail("fix_invalid_age", "must be above fix_degraded_age");
  }
  c.height_fix_invalid_age_s =
      r.inRange("height_fix_invalid_age", 0.1, 3600.0, c.height_fix_invalid_age_s);
  if (!(c.height_fix_invalid_age_s > c.fix_degraded_age_s))
  {
    r.fail("height_fix_invalid_age", "must be above fix_degraded_age");
  }
  c.slack_timeout_s = r.inRange("slack_timeout", 0.01, 600.0, c.slack_timeout_s);
  c.max_innovation_m = r.inRange("max_innovation", 0.001, 10.0, c.max_innovation_m);
  c.reanchor_after_rejections = static_cast<int>(
      r.integer("reanchor_after_rejections", 1, 1000, c.reanchor_after_rejections));
  c.process_noise_m2_s = r.inRange("process_noise", 0.0, 1.0, c.process_noise_m2_s);
  c.min_fix_sigma_m = r.inRange("min_fix_sigma", 1e-6, 1.0, c.min_fix_sigma_m);
  c.speed_bound_m_s = r.inRange("speed_bound", 0.0, 10.0, c.speed_bound_m_s);
  c.min_anchor_tension_n = r.inRange("min_anchor_tension", 0.0, 1e4, c.min_anchor_tension_n);
  c.taut_gamma_tolerance_rad =
      r.inRange("taut_gamma_tolerance_deg", 0.01, 45.0, c.taut_gamma_tolerance_rad * 180.0 / M_PI) *
      M_PI / 180.0;
  c.slack_lag_s = r.inRange("slack_lag", 0.0, 5.0, c.slack_lag_s);
  c.max_step_jump_m = r.inRange("max_step_jump", 1e-4, 10.0, c.max_step_jump_m);
  c.min_fix_gain = r.inRange("min_fix_gain", 0.0, 1.0, c.min_fix_gain);
  c.outlier_sigma = r.inRange("outlier_sigma", 0.0, 100.0, c.outlier_sigma);
  c.provisional_extra_length_m =
      r.inRange("provisional_extra_length", 0.0, 0.2, c.provisional_extra_length_m);
  c.max_stale_states =
      static_cast<int>(r.integer("max_stale_states", 0, 100000, c.max_stale_states));
  c.max_extra_length_m = r.inRange("max_extra_length", 0.001, 5.0, c.max_extra_length_m);
  r.rejectUnknownKeys();
  return c;
}

StateEstimatorConfig loadStateEstimatorConfigFile(const std::string& path,
                                                  const core::Geometry& geometry)
{
  return loadStateEstimatorConfig(core::YamlReader::fromFile(path), geometry);
}

}  // namespace estimation
}  // namespace cdpr_printer
