// Configuration of the winch driver (config/winch_driver.yaml), ROS-free.
#ifndef CDPR_PRINTER_CAN_WINCH_DRIVER_CONFIG_H
#define CDPR_PRINTER_CAN_WINCH_DRIVER_CONFIG_H

#include <cstdint>
#include <string>
#include <vector>

#include "cdpr_printer/can/realtime.h"

namespace cdpr_printer
{
namespace core
{
struct Geometry;
class YamlReader;
}  // namespace core
namespace can
{
struct WinchDriverConfig
{
  /// "socketcan://can0" or "unix:///path".
  std::string bus_url = "unix:///tmp/cdpr_can.sock";
  /// CANopen node IDs of the winch drives, in cable order.
  std::vector<uint8_t> node_ids = {1, 2, 3, 4};
  /// The master's own heartbeat producer ID (the drives monitor it through 0x1016).
  uint8_t master_node_id = 0x7F;
  double sync_period_s = 0.01;
  /// After a SYNC, the state is published when all TPDOs are in or after this time.
  double sync_reply_timeout_s = 0.005;
  /// No valid command for this long: zero velocity.
  double command_timeout_s = 0.05;
  /// Written to each drive's 0x1017.
  double drive_heartbeat_period_s = 0.1;
  /// A drive whose heartbeat is missing this long is lost.
  double heartbeat_timeout_s = 0.35;
  /// Master heartbeat period (0: none) and the drives' consumer time for it (0: off).
  double master_heartbeat_period_s = 0.05;
  double drive_master_timeout_s = 0.25;
  double sdo_timeout_s = 0.1;
  int sdo_retries = 2;
  /// Time to wait for a boot-up after NMT reset communication before asking again.
  double boot_timeout_s = 1.0;
  /// Consecutive SYNCs without a drive's TPDOs before the drive counts as lost.
  int max_missed_syncs = 10;
  bool enable_on_start = false;
  /// Commands up to max_speed_rpm * (1 + margin) are accepted (limited to max_speed_rpm);
  /// beyond, the whole command is rejected and the drives hold zero.
  double command_speed_margin = 0.05;
  /// A command stamped more than this in the future is rejected (s, clocks of two hosts).
  double command_clock_tolerance_s = 0.05;
  /// Latched stop: a drive that does not report standstill this long after the halt gets a
  /// quick stop, then, as long again, disable voltage; one unconfirmed after that, or not
  /// heard for this long, makes the master stop its heartbeat (the drives' watchdog acts).
  double stop_confirm_timeout_s = 0.2;
  /// Machine seconds per wall second. 1 on the real machine (required unless the bus is
  /// unix://); > 1 against an accelerated simulator (winch_sim steps once per SYNC), so that
  /// every period and timeout above stays in machine time while the master runs time_scale
  /// times faster.
  double time_scale = 1.0;
  /// Simulation only (unix://): the machine clock is the SYNC count (machine time =
  /// SYNCs x sync_period) and a SYNC waits for its wall deadline (sync_period / time_scale)
  /// and for the consumers to catch up (can::SyncPacer), so that a busy computer slows the
  /// machine down instead of firing its watchdogs. false: the SYNC thread runs on the
  /// monotonic clock (the real machine).
  bool paced = false;
  /// Paced: wall seconds a due SYNC waits for a lagging consumer before it counts as gone.
  double pace_max_wait_s = 2.0;
  RealtimeRequest realtime;
  // From the machine geometry (core::Geometry), not from this file.
  int encoder_counts_per_turn = 4096;
  double max_speed_rpm = 4000.0;
  /// Where the values came from (for messages).
  std::string source;
};

/// Reads the `winch_driver` map of a YAML file and the machine numbers from `geometry`.
/// Throws core::ConfigError (file, key, value, reason).
WinchDriverConfig loadWinchDriverConfig(const std::string& path, const core::Geometry& geometry);
WinchDriverConfig parseWinchDriverConfig(const core::YamlReader& root,
                                         const core::Geometry& geometry);
/// Consistency checks of a complete config (also after overrides, e.g. ROS parameters).
/// Throws core::ConfigError naming the key.
void validateWinchDriverConfig(const WinchDriverConfig& config);

}  // namespace can
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CAN_WINCH_DRIVER_CONFIG_H
