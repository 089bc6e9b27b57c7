// Parameters of the simulated plant (config/sim/plant.yaml), read through core::YamlReader.
// The machine's geometry stays in core::Geometry; this file only holds what the simulator
// invents about the real machine: chain discretisation, coiling irregularity, drum dynamics,
// powder flow and the random seed.
#ifndef CDPR_PRINTER_SIM_PLANT_CONFIG_H
#define CDPR_PRINTER_SIM_PLANT_CONFIG_H

#include "cdpr_printer/core/config.h"

#include <cstdint>
#include <string>

namespace cdpr_printer
{
namespace sim
{
/// Largest number of chain segments per cable (fixed-size storage in the hot path).
constexpr int kMaxChainSegments = 128;

struct ChainConfig
{
  /// Elastic segments per cable, pulley exit U to B.
  int segments = 20;
  /// A cable whose tension at B is below this is reported slack (N).
  double slack_tension_threshold_n = 10.0;
  /// NLopt stops when B moves less than this between iterations (m).
  double position_tolerance_m = 1e-10;
  /// Equilibrium accepted when |grad of the energy| (net force on B) is below this (N).
  double force_tolerance_n = 1e-3;
  /// NLopt evaluation budget per minimisation.
  int max_evaluations = 400;
  /// Outer iterations of the pulley wrap (U from the cable direction) per solve.
  int max_pulley_iterations = 30;
  /// Pulley iteration stops when every U moved less than this (m).
  double pulley_tolerance_m = 1e-7;
};

struct CoilingConfig
{
  /// Total cable length on each winch (wound + paid out), m.
  double cable_length_m = 40.0;
  /// The unguided cable heaps up: a layer covers only this mean fraction of the drum width.
  double layer_fill = 0.40;
  /// Turns per layer = (drum width / cable diameter) * fill * (1 + spread * u), u in [-1, 1].
  double layer_turns_spread = 0.35;
  /// Radial rise per layer = diameter * pitch_factor * (1 + pitch_spread * u).
  double layer_pitch_factor = 0.87;
  double layer_pitch_spread = 0.3;
  /// Extra rise inside a layer (cable riding on itself), up to this fraction of a diameter.
  double layer_bulge_max = 0.3;
  /// Turns over which the cable climbs to the next layer.
  double climb_turns = 1.0;
};

struct DrumDynamicsConfig
{
  /// Damping ratio of the small swing oscillation.
  double swing_damping_ratio = 0.03;
  /// Bound of the slowly varying rotation about the vertical (rad) and its main period (s).
  double yaw_amplitude_rad = 0.0524;
  double yaw_period_s = 90.0;
  /// Time constant with which the drum follows that rotation (s).
  double yaw_response_time_s = 3.0;
  /// Bulk density of the powder (sets the powder column height and centre of mass), kg/m^3.
  double powder_bulk_density_kg_per_m3 = 1500.0;
  /// Fixed RK4 step of the pendulum (the plant step is cut into such sub-steps), s.
  double integrator_step_s = 0.002;
};

struct PowderConfig
{
  /// Flow through the fully open valve, kg/s.
  double flow_rate_kg_per_s = 0.01;
  /// Powder mass at start (kg); refill() fills to the platform's powder capacity.
  double initial_mass_kg = 50.0;
};

struct PlantConfig
{
  std::uint64_t seed = 1;
  ChainConfig chain;
  CoilingConfig coiling;
  DrumDynamicsConfig drum;
  PowderConfig powder;
  /// Solve the equilibrium every n plant steps (1 = each step).
  int equilibrium_every_n_steps = 1;
  /// First-order filter on the finite-difference velocity and acceleration of B (s).
  double motion_filter_time_constant_s = 0.03;
  /// File it was read from (for messages).
  std::string source;
};

/// Reads config/sim/plant.yaml (top-level key `plant`), checked against the geometry
/// (cable length within the winch capacity, initial powder within the drum capacity).
/// Throws core::ConfigError.
PlantConfig loadPlantConfigFile(const std::string& path, const core::Geometry& geometry);
PlantConfig loadPlantConfigString(const std::string& yaml_text, const std::string& source_name,
                                  const core::Geometry& geometry);

/// config/sim/plant.yaml of the source tree.
std::string defaultPlantConfigPath();

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_PLANT_CONFIG_H
