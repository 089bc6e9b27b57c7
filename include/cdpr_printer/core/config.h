// Typed, validated description of the machine (the geometry file).
// One loader for the whole project: every node, tool and test gets its
// numbers from here, so a value is checked once, where it is read.
#ifndef CDPR_PRINTER_CORE_CONFIG_H
#define CDPR_PRINTER_CORE_CONFIG_H

#include <Eigen/Core>

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace core
{
/// Number of cables of the robot. The kinematics use fixed-size types.
constexpr int kNumCables = 4;

struct CableProperties
{
  double diameter_m;
  double young_modulus_pa;
  double linear_density_kg_per_m;
  /// Derived: E * pi * d^2 / 4 (N).
  double axial_stiffness_n;
  /// Derived: linear density * gravity (N/m).
  double weight_per_length_n_per_m;
  /// Working limit of the tension anywhere in a cable (N); an answer that needs more is not
  /// a state of the machine. Optional key cable.max_tension, default kDefaultMaxTensionN.
  double max_tension_n;
};

/// A third of the breaking load of the 3 mm Dyneema cable (about 9 kN).
constexpr double kDefaultMaxTensionN = 3000.0;

struct CableAnchor
{
  std::string name;
  /// Point of the pulley's swivel axis at the height of the wheel's axis (m).
  Eigen::Vector3d pulley_axis_point;
  /// Winch drum point (m).
  Eigen::Vector3d winch_point;
};

struct WinchConfig
{
  /// Winch drum turns per motor turn (4/459).
  double reduction;
  int encoder_counts_per_motor_turn;
  double drum_core_radius_m;
  double drum_width_m;
  double capacity_m;
};

struct MotorConfig
{
  double max_speed_rpm;
  double nominal_torque_nm;
};

struct LidarMount
{
  /// Lidar centre in the drum frame (origin B, z along the drum axis, up).
  Eigen::Vector3d position_m;
};

struct PlatformConfig
{
  double empty_mass_kg;
  double powder_capacity_kg;
  double drum_radius_m;
  double drum_height_m;
  double valve_below_b_m;
  double cable_sensor_distance_m;
  /// Load masses the kinematics accept (kg): optional key platform.mass_range [min, max],
  /// default [empty_mass, empty_mass + powder_capacity] (the drum cannot weigh anything else).
  double min_load_mass_kg;
  double max_load_mass_kg;
  LidarMount lidar_north;
  LidarMount lidar_south;
  LidarMount lidar_vertical;
};

/// Wall plane n.p = d, n a unit normal pointing into the room.
struct WallPlane
{
  std::string name;
  Eigen::Vector3d normal;
  double offset_m;
  /// Signed distance of p from the plane, positive inside the room.
  double signedDistance(const Eigen::Vector3d& p) const { return normal.dot(p) - offset_m; }
};

/// Recess in the EAST wall, `depth_m` behind its plane.
struct WallWindow
{
  double y_min_m, y_max_m;
  double z_min_m, z_max_m;
  double depth_m;
};

struct WallsConfig
{
  WallPlane west;
  WallPlane east;
  WallPlane north;
  WallWindow east_window;
};

struct WorkspaceConfig
{
  Eigen::Vector3d min_m;
  Eigen::Vector3d max_m;
  double nominal_height_m;
  bool contains(const Eigen::Vector3d& p) const
  {
    return (p.array() >= min_m.array()).all() && (p.array() <= max_m.array()).all();
  }
};

struct Geometry
{
  double gravity_m_per_s2;
  CableProperties cable;
  double pulley_radius_m;
  std::array<CableAnchor, kNumCables> cables;
  WinchConfig winch;
  MotorConfig motor;
  PlatformConfig platform;
  WallsConfig walls;
  WorkspaceConfig workspace;
  /// File it was read from (for messages); empty when built in code.
  std::string source;
};

/// Raised for any invalid configuration. what() names the file, the key,
/// the offending value and the reason, e.g.
///   "geometry.yaml: pulley.radius = -0.01: must be > 0".
class ConfigError : public std::runtime_error
{
public:
  ConfigError(const std::string& file, const std::string& key, const std::string& value,
              const std::string& reason);
  const std::string& file() const { return file_; }
  const std::string& key() const { return key_; }
  const std::string& value() const { return value_; }
  const std::string& reason() const { return reason_; }

private:
  std::string file_, key_, value_, reason_;
};

/// Largest horizontal offset of a winch point A0 from its pulley's swivel axis (m): the
/// cable must come up along the axis for the pulley model to hold.
constexpr double kMaxWinchAxisOffsetM = 0.005;

/// Reads and validates a geometry file. Throws ConfigError. Unknown and duplicate keys are
/// errors; cable.max_tension and platform.mass_range are optional.
Geometry loadGeometryFile(const std::string& path);
/// Same, from YAML text; `source_name` is used in messages.
Geometry loadGeometryString(const std::string& yaml_text, const std::string& source_name);
/// Checks the physical consistency of an already built Geometry. Throws ConfigError.
void validateGeometry(const Geometry& geometry);

/// Path of a file shipped in the package's config/ directory, e.g. "sim/plant.yaml". The
/// directory is the CDPR_PRINTER_CONFIG_DIR environment variable when set (an installed
/// package, a test), else the source tree's config/ (compile definition).
std::string configPath(const std::string& relative);
/// configPath("geometry/reference.yaml"): the reference machine.
std::string defaultGeometryPath();

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_CONFIG_H
