#include "cdpr_printer/core/config.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <Eigen/Geometry>

#include <cmath>
#include <cstdlib>
#include <set>

#ifndef CDPR_PRINTER_CONFIG_DIR
#define CDPR_PRINTER_CONFIG_DIR "config"
#endif

namespace cdpr_printer
{
namespace core
{
namespace
{
WallPlane readWall(const YamlReader& walls, const std::string& name)
{
  const YamlReader wall = walls.child(name);
  WallPlane plane;
  plane.name = name;
  const Eigen::Vector3d normal = wall.vector3("normal");
  const double norm = normal.norm();
  // A theodolite gives a unit normal up to rounding; anything else is a typo.
  if (std::abs(norm - 1.0) > 0.01)
  {
    wall.fail("normal", "must be a unit vector (norm " + formatNumber(norm) + ")");
  }
  plane.normal = normal / norm;
  plane.offset_m = wall.number("d") / norm;
  return plane;
}

LidarMount readLidar(const YamlReader& platform, const std::string& name, double reach_m)
{
  const YamlReader lidar = platform.child(name);
  LidarMount mount;
  mount.position_m = lidar.vector3("position");
  if (mount.position_m.norm() > reach_m)
  {
    lidar.fail("position", "is " + formatNumber(mount.position_m.norm()) +
                               " m from B, farther than the drum (" + formatNumber(reach_m) +
                               " m)");
  }
  return mount;
}

// Cross product z of (b - a) x (c - a) in the horizontal plane.
double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c)
{
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

// True when p is inside the convex hull of the horizontal projections of the pulley axes.
bool insideAnchorHull(const std::array<CableAnchor, kNumCables>& cables, const Eigen::Vector2d& p)
{
  // With 4 points, p is in the hull iff it is in one of the 4 triangles they form.
  for (int skip = 0; skip < kNumCables; ++skip)
  {
    std::array<Eigen::Vector2d, 3> t;
    int n = 0;
    for (int i = 0; i < kNumCables; ++i)
    {
      if (i != skip)
      {
        t[n++] = cables[i].pulley_axis_point.head<2>();
      }
    }
    const double d0 = cross2(t[0], t[1], p);
    const double d1 = cross2(t[1], t[2], p);
    const double d2 = cross2(t[2], t[0], p);
    if ((d0 >= 0 && d1 >= 0 && d2 >= 0) || (d0 <= 0 && d1 <= 0 && d2 <= 0))
    {
      return true;
    }
  }
  return false;
}

std::string vectorText(const Eigen::Vector3d& v)
{
  return "[" + formatNumber(v.x()) + ", " + formatNumber(v.y()) + ", " + formatNumber(v.z()) + "]";
}

/// cable: its data, and the stiffness and weight per length they give (needs gravity).
void readCable(const YamlReader& root, Geometry& g)
{
  const YamlReader cable = root.child("cable");
  g.cable.diameter_m = cable.inRange("diameter", 1e-4, 0.05);
  g.cable.young_modulus_pa = cable.inRange("young_modulus", 1e8, 1e12);
  g.cable.linear_density_kg_per_m = cable.inRange("linear_density", 1e-5, 1.0);
  g.cable.axial_stiffness_n =
      g.cable.young_modulus_pa * M_PI * g.cable.diameter_m * g.cable.diameter_m / 4.0;
  g.cable.weight_per_length_n_per_m = g.cable.linear_density_kg_per_m * g.gravity_m_per_s2;
  g.cable.max_tension_n = cable.inRange("max_tension", 1.0, 1e6, kDefaultMaxTensionN);
}

/// cables: name, pulley axis point A and winch A0 of each, the pulleys apart (needs the
/// pulley radius).
void readAnchors(const YamlReader& root, Geometry& g)
{
  const std::vector<YamlReader> cables = root.sequence("cables");
  if (cables.size() != static_cast<std::size_t>(kNumCables))
  {
    throw ConfigError(root.file(), "cables", std::to_string(cables.size()) + " cables",
                      "the robot has exactly " + std::to_string(kNumCables) + " cables");
  }
  std::set<std::string> names;
  for (int i = 0; i < kNumCables; ++i)
  {
    CableAnchor& anchor = g.cables[i];
    anchor.name = cables[i].text("name");
    if (!names.insert(anchor.name).second)
    {
      cables[i].fail("name", "duplicate cable name");
    }
    anchor.pulley_axis_point = cables[i].vector3("A");
    anchor.winch_point = cables[i].vector3("A0");
    if (!(anchor.pulley_axis_point.z() > anchor.winch_point.z()))
    {
      throw ConfigError(root.file(), cables[i].keyPath("A"), vectorText(anchor.pulley_axis_point),
                        "pulley must be above its winch A0 " + vectorText(anchor.winch_point));
    }
    // The swivel pulley turns about a vertical axis fed from below: the winch-side run is
    // modelled vertical, so A0 must be under A.
    const double offset =
        (anchor.winch_point.head<2>() - anchor.pulley_axis_point.head<2>()).norm();
    if (offset > kMaxWinchAxisOffsetM)
    {
      throw ConfigError(root.file(), cables[i].keyPath("A0"), vectorText(anchor.winch_point),
                        "must be directly below A " + vectorText(anchor.pulley_axis_point) +
                            " (horizontal offset " + formatNumber(offset) + " m > " +
                            formatNumber(kMaxWinchAxisOffsetM) +
                            " m): the cable runs up the pulley's swivel axis");
    }
    for (int j = 0; j < i; ++j)
    {
      const double apart =
          (anchor.pulley_axis_point.head<2>() - g.cables[j].pulley_axis_point.head<2>()).norm();
      if (apart < 2.0 * g.pulley_radius_m)
      {
        throw ConfigError(root.file(), cables[i].keyPath("A"),
                          vectorText(anchor.pulley_axis_point),
                          "swivel axis " + formatNumber(apart) + " m from the one of " +
                              g.cables[j].name + ": two pulleys cannot share a place (need >= " +
                              formatNumber(2.0 * g.pulley_radius_m) + " m, 2 pulley radii)");
      }
    }
  }
}

/// winch: reduction, encoder, drum (needs the cable).
void readWinch(const YamlReader& root, Geometry& g)
{
  const YamlReader winch = root.child("winch");
  g.winch.reduction = winch.inRange("reduction", 1e-4, 1.0);
  g.winch.encoder_counts_per_motor_turn =
      static_cast<int>(winch.integer("encoder_counts_per_motor_turn", 1, 1 << 24));
  g.winch.drum_core_radius_m = winch.inRange("drum_core_radius", 1e-3, 1.0);
  g.winch.drum_width_m = winch.inRange("drum_width", 1e-3, 2.0);
  if (g.winch.drum_width_m < g.cable.diameter_m)
  {
    winch.fail("drum_width", "narrower than the cable diameter");
  }
  g.winch.capacity_m = winch.inRange("capacity", 1.0, 1e5);
}

/// motor: speed limit and torque.
void readMotor(const YamlReader& root, Geometry& g)
{
  const YamlReader motor = root.child("motor");
  g.motor.max_speed_rpm = motor.inRange("max_speed_rpm", 1.0, 1e5);
  g.motor.nominal_torque_nm = motor.inRange("nominal_torque", 1e-4, 1e3);
}

/// platform: the drum, its valve, the mass range and the lidar mounts.
void readPlatform(const YamlReader& root, Geometry& g)
{
  const YamlReader platform = root.child("platform");
  g.platform.empty_mass_kg = platform.inRange("empty_mass", 0.1, 1000.0);
  g.platform.powder_capacity_kg = platform.inRange("powder_capacity", 0.0, 1000.0);
  g.platform.drum_radius_m = platform.inRange("drum_radius", 0.01, 2.0);
  g.platform.drum_height_m = platform.inRange("drum_height", 0.01, 3.0);
  g.platform.valve_below_b_m = platform.inRange("valve_below_B", 0.0, 4.0);
  if (g.platform.valve_below_b_m < g.platform.drum_height_m)
  {
    platform.fail("valve_below_B",
                  "the valve is at the bottom of the drum: must be >= drum_height");
  }
  g.platform.cable_sensor_distance_m = platform.inRange("cable_sensor_distance", 0.0, 2.0);
  g.platform.min_load_mass_kg = g.platform.empty_mass_kg;
  g.platform.max_load_mass_kg = g.platform.empty_mass_kg + g.platform.powder_capacity_kg;
  if (platform.has("mass_range"))
  {
    const Eigen::Vector2d range = platform.interval("mass_range");
    if (!(range[0] > 0.0) || range[1] > 1e4)
    {
      platform.fail("mass_range", "must be [min, max] kg with 0 < min < max <= 10000");
    }
    g.platform.min_load_mass_kg = range[0];
    g.platform.max_load_mass_kg = range[1];
  }
  const double reach = std::hypot(g.platform.drum_radius_m + 0.2, g.platform.valve_below_b_m);
  g.platform.lidar_north = readLidar(platform, "lidar_north", reach);
  g.platform.lidar_south = readLidar(platform, "lidar_south", reach);
  g.platform.lidar_vertical = readLidar(platform, "lidar_vertical", reach);
}

/// walls: WEST, EAST, NORTH planes facing into the room, the EAST window.
void readWalls(const YamlReader& root, Geometry& g)
{
  const YamlReader walls = root.child("walls");
  g.walls.west = readWall(walls, "WEST");
  g.walls.east = readWall(walls, "EAST");
  g.walls.north = readWall(walls, "NORTH");
  if (!(g.walls.west.normal.x() > 0.9))
  {
    walls.child("WEST").fail("normal", "WEST normal must point into the room (+x)");
  }
  if (!(g.walls.east.normal.x() < -0.9))
  {
    walls.child("EAST").fail("normal", "EAST normal must point into the room (-x)");
  }
  if (!(g.walls.north.normal.y() < -0.9))
  {
    walls.child("NORTH").fail("normal", "NORTH normal must point into the room (-y)");
  }
  const YamlReader window = walls.child("EAST_window");
  const Eigen::Vector2d window_y = window.interval("y");
  const Eigen::Vector2d window_z = window.interval("z");
  g.walls.east_window = {window_y[0], window_y[1], window_z[0], window_z[1],
                         window.inRange("depth", 0.0, 2.0)};
}

/// workspace: the box B stays in, above the floor.
void readWorkspace(const YamlReader& root, Geometry& g)
{
  const YamlReader workspace = root.child("workspace");
  const Eigen::Vector2d wx = workspace.interval("x");
  const Eigen::Vector2d wy = workspace.interval("y");
  const Eigen::Vector2d wz = workspace.interval("z");
  g.workspace.min_m = Eigen::Vector3d(wx[0], wy[0], wz[0]);
  g.workspace.max_m = Eigen::Vector3d(wx[1], wy[1], wz[1]);
  g.workspace.nominal_height_m = workspace.inRange("nominal_height", wz[0], wz[1]);
  // The reference machine allows B down to 0.60 m although its valve hangs 0.75 m below B:
  // the lowest poses are only reachable above a floor pit or with the drum removed, so only
  // the floor itself is a hard limit here; the controller keeps the valve above the structure.
  if (!(wz[0] > 0.0))
  {
    workspace.fail("z", wz[0], "B must stay above the floor (z > 0)");
  }
}

Geometry readGeometry(const YamlReader& root)
{
  Geometry g;
  g.source = root.file();
  g.gravity_m_per_s2 = root.inRange("gravity", 9.7, 9.9);
  readCable(root, g);
  g.pulley_radius_m = root.child("pulley").inRange("radius", 1e-3, 0.5);
  readAnchors(root, g);
  readWinch(root, g);
  readMotor(root, g);
  readPlatform(root, g);
  readWalls(root, g);
  readWorkspace(root, g);
  root.rejectUnknownKeys();
  return g;
}
}  // namespace

void validateGeometry(const Geometry& g)
{
  const std::string& file = g.source.empty() ? std::string("(geometry)") : g.source;
  // Pulleys and winches hang on the walls, inside the room: a point behind a wall plane is
  // a sign error or a typo in the survey.
  for (int i = 0; i < kNumCables; ++i)
  {
    const CableAnchor& anchor = g.cables[i];
    const std::string key = "cables[" + std::to_string(i) + "]";
    for (const WallPlane* wall : {&g.walls.west, &g.walls.east, &g.walls.north})
    {
      const double pulley_clearance = wall->signedDistance(anchor.pulley_axis_point);
      if (pulley_clearance < g.pulley_radius_m)
      {
        throw ConfigError(file, key + ".A", vectorText(anchor.pulley_axis_point),
                          "pulley outside the " + wall->name + " wall plane (wheel " +
                              formatNumber(pulley_clearance) + " m inside it, needs >= " +
                              formatNumber(g.pulley_radius_m) + " m, the pulley radius)");
      }
      if (wall->signedDistance(anchor.winch_point) < 0.0)
      {
        throw ConfigError(file, key + ".A0", vectorText(anchor.winch_point),
                          "winch outside the " + wall->name + " wall plane (" +
                              formatNumber(wall->signedDistance(anchor.winch_point)) + " m)");
      }
    }
  }
  // Every corner of the workspace must be inside the room, under the pulleys, and inside the
  // anchors' horizontal hull: a suspended robot cannot hold B anywhere else.
  for (int corner = 0; corner < 8; ++corner)
  {
    const Eigen::Vector3d p((corner & 1) ? g.workspace.max_m.x() : g.workspace.min_m.x(),
                            (corner & 2) ? g.workspace.max_m.y() : g.workspace.min_m.y(),
                            (corner & 4) ? g.workspace.max_m.z() : g.workspace.min_m.z());
    for (const WallPlane* wall : {&g.walls.west, &g.walls.east, &g.walls.north})
    {
      // The drum (radius drum_radius around B) must stay clear of the wall.
      if (wall->signedDistance(p) < g.platform.drum_radius_m)
      {
        throw ConfigError(file, "workspace", "corner " + vectorText(p),
                          "outside the " + wall->name + " wall (or closer than the drum radius)");
      }
    }
    if (!insideAnchorHull(g.cables, p.head<2>()))
    {
      throw ConfigError(file, "workspace", "corner " + vectorText(p),
                        "outside the horizontal hull of the pulley axes");
    }
    for (int i = 0; i < kNumCables; ++i)
    {
      const CableAnchor& anchor = g.cables[i];
      if (p.z() >= anchor.pulley_axis_point.z() - g.pulley_radius_m)
      {
        throw ConfigError(file, "workspace", "corner " + vectorText(p),
                          "not below the pulley of " + anchor.name);
      }
      // The pay-out is largest at a corner (distance is convex); the straight chord from A
      // plus a full half wrap and the winch-side run bounds it (the sag adds < 0.1 %).
      const double payout = (p - anchor.pulley_axis_point).norm() + M_PI * g.pulley_radius_m +
                            (anchor.pulley_axis_point.z() - anchor.winch_point.z());
      if (payout > g.winch.capacity_m)
      {
        throw ConfigError(file, "cables[" + std::to_string(i) + "].A",
                          vectorText(anchor.pulley_axis_point),
                          "pay-out up to " + formatNumber(payout) + " m at workspace corner " +
                              vectorText(p) + " exceeds winch.capacity (" +
                              formatNumber(g.winch.capacity_m) + " m)");
      }
    }
  }
  if (!(g.cable.max_tension_n > 0.0) ||
      !(g.platform.min_load_mass_kg > 0.0 &&
        g.platform.min_load_mass_kg < g.platform.max_load_mass_kg))
  {
    throw ConfigError(file, "cable.max_tension / platform.mass_range",
                      formatNumber(g.cable.max_tension_n),
                      "max tension must be > 0 and the mass range 0 < min < max");
  }
}

Geometry loadGeometryString(const std::string& yaml_text, const std::string& source_name)
{
  const Geometry g = readGeometry(YamlReader::fromString(yaml_text, source_name));
  validateGeometry(g);
  return g;
}

Geometry loadGeometryFile(const std::string& path)
{
  const Geometry g = readGeometry(YamlReader::fromFile(path));
  validateGeometry(g);
  return g;
}

std::string configPath(const std::string& relative)
{
  // The environment wins so that an installed package or a test can point elsewhere.
  const char* dir = std::getenv("CDPR_PRINTER_CONFIG_DIR");
  return std::string(dir != nullptr && *dir != '\0' ? dir : CDPR_PRINTER_CONFIG_DIR) + "/" +
         relative;
}

std::string defaultGeometryPath()
{
  return configPath("geometry/reference.yaml");
}

}  // namespace core
}  // namespace cdpr_printer
