#include "cdpr_printer/can/winch_driver_config.h"

#include <algorithm>
#include <cmath>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/canopen.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"

namespace cdpr_printer
{
namespace can
{
namespace
{
[[noreturn]] void fail(const WinchDriverConfig& c, const std::string& key, const std::string& value,
                       const std::string& reason)
{
  throw core::ConfigError(c.source.empty() ? "winch driver config" : c.source,
                          "winch_driver." + key, value, reason);
}

std::string num(double v)
{
  return core::formatNumber(v);
}

bool wholeMs(double s)
{
  return std::abs(s * 1000.0 - std::round(s * 1000.0)) < 1e-9;
}

/// The bus URL, and the clock scale it allows.
void validateBus(const WinchDriverConfig& c)
{
  if (!(c.time_scale >= 0.1 && c.time_scale <= 100.0))
  {
    fail(c, "time_scale", num(c.time_scale), "must be in [0.1, 100] machine s per wall s");
  }
  try
  {
    parseBusUrl(c.bus_url);
  }
  catch (const BusError& e)
  {
    fail(c, "bus", c.bus_url, e.what());
  }
  if (c.time_scale != 1.0 && parseBusUrl(c.bus_url).scheme != BusUrl::Scheme::kUnix)
  {
    fail(c, "time_scale", num(c.time_scale),
         "must be 1 on " + c.bus_url +
             ": an accelerated master clock is only for the simulator on a unix:// bus");
  }
  if (c.paced && parseBusUrl(c.bus_url).scheme != BusUrl::Scheme::kUnix)
  {
    fail(c, "paced", "true",
         "must be false on " + c.bus_url +
             ": a machine clock paced by its consumers is only for the simulator on a unix:// bus");
  }
  if (!(c.pace_max_wait_s >= 0.01 && c.pace_max_wait_s <= 60.0))
  {
    fail(c, "pace_max_wait", num(c.pace_max_wait_s), "must be in [0.01, 60] wall s");
  }
}

/// The drives' and the master's node IDs: valid and all different.
void validateNodeIds(const WinchDriverConfig& c)
{
  if (c.node_ids.empty() || c.node_ids.size() > 8)
  {
    fail(c, "node_ids", std::to_string(c.node_ids.size()) + " IDs", "1 to 8 drives");
  }
  for (std::size_t i = 0; i < c.node_ids.size(); ++i)
  {
    if (!canopen::validNodeId(c.node_ids[i]))
    {
      fail(c, "node_ids", std::to_string(c.node_ids[i]), "CANopen node IDs are 1..127");
    }
    if (std::count(c.node_ids.begin(), c.node_ids.end(), c.node_ids[i]) > 1)
    {
      fail(c, "node_ids", std::to_string(c.node_ids[i]), "node IDs must be unique");
    }
  }
  if (std::count(c.node_ids.begin(), c.node_ids.end(), c.master_node_id) > 0 ||
      !canopen::validNodeId(c.master_node_id))
  {
    fail(c, "master_node_id", std::to_string(c.master_node_id),
         "must be 1..127 and differ from every drive's node ID");
  }
}

/// SYNC period, reply window, command timeout.
void validateCycle(const WinchDriverConfig& c)
{
  if (!(c.sync_period_s >= 0.001 && c.sync_period_s <= 0.1))
  {
    fail(c, "sync_period", num(c.sync_period_s), "must be in [0.001, 0.1] s");
  }
  if (!(c.sync_reply_timeout_s > 0.0 && c.sync_reply_timeout_s < c.sync_period_s))
  {
    fail(c, "sync_reply_timeout", num(c.sync_reply_timeout_s),
         "must be > 0 and shorter than sync_period (" + num(c.sync_period_s) + " s)");
  }
  if (!(c.command_timeout_s >= c.sync_period_s && c.command_timeout_s <= 10.0))
  {
    fail(c, "command_timeout", num(c.command_timeout_s),
         "must be at least one sync_period and at most 10 s");
  }
}

/// Heartbeat periods and timeouts, both ways (0x1017, 0x1016).
void validateHeartbeats(const WinchDriverConfig& c)
{
  if (!(c.drive_heartbeat_period_s >= 0.01 && c.drive_heartbeat_period_s <= 10.0) ||
      !wholeMs(c.drive_heartbeat_period_s))
  {
    fail(c, "drive_heartbeat_period", num(c.drive_heartbeat_period_s),
         "must be a whole number of ms in [0.01, 10] s (0x1017 is in ms)");
  }
  if (!(c.heartbeat_timeout_s > c.drive_heartbeat_period_s && c.heartbeat_timeout_s <= 60.0))
  {
    fail(c, "heartbeat_timeout", num(c.heartbeat_timeout_s),
         "must be longer than drive_heartbeat_period (" + num(c.drive_heartbeat_period_s) + " s)");
  }
  if (!(c.master_heartbeat_period_s >= 0.0) || !wholeMs(c.master_heartbeat_period_s))
  {
    fail(c, "master_heartbeat_period", num(c.master_heartbeat_period_s),
         "must be >= 0, a whole number of ms");
  }
  if (!(c.drive_master_timeout_s >= 0.0 && c.drive_master_timeout_s <= 65.535) ||
      !wholeMs(c.drive_master_timeout_s))
  {
    fail(c, "drive_master_timeout", num(c.drive_master_timeout_s),
         "must be a whole number of ms in [0, 65.535] s (0x1016 consumer time)");
  }
  if (c.drive_master_timeout_s > 0.0 && !(c.master_heartbeat_period_s > 0.0 &&
                                          c.drive_master_timeout_s > c.master_heartbeat_period_s))
  {
    fail(c, "drive_master_timeout", num(c.drive_master_timeout_s),
         "needs master_heartbeat_period > 0 and shorter than this timeout");
  }
}

/// SDO timeout and retries of the boot configuration.
void validateSdo(const WinchDriverConfig& c)
{
  if (!(c.sdo_timeout_s >= 0.005 && c.sdo_timeout_s <= 5.0))
  {
    fail(c, "sdo_timeout", num(c.sdo_timeout_s), "must be in [0.005, 5] s");
  }
  if (c.sdo_retries < 0 || c.sdo_retries > 10)
  {
    fail(c, "sdo_retries", std::to_string(c.sdo_retries), "must be 0..10");
  }
}

/// Command checks, stop escalation, missed SYNC limit.
void validateCommandsAndStop(const WinchDriverConfig& c)
{
  if (!(c.command_speed_margin >= 0.0 && c.command_speed_margin <= 0.5))
  {
    fail(c, "command_speed_margin", num(c.command_speed_margin),
         "must be in [0, 0.5] (a fraction of motor.max_speed_rpm)");
  }
  if (!(c.command_clock_tolerance_s >= 0.0 && c.command_clock_tolerance_s <= 1.0))
  {
    fail(c, "command_clock_tolerance", num(c.command_clock_tolerance_s), "must be in [0, 1] s");
  }
  if (!(c.stop_confirm_timeout_s >= 2.0 * c.sync_period_s && c.stop_confirm_timeout_s <= 5.0))
  {
    fail(c, "stop_confirm_timeout", num(c.stop_confirm_timeout_s),
         "must be at least two sync_period (" + num(c.sync_period_s) + " s) and at most 5 s");
  }
  if (c.max_missed_syncs < 1)
  {
    fail(c, "max_missed_syncs", std::to_string(c.max_missed_syncs), "must be >= 1");
  }
}

/// What the geometry gives: encoder resolution and the speed limit.
void validateMotor(const WinchDriverConfig& c)
{
  if (c.encoder_counts_per_turn <= 0 || !(c.max_speed_rpm > 0.0) ||
      c.max_speed_rpm * 100.0 > 2147483647.0)
  {
    fail(c, "geometry", num(c.max_speed_rpm),
         "winch.encoder_counts_per_motor_turn and motor.max_speed_rpm must be positive");
  }
}
}  // namespace

WinchDriverConfig parseWinchDriverConfig(const core::YamlReader& root,
                                         const core::Geometry& geometry)
{
  const core::YamlReader r = root.child("winch_driver");
  WinchDriverConfig c;
  c.source = root.file();
  c.bus_url = r.text("bus");
  try
  {
    parseBusUrl(c.bus_url);
  }
  catch (const BusError& e)
  {
    r.fail("bus", e.what());
  }
  const Eigen::VectorXd ids = r.vector("node_ids", core::kNumCables);
  c.node_ids.clear();
  for (int i = 0; i < ids.size(); ++i)
  {
    if (ids[i] != std::floor(ids[i]) || !canopen::validNodeId(static_cast<int>(ids[i])))
    {
      r.fail("node_ids", ids[i], "CANopen node IDs are integers 1..127");
    }
    c.node_ids.push_back(static_cast<uint8_t>(ids[i]));
  }
  c.master_node_id = static_cast<uint8_t>(r.integer("master_node_id", 1, 127, c.master_node_id));
  c.sync_period_s = r.inRange("sync_period", 0.001, 0.1);
  c.sync_reply_timeout_s = r.positive("sync_reply_timeout");
  c.command_timeout_s = r.positive("command_timeout");
  c.drive_heartbeat_period_s = r.inRange("drive_heartbeat_period", 0.01, 10.0);
  c.heartbeat_timeout_s = r.positive("heartbeat_timeout");
  c.master_heartbeat_period_s = r.inRange("master_heartbeat_period", 0.0, 10.0);
  c.drive_master_timeout_s = r.inRange("drive_master_timeout", 0.0, 65.0);
  c.sdo_timeout_s = r.inRange("sdo_timeout", 0.005, 5.0);
  c.sdo_retries = static_cast<int>(r.integer("sdo_retries", 0, 10, c.sdo_retries));
  c.boot_timeout_s = r.inRange("boot_timeout", 0.05, 30.0);
  c.max_missed_syncs = static_cast<int>(r.integer("max_missed_syncs", 1, 1000));
  c.enable_on_start = r.boolean("enable_on_start", false);
  c.command_speed_margin = r.inRange("command_speed_margin", 0.0, 0.5, c.command_speed_margin);
  c.command_clock_tolerance_s =
      r.inRange("command_clock_tolerance", 0.0, 1.0, c.command_clock_tolerance_s);
  c.stop_confirm_timeout_s = r.inRange("stop_confirm_timeout", 0.0, 5.0, c.stop_confirm_timeout_s);
  c.time_scale = r.inRange("time_scale", 0.1, 100.0, 1.0);
  c.paced = r.boolean("paced", false);
  c.pace_max_wait_s = r.inRange("pace_max_wait", 0.01, 60.0, c.pace_max_wait_s);
  if (r.has("realtime"))
  {
    const core::YamlReader rt = r.child("realtime");
    c.realtime.sched_fifo = rt.boolean("sched_fifo", false);
    c.realtime.priority = static_cast<int>(rt.integer("priority", 1, 99, 80));
    c.realtime.lock_memory = rt.boolean("lock_memory", false);
  }
  c.encoder_counts_per_turn = geometry.winch.encoder_counts_per_motor_turn;
  c.max_speed_rpm = geometry.motor.max_speed_rpm;
  validateWinchDriverConfig(c);
  return c;
}

WinchDriverConfig loadWinchDriverConfig(const std::string& path, const core::Geometry& geometry)
{
  const core::YamlReader root = core::YamlReader::fromFile(path);
  WinchDriverConfig config = parseWinchDriverConfig(root, geometry);
  root.rejectUnknownKeys();
  return config;
}

void validateWinchDriverConfig(const WinchDriverConfig& c)
{
  validateBus(c);
  validateNodeIds(c);
  validateCycle(c);
  validateHeartbeats(c);
  validateSdo(c);
  validateCommandsAndStop(c);
  validateMotor(c);
}

}  // namespace can
}  // namespace cdpr_printer
