#include "cdpr_printer/ros/winch_conversions.h"

#include <cmath>
#include <cstdio>

#include <ros/param.h>

#include "cdpr_printer/can/can_bus.h"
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

bool fromMessage(const WinchState& msg, can::CycleState& s, std::string* error)
{
  if (msg.drives.size() > static_cast<std::size_t>(can::kMaxDrives) ||
      msg.safety > static_cast<uint8_t>(can::SafetyState::kStopped))
  {
    if (error)
    {
      *error = "WinchState with " + std::to_string(msg.drives.size()) + " drives or safety " +
               std::to_string(msg.safety) + " out of range";
    }
    return false;
  }
  s.sync_sequence = msg.sync_sequence;
  s.sync_stamp_ns = static_cast<int64_t>(msg.header.stamp.toNSec());
  s.complete = msg.complete;
  s.reply_delay_s = msg.reply_delay_s;
  s.safety = static_cast<can::SafetyState>(msg.safety);
  s.enable_requested = msg.enable_requested;
  s.command_timeout = msg.command_timeout;
  s.bus_off = msg.bus_off;
  s.bus_error_passive = msg.bus_error_passive;
  std::snprintf(s.stop_reason.data(), s.stop_reason.size(), "%s", msg.stop_reason.c_str());
  s.drive_count = static_cast<int>(msg.drives.size());
  for (std::size_t i = 0; i < msg.drives.size(); ++i)
  {
    const WinchDriveState& m = msg.drives[i];
    can::DriveStatus& d = s.drives[i];
    d.node_id = m.node_id;
    d.link = m.link <= static_cast<uint8_t>(can::DriveLink::kFailed)
                 ? static_cast<can::DriveLink>(m.link)
                 : can::DriveLink::kFailed;
    // Only the NMT states of CiA 301; anything else reads as not heard.
    const uint8_t nmt = m.nmt_state;
    d.nmt = nmt == 0x00 || nmt == 0x04 || nmt == 0x05 || nmt == 0x7F
                ? static_cast<can::canopen::NmtState>(nmt)
                : can::canopen::NmtState::kUnknown;
    d.state = m.cia402_state <= static_cast<uint8_t>(can::cia402::State::kFault)
                  ? static_cast<can::cia402::State>(m.cia402_state)
                  : can::cia402::State::kUnknown;
    d.statusword = m.statusword;
    d.encoder_count = m.encoder_count;
    d.motor_angle_rad = m.motor_angle_rad;
    d.velocity_rad_s = m.motor_velocity_rad_s;
    d.commanded_rad_s = m.commanded_velocity_rad_s;
    d.fresh = m.fresh;
    d.fault = m.fault;
    d.emcy_code = m.emcy_code;
    std::snprintf(d.fault_text.data(), d.fault_text.size(), "%s", m.fault_text.c_str());
    d.missed_syncs = m.missed_syncs;
    d.rx_frames = m.rx_frames;
    d.rejected_samples = m.rejected_samples;
  }
  return true;
}

void fromMessage(const WinchCommand& msg, const ::ros::Time& now, MotorCommand& command)
{
  for (int i = 0; i < core::kNumCables; ++i)
  {
    command.velocities_rad_s[i] = msg.motor_velocity_rad_s[i];
  }
  command.enable = msg.enable;
  command.age_s = msg.header.stamp.isZero() ? 0.0 : (now - msg.header.stamp).toSec();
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
  // The simulator on simulated time is paced by default; the real machine never is.
  bool sim_time = false;
  ::ros::param::get("/use_sim_time", sim_time);
  bool unix_bus = false;
  try
  {
    unix_bus = can::parseBusUrl(config.bus_url).scheme == can::BusUrl::Scheme::kUnix;
  }
  catch (const can::BusError&)
  {
    // validateWinchDriverConfig names the bad URL
  }
  config.paced = boolParam(nh, "paced", config.paced || (unix_bus && sim_time));
  config.pace_max_wait_s = doubleParam(nh, "pace_max_wait", config.pace_max_wait_s, 0.01, 60.0);
  can::validateWinchDriverConfig(config);
  return config;
}

}  // namespace ros_io
}  // namespace cdpr_printer
