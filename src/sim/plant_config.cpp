#include "cdpr_printer/sim/plant_config.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <cmath>
#include <cstdlib>

namespace cdpr_printer
{
namespace sim
{
namespace
{
PlantConfig readPlantConfig(const core::YamlReader& root, const core::Geometry& geometry)
{
  const core::YamlReader p = root.child("plant");
  PlantConfig c;
  c.source = root.file();
  c.seed = static_cast<std::uint64_t>(p.integer("seed", 0, 4294967295L));

  const core::YamlReader ch = p.child("chain");
  c.chain.segments = static_cast<int>(ch.integer("segments", 2, kMaxChainSegments));
  c.chain.slack_tension_threshold_n = ch.positive("slack_tension_threshold_n");
  c.chain.position_tolerance_m = ch.inRange("position_tolerance_m", 1e-14, 1e-4);
  c.chain.force_tolerance_n = ch.inRange("force_tolerance_n", 1e-9, 1.0);
  c.chain.max_evaluations = static_cast<int>(ch.integer("max_evaluations", 10, 100000));
  c.chain.max_pulley_iterations = static_cast<int>(ch.integer("max_pulley_iterations", 1, 1000));
  c.chain.pulley_tolerance_m = ch.inRange("pulley_tolerance_m", 1e-14, 1e-4);

  const core::YamlReader co = p.child("coiling");
  c.coiling.cable_length_m = co.positive("cable_length");
  if (c.coiling.cable_length_m > geometry.winch.capacity_m)
  {
    co.fail("cable_length", "must not exceed winch.capacity of the geometry (" +
                                core::formatNumber(geometry.winch.capacity_m) + " m)");
  }
  c.coiling.layer_fill = co.inRange("layer_fill", 0.1, 1.0);
  c.coiling.layer_turns_spread = co.inRange("layer_turns_spread", 0.0, 0.9);
  c.coiling.layer_pitch_factor = co.inRange("layer_pitch_factor", 0.5, 1.5);
  c.coiling.layer_pitch_spread = co.inRange("layer_pitch_spread", 0.0, 0.9);
  c.coiling.layer_bulge_max = co.inRange("layer_bulge_max", 0.0, 1.0);
  c.coiling.climb_turns = co.inRange("climb_turns", 0.05, 5.0);

  const core::YamlReader d = p.child("drum");
  c.drum.swing_damping_ratio = d.inRange("swing_damping_ratio", 0.0, 2.0);
  c.drum.yaw_amplitude_rad = d.inRange("yaw_amplitude_deg", 0.0, 45.0) * M_PI / 180.0;
  c.drum.yaw_period_s = d.positive("yaw_period_s");
  c.drum.yaw_response_time_s = d.positive("yaw_response_time_s");
  c.drum.powder_bulk_density_kg_per_m3 = d.positive("powder_bulk_density");
  c.drum.integrator_step_s = d.inRange("integrator_step_s", 1e-5, 0.02);

  const core::YamlReader pw = p.child("powder");
  c.powder.flow_rate_kg_per_s = pw.nonNegative("flow_rate");
  c.powder.initial_mass_kg = pw.nonNegative("initial_mass");
  if (c.powder.initial_mass_kg > geometry.platform.powder_capacity_kg)
  {
    pw.fail("initial_mass", "must not exceed platform.powder_capacity of the geometry (" +
                                core::formatNumber(geometry.platform.powder_capacity_kg) + " kg)");
  }
  // The powder column must fit in the drum, or the mass properties are meaningless.
  const double column_m = geometry.platform.powder_capacity_kg /
                          (c.drum.powder_bulk_density_kg_per_m3 * M_PI *
                           geometry.platform.drum_radius_m * geometry.platform.drum_radius_m);
  if (column_m > geometry.platform.drum_height_m)
  {
    d.fail("powder_bulk_density", "the powder capacity would not fit in the drum (column " +
                                      core::formatNumber(column_m) + " m > drum_height)");
  }

  c.equilibrium_every_n_steps = static_cast<int>(p.integer("equilibrium_every_n_steps", 1, 100));
  c.motion_filter_time_constant_s = p.inRange("motion_filter_time_constant_s", 0.0, 10.0);
  root.rejectUnknownKeys();
  return c;
}
}  // namespace

PlantConfig loadPlantConfigFile(const std::string& path, const core::Geometry& geometry)
{
  return readPlantConfig(core::YamlReader::fromFile(path), geometry);
}

PlantConfig loadPlantConfigString(const std::string& yaml_text, const std::string& source_name,
                                  const core::Geometry& geometry)
{
  return readPlantConfig(core::YamlReader::fromString(yaml_text, source_name), geometry);
}

std::string defaultPlantConfigPath()
{
  return core::configPath("sim/plant.yaml");
}

}  // namespace sim
}  // namespace cdpr_printer
