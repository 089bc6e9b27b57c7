#include "cdpr_printer/sim/sensors_config.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <cmath>
#include <cstdlib>
#include <initializer_list>
#include <string>

namespace cdpr_printer
{
namespace sim
{
using core::YamlReader;

namespace
{
Eigen::Quaterniond fromRpyDeg(const Eigen::Vector3d& rpy_deg)
{
  const Eigen::Vector3d r = rpy_deg * M_PI / 180.0;
  return Eigen::Quaterniond(Eigen::AngleAxisd(r.z(), Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(r.y(), Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(r.x(), Eigen::Vector3d::UnitX()));
}

Eigen::Vector2d intervalIn(const YamlReader& r, const std::string& key, double lo, double hi)
{
  const Eigen::Vector2d v = r.interval(key);
  if (v[0] < lo || v[1] > hi)
  {
    r.fail(key, "must lie within [" + core::formatNumber(lo) + ", " + core::formatNumber(hi) + "]");
  }
  return v;
}

void readRoom(const YamlReader& r, const core::Geometry& g, RoomConfig* c)
{
  c->ceiling_height_m = r.inRange("ceiling_height", 2.0, 30.0, c->ceiling_height_m);
  c->south_end_y_m = r.inRange("south_end_y", -100.0, g.workspace.min_m.y(), c->south_end_y_m);
  if (r.has("people"))
  {
    const YamlReader p = r.child("people");
    c->people_count = static_cast<int>(p.integer("count", 0, 100, c->people_count));
    c->person_radius_m = p.inRange("radius", 0.05, 1.0, c->person_radius_m);
    c->person_height_m = p.inRange("height", 0.3, 2.5, c->person_height_m);
    if (p.has("zone_x"))
    {
      c->public_x_m = p.interval("zone_x");
    }
    if (p.has("zone_y"))
    {
      c->public_y_m = p.interval("zone_y");
    }
    if (p.has("speed"))
    {
      c->walk_speed_m_per_s = intervalIn(p, "speed", 0.0, 5.0);
    }
    if (p.has("pause"))
    {
      c->pause_s = intervalIn(p, "pause", 0.0, 3600.0);
    }
  }
  if (r.has("light_barrier"))
  {
    const YamlReader b = r.child("light_barrier");
    c->barrier_y_m = b.number("y", c->barrier_y_m);
    // The drum itself must never cut the barrier: it lies south of the drum's reach.
    const double reach = g.workspace.min_m.y() - g.platform.drum_radius_m;
    if (!(c->barrier_y_m < reach))
    {
      b.fail("y", "must be south of the workspace minus the drum radius (< " +
                      core::formatNumber(reach) + ")");
    }
    if (b.has("x"))
    {
      c->barrier_x_m = b.interval("x");
    }
    c->barrier_height_m = b.inRange("height", 0.1, 5.0, c->barrier_height_m);
  }
  if (r.has("people") && c->people_count > 0 &&
      !(c->public_y_m[1] + c->person_radius_m < c->barrier_y_m))
  {
    r.child("people").fail("zone_y", "visitors must stay south of the light barrier (y < " +
                                         core::formatNumber(c->barrier_y_m) + " - radius)");
  }
  c->intrusions.clear();
  if (r.has("intrusions"))
  {
    for (const YamlReader& e : r.sequence("intrusions"))
    {
      Intrusion in;
      in.start_s = e.nonNegative("start");
      in.duration_s = e.inRange("duration", 0.1, 600.0);
      in.x_m = e.number("x");
      in.depth_m = e.inRange("depth", 0.0, 10.0, in.depth_m);
      c->intrusions.push_back(in);
    }
  }
}

void readLidarCommon(const YamlReader& r, const core::Geometry& g, LidarConfig* c,
                     double* core_radius, double* valve_radius)
{
  c->points_per_revolution =
      static_cast<int>(r.integer("points_per_revolution", 8, 8192, c->points_per_revolution));
  c->rate_hz = r.inRange("rate", 0.1, 20.0, c->rate_hz);
  if (r.has("range"))
  {
    const Eigen::Vector2d range = intervalIn(r, "range", 0.0, 100.0);
    c->range_min_m = range[0];
    c->range_max_m = range[1];
  }
  c->range_sigma_abs_m = r.inRange("range_sigma_abs", 0.0, 1.0, c->range_sigma_abs_m);
  c->range_sigma_rel = r.inRange("range_sigma_rel", 0.0, 0.5, c->range_sigma_rel);
  c->range_quantum_m = r.inRange("range_quantum", 0.0, 0.1, c->range_quantum_m);
  c->dropout_probability = r.inRange("dropout_probability", 0.0, 1.0, c->dropout_probability);
  c->grazing_angle_deg = r.inRange("grazing_angle_deg", 0.0, 90.0, c->grazing_angle_deg);
  c->clockwise = r.boolean("clockwise", c->clockwise);
  *core_radius = r.inRange("drum_core_radius", 0.0, g.platform.drum_radius_m, *core_radius);
  *valve_radius = r.inRange("valve_radius", 0.0, g.platform.drum_radius_m, *valve_radius);
}

void readLidarMount(const YamlReader& r, LidarConfig* c)
{
  if (r.has("rpy_deg"))
  {
    const Eigen::Vector3d rpy = r.vector3("rpy_deg");
    if ((rpy.array().abs() > 360.0).any())
    {
      r.fail("rpy_deg", "angles must be within +-360 deg");
    }
    c->lidar_to_drum = fromRpyDeg(rpy);
  }
  c->phase_s = r.inRange("phase", 0.0, 1.0 / c->rate_hz, c->phase_s);
}

void readImu(const YamlReader& r, ImuConfig* c)
{
  c->rate_hz = r.inRange("rate", 1.0, 2000.0, c->rate_hz);
  if (r.has("position"))
  {
    c->position_drum = r.vector3("position");
    if (c->position_drum.norm() > 2.0)
    {
      r.fail("position", "must be within 2 m of B");
    }
  }
  if (r.has("rpy_deg"))
  {
    c->imu_to_drum = fromRpyDeg(r.vector3("rpy_deg"));
  }
  c->accel_noise_density = r.inRange("accel_noise_density", 0.0, 1.0, c->accel_noise_density);
  c->gyro_noise_density = r.inRange("gyro_noise_density", 0.0, 1.0, c->gyro_noise_density);
  c->accel_bias_random_walk =
      r.inRange("accel_bias_random_walk", 0.0, 1.0, c->accel_bias_random_walk);
  c->gyro_bias_random_walk = r.inRange("gyro_bias_random_walk", 0.0, 1.0, c->gyro_bias_random_walk);
  if (r.has("accel_bias"))
  {
    c->accel_bias = r.vector3("accel_bias");
    if (c->accel_bias.norm() > 2.0)
    {
      r.fail("accel_bias", "larger than 2 m/s^2 (a 200 mg offset is no working IMU)");
    }
  }
  if (r.has("gyro_bias"))
  {
    c->gyro_bias = r.vector3("gyro_bias");
    if (c->gyro_bias.norm() > 0.5)
    {
      r.fail("gyro_bias", "larger than 0.5 rad/s");
    }
  }
  c->accel_range = r.inRange("accel_range", 20.0, 2000.0, c->accel_range);
  c->gyro_range = r.inRange("gyro_range", 1.0, 100.0, c->gyro_range);
  c->orientation_sigma_rad = r.inRange("orientation_sigma", 0.0, 0.5, c->orientation_sigma_rad);
}

void readCableAccel(const YamlReader& r, CableAccelConfig* c)
{
  c->rate_hz = r.inRange("rate", 1.0, 4000.0, c->rate_hz);
  c->noise_density = r.inRange("noise_density", 0.0, 1.0, c->noise_density);
  c->bias_sigma = r.inRange("bias_sigma", 0.0, 2.0, c->bias_sigma);
  c->vibration_amplitude_m = r.inRange("vibration_amplitude", 0.0, 0.01, c->vibration_amplitude_m);
  c->vibration_modulation_sigma =
      r.inRange("vibration_modulation_sigma", 0.0, 5.0, c->vibration_modulation_sigma);
  c->vibration_modulation_tau_s =
      r.inRange("vibration_modulation_tau", 0.01, 1e6, c->vibration_modulation_tau_s);
  c->low_pass_hz = r.inRange("low_pass", 0.1, 2000.0, c->low_pass_hz);
  if (r.has("roll_deg"))
  {
    const Eigen::VectorXd roll = r.vector("roll_deg", core::kNumCables);
    for (int k = 0; k < core::kNumCables; ++k)
    {
      c->roll_deg[k] = roll[k];
    }
  }
}

void readDistance(const YamlReader& r, DistanceSensorConfig* c)
{
  c->rate_hz = r.inRange("rate", 0.1, 1000.0, c->rate_hz);
  if (r.has("range"))
  {
    const Eigen::Vector2d range = intervalIn(r, "range", 0.0, 50.0);
    c->min_range_m = range[0];
    c->max_range_m = range[1];
  }
  c->sigma_abs_m = r.inRange("sigma_abs", 0.0, 1.0, c->sigma_abs_m);
  c->sigma_rel = r.inRange("sigma_rel", 0.0, 0.5, c->sigma_rel);
  c->dropout_probability = r.inRange("dropout_probability", 0.0, 1.0, c->dropout_probability);
}

void readEnvironment(const YamlReader& r, EnvironmentConfig* c)
{
  c->rate_hz = r.inRange("rate", 0.001, 100.0, c->rate_hz);
  if (r.has("temperature"))
  {
    const YamlReader t = r.child("temperature");
    c->temperature_mean_c = t.inRange("mean", -20.0, 60.0, c->temperature_mean_c);
    c->temperature_drift_sigma_c =
        t.inRange("drift_sigma", 0.0, 20.0, c->temperature_drift_sigma_c);
    c->temperature_drift_tau_s = t.inRange("drift_tau", 1.0, 1e7, c->temperature_drift_tau_s);
    c->temperature_noise_c = t.inRange("noise", 0.0, 5.0, c->temperature_noise_c);
  }
  if (r.has("humidity"))
  {
    const YamlReader h = r.child("humidity");
    c->humidity_mean_percent = h.inRange("mean", 0.0, 100.0, c->humidity_mean_percent);
    c->humidity_drift_sigma_percent =
        h.inRange("drift_sigma", 0.0, 50.0, c->humidity_drift_sigma_percent);
    c->humidity_drift_tau_s = h.inRange("drift_tau", 1.0, 1e7, c->humidity_drift_tau_s);
    c->humidity_noise_percent = h.inRange("noise", 0.0, 20.0, c->humidity_noise_percent);
  }
}

void readDeposition(const YamlReader& r, DepositionConfig* c)
{
  // The valve flow is the plant's (plant.yaml powder.flow_rate): one value, one place.
  c->cell_size_m = r.inRange("cell_size", 0.002, 0.1, c->cell_size_m);
  c->margin_m = r.inRange("margin", 0.0, 5.0, c->margin_m);
  c->bulk_density_kg_per_m3 = r.inRange("bulk_density", 100.0, 20000.0, c->bulk_density_kg_per_m3);
  c->repose_angle_deg = r.inRange("repose_angle_deg", 1.0, 60.0, c->repose_angle_deg);
  c->relax_budget_per_step = static_cast<std::size_t>(r.integer(
      "relax_budget_per_step", 100, 100000000, static_cast<long>(c->relax_budget_per_step)));
  c->relax_tolerance_m = r.inRange("relax_tolerance", 0.0, 1e-3, c->relax_tolerance_m);
}

void applyMounts(const core::Geometry& g, double core_radius, double valve_radius, SensorsConfig* c)
{
  c->lidar_north.name = "lidar_north";
  c->lidar_south.name = "lidar_south";
  c->lidar_vertical.name = "lidar_vertical";
  c->lidar_north.position_drum = g.platform.lidar_north.position_m;
  c->lidar_south.position_drum = g.platform.lidar_south.position_m;
  c->lidar_vertical.position_drum = g.platform.lidar_vertical.position_m;
  // The horizontal lidars sit in a slot through the drum: only its core (hopper and
  // valve tube) hides their view. The vertical lidar is outside the drum, which hides it.
  c->lidar_north.masks = drumMasks(g, core_radius, valve_radius);
  c->lidar_south.masks = c->lidar_north.masks;
  c->lidar_vertical.masks = drumMasks(g, g.platform.drum_radius_m, valve_radius);
  c->distance.below_b_m = g.platform.valve_below_b_m;
}

}  // namespace

std::vector<DrumMaskCylinder> drumMasks(const core::Geometry& g, double body_radius_m,
                                        double valve_radius_m)
{
  std::vector<DrumMaskCylinder> masks;
  if (body_radius_m > 0.0)
  {
    DrumMaskCylinder body;
    body.base_drum = Eigen::Vector3d(0.0, 0.0, -g.platform.drum_height_m);
    body.radius_m = body_radius_m;
    body.length_m = g.platform.drum_height_m;
    masks.push_back(body);
  }
  const double valve_length = g.platform.valve_below_b_m - g.platform.drum_height_m;
  if (valve_radius_m > 0.0 && valve_length > 0.0)
  {
    DrumMaskCylinder valve;
    valve.base_drum = Eigen::Vector3d(0.0, 0.0, -g.platform.valve_below_b_m);
    valve.radius_m = valve_radius_m;
    valve.length_m = valve_length;
    masks.push_back(valve);
  }
  return masks;
}

SensorsConfig defaultSensorsConfig(const core::Geometry& geometry)
{
  SensorsConfig c;
  c.lidar_vertical.lidar_to_drum = fromRpyDeg(Eigen::Vector3d(90.0, 0.0, 0.0));
  c.lidar_south.phase_s = 1.0 / 3.0;
  c.lidar_vertical.phase_s = 2.0 / 3.0;
  applyMounts(geometry, 0.08, 0.03, &c);
  return c;
}

namespace
{
SensorsConfig load(const YamlReader& root, const std::string& source_name,
                   const core::Geometry& geometry)
{
  const YamlReader s = root.child("sensors");
  SensorsConfig c = defaultSensorsConfig(geometry);
  c.source = source_name;
  c.seed = static_cast<std::uint64_t>(s.integer("seed", 0, 2147483647L, 1));
  if (s.has("room"))
  {
    readRoom(s.child("room"), geometry, &c.room);
  }
  double core_radius = 0.08, valve_radius = 0.03;
  if (s.has("lidar"))
  {
    LidarConfig common = c.lidar_north;
    readLidarCommon(s.child("lidar"), geometry, &common, &core_radius, &valve_radius);
    for (LidarConfig* l : {&c.lidar_north, &c.lidar_south, &c.lidar_vertical})
    {
      const Eigen::Quaterniond q = l->lidar_to_drum;
      const double phase = l->phase_s;
      const std::string name = l->name;
      *l = common;
      l->lidar_to_drum = q;
      l->phase_s = std::min(phase, 1.0 / common.rate_hz);
      l->name = name;
    }
  }
  if (s.has("lidar_north"))
  {
    readLidarMount(s.child("lidar_north"), &c.lidar_north);
  }
  if (s.has("lidar_south"))
  {
    readLidarMount(s.child("lidar_south"), &c.lidar_south);
  }
  if (s.has("lidar_vertical"))
  {
    readLidarMount(s.child("lidar_vertical"), &c.lidar_vertical);
  }
  applyMounts(geometry, core_radius, valve_radius, &c);
  if (s.has("imu"))
  {
    readImu(s.child("imu"), &c.imu);
  }
  if (s.has("cable_accel"))
  {
    readCableAccel(s.child("cable_accel"), &c.cable_accel);
  }
  if (s.has("distance"))
  {
    readDistance(s.child("distance"), &c.distance);
  }
  if (s.has("environment"))
  {
    readEnvironment(s.child("environment"), &c.environment);
  }
  if (s.has("deposition"))
  {
    readDeposition(s.child("deposition"), &c.deposition);
  }
  // A misspelt key would silently keep a default.
  root.rejectUnknownKeys();
  return c;
}

}  // namespace

SensorsConfig loadSensorsConfigString(const std::string& yaml_text, const std::string& source_name,
                                      const core::Geometry& geometry)
{
  return load(YamlReader::fromString(yaml_text, source_name), source_name, geometry);
}

SensorsConfig loadSensorsConfigFile(const std::string& path, const core::Geometry& geometry)
{
  return load(YamlReader::fromFile(path), path, geometry);
}

std::string defaultSensorsConfigPath()
{
  return core::configPath("sim/sensors.yaml");
}

}  // namespace sim
}  // namespace cdpr_printer
