// Configuration of the simulated drum sensors, the room and the deposition
// (config/sim/sensors.yaml, top-level key `sensors`), read through
// core::YamlReader: every bad value is a core::ConfigError (file, key, value,
// reason).
#ifndef CDPR_PRINTER_SIM_SENSORS_CONFIG_H
#define CDPR_PRINTER_SIM_SENSORS_CONFIG_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/cable_accel_sim.h"
#include "cdpr_printer/sim/deposition.h"
#include "cdpr_printer/sim/distance_sensor_sim.h"
#include "cdpr_printer/sim/environment_sim.h"
#include "cdpr_printer/sim/imu_sim.h"
#include "cdpr_printer/sim/lidar_sim.h"
#include "cdpr_printer/sim/room.h"

#include <cstdint>
#include <string>

namespace cdpr_printer
{
namespace sim
{
struct SensorsConfig
{
  std::uint64_t seed = 1;
  RoomConfig room;
  LidarConfig lidar_north, lidar_south, lidar_vertical;
  ImuConfig imu;
  CableAccelConfig cable_accel;
  DistanceSensorConfig distance;
  EnvironmentConfig environment;
  DepositionConfig deposition;
  std::string source;
};

/// Built-in defaults, with the lidar mounts, drum masks and valve position taken from the
/// geometry (what the shipped sensors.yaml also gives).
SensorsConfig defaultSensorsConfig(const core::Geometry& geometry);

/// Drum masks of a lidar: the drum body (radius r) from B down to drum_height, and the valve
/// (valve_radius) from there to valve_below_B.
std::vector<DrumMaskCylinder> drumMasks(const core::Geometry& geometry, double body_radius_m,
                                        double valve_radius_m);

/// Reads and validates a sensors file against the geometry. Throws core::ConfigError.
SensorsConfig loadSensorsConfigFile(const std::string& path, const core::Geometry& geometry);
SensorsConfig loadSensorsConfigString(const std::string& yaml_text, const std::string& source_name,
                                      const core::Geometry& geometry);
/// config/sim/sensors.yaml (the CDPR_PRINTER_CONFIG_DIR environment variable wins).
std::string defaultSensorsConfigPath();

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_SENSORS_CONFIG_H
