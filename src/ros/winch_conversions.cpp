#include "cdpr_printer/ros/winch_conversions.h"

#include <cmath>

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"
#include "cdpr_printer/ros/parameters.h"

namespace cdpr_printer
{
namespace ros_io
{
void toMessage(const can::CycleState& s, const ::ros::Time& stamp, WinchState& msg)
{
  msg.header.stamp = stamp;
  msg.sync_sequence = s.sync_sequence;
  msg.complete = s.complete;
  msg.reply_delay_s = s.reply_delay_s;
  msg.safety = static_cast<uint8_t>(s.safety);
  msg.safety_text = can::toString(s.safety);
  msg.stop_reason = s.stop_reason.data();
  msg.enable_requested = s.enable_requested;
  msg.command_timeout = s.command_timeout;
  msg.bus_off = s.bus_off;
  msg.bus_error_passive = s.bus_error_passive;
  msg.drives.resize(s.drive_count);
  for (int i = 0; i < s.drive_count; ++i)
  {
    const can::DriveStatus& d = s.drives[i];
    WinchDriveState& m = msg.drives[i];
    m.node_id = d.node_id;
    m.link = static_cast<uint8_t>(d.link);
    m.link_text = can::toString(d.link);
    m.nmt_state = static_cast<uint8_t>(d.nmt);
    m.cia402_state = static_cast<uint8_t>(d.state);
    m.cia402_state_text = can::cia402::toString(d.state);
    m.statusword = d.statusword;
    m.encoder_count = d.encoder_count;
    m.motor_angle_rad = d.motor_angle_rad;
    m.motor_velocity_rad_s = d.velocity_rad_s;
    m.commanded_velocity_rad_s = d.commanded_rad_s;
    m.fresh = d.fresh;
    m.fault = d.fault;
    m.emcy_code = d.emcy_code;
    m.fault_text = d.fault_text.data();
    m.missed_syncs = d.missed_syncs;
    m.rx_frames = d.rx_frames;
    m.rejected_samples = d.rejected_samples;
  }
}

CommandCheck checkCommand(const WinchCommand& msg, const ::ros::Time& now, double max_age_s)
{
  CommandCheck c;
  for (int i = 0; i < core::kNumCables; ++i)
  {
    if (!std::isfinite(msg.motor_velocity_rad_s[i]))
    {
      c.reason = "non-finite motor velocity";
      return c;
    }
    c.velocities_rad_s[i] = msg.motor_velocity_rad_s[i];
  }
  if (!msg.header.stamp.isZero() && (now - msg.header.stamp).toSec() > max_age_s)
  {
    c.reason = "command older than command_timeout";
    return c;
  }
  c.enable = msg.enable;
  c.valid = true;
  return c;
}

can::WinchDriverConfig loadWinchDriverParameters(const ::ros::NodeHandle& nh)
{
  const std::string config_path = stringParam(nh, "config", "");
  if (config_path.empty())
  {
    throw core::ConfigError(nh.resolveName("config"), "~config", "(missing)",
                            "parameter required: path of winch_driver.yaml");
  }
  const core::Geometry geometry = loadGeometryParam(nh);
  const core::YamlReader file = core::YamlReader::fromFile(config_path);
  can::WinchDriverConfig config = can::parseWinchDriverConfig(file, geometry);
  file.rejectUnknownKeys();
  if (nh.hasParam("bus"))
  {
    config.bus_url = stringParam(nh, "bus", config.bus_url);
    config.source = nh.getNamespace() + "/bus parameter";
  }
  config.enable_on_start = boolParam(nh, "enable_on_start", config.enable_on_start);
  // The range is the config file's; validateWinchDriverConfig says why a value is refused.
  config.time_scale = doubleParam(nh, "time_scale", config.time_scale, 0.1, 100.0);
  can::validateWinchDriverConfig(config);
  return config;
}

}  // namespace ros_io
}  // namespace cdpr_printer
