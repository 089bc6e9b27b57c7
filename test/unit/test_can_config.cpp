// Winch driver configuration: the shipped file and every rejection path that matters.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "cdpr_printer/can/winch_driver_config.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"

using namespace cdpr_printer;

namespace
{
const core::Geometry& geometry()
{
  static const core::Geometry g =
      core::loadGeometryFile(CDPR_CONFIG_DIR "/geometry/reference.yaml");
  return g;
}

std::string shipped()
{
  std::ifstream in(CDPR_CONFIG_DIR "/winch_driver.yaml");
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string replaced(const std::string& key_line_start, const std::string& new_line)
{
  std::string text = shipped();
  const auto pos = text.find(key_line_start);
  EXPECT_NE(pos, std::string::npos) << key_line_start;
  const auto end = text.find('\n', pos);
  return text.replace(pos, end - pos, new_line);
}

std::string errorOf(const std::string& yaml)
{
  try
  {
    can::parseWinchDriverConfig(core::YamlReader::fromString(yaml, "test.yaml"), geometry());
  }
  catch (const core::ConfigError& e)
  {
    return e.key() + ": " + e.reason();
  }
  return "";
}
}  // namespace

TEST(WinchDriverConfig, ShippedFile)
{
  const can::WinchDriverConfig c =
      can::loadWinchDriverConfig(CDPR_CONFIG_DIR "/winch_driver.yaml", geometry());
  EXPECT_EQ(c.bus_url, "unix:///tmp/cdpr_can.sock");
  EXPECT_EQ(c.node_ids, (std::vector<uint8_t>{1, 2, 3, 4}));
  EXPECT_DOUBLE_EQ(c.sync_period_s, 0.01);
  EXPECT_DOUBLE_EQ(c.command_timeout_s, 0.05);
  EXPECT_DOUBLE_EQ(c.drive_heartbeat_period_s, 0.1);
  EXPECT_EQ(c.encoder_counts_per_turn, 4096);  // from the geometry
  EXPECT_DOUBLE_EQ(c.max_speed_rpm, 4000.0);
  EXPECT_FALSE(c.realtime.sched_fifo);
}

TEST(WinchDriverConfig, Rejections)
{
  EXPECT_EQ(errorOf(replaced("  node_ids:", "  node_ids: [1, 2, 2, 4]")).substr(0, 21),
            "winch_driver.node_ids");
  EXPECT_NE(errorOf(replaced("  node_ids:", "  node_ids: [1, 2, 3, 128]")).find("1..127"),
            std::string::npos);
  EXPECT_NE(errorOf(replaced("  node_ids:", "  node_ids: [1, 2, 3]")), "");
  EXPECT_NE(errorOf(replaced("  master_node_id:", "  master_node_id: 3")).find("differ"),
            std::string::npos);
  EXPECT_NE(errorOf(replaced("  sync_reply_timeout:", "  sync_reply_timeout: 0.02"))
                .find("shorter than sync_period"),
            std::string::npos);
  EXPECT_NE(errorOf(replaced("  command_timeout:", "  command_timeout: 0.005")).find("sync_period"),
            std::string::npos);
  EXPECT_NE(errorOf(replaced("  heartbeat_timeout:", "  heartbeat_timeout: 0.05"))
                .find("longer than drive_heartbeat_period"),
            std::string::npos);
  EXPECT_NE(errorOf(replaced("  drive_heartbeat_period:", "  drive_heartbeat_period: 0.1005"))
                .find("whole number of ms"),
            std::string::npos);
  EXPECT_NE(errorOf(replaced("  bus:", "  bus: can0")).find("unknown scheme"), std::string::npos);
  EXPECT_NE(errorOf(replaced("  sync_period:", "  sync_period: .nan")), "");
  EXPECT_NE(errorOf(replaced("  drive_master_timeout:", "  drive_master_timeout: 0.04"))
                .find("master_heartbeat_period"),
            std::string::npos);
  EXPECT_EQ(errorOf(replaced("  drive_master_timeout:", "  drive_master_timeout: 0")), "");
}

TEST(WinchDriverConfig, TimeScaleOnlyAgainstTheSimulatorBus)
{
  // An accelerated master clock stretches every timeout of a real machine: refused on can0.
  const std::string on_can0 = replaced("  bus:", "  bus: socketcan://can0") +
                              "\n  time_scale: 5\n";
  const std::string error = errorOf(on_can0);
  EXPECT_NE(error.find("winch_driver.time_scale"), std::string::npos) << error;
  EXPECT_NE(error.find("unix://"), std::string::npos) << error;
  EXPECT_EQ(errorOf(shipped() + "  time_scale: 5\n"), "");
  EXPECT_EQ(errorOf(replaced("  bus:", "  bus: socketcan://can0")), "");
  // The same check after overrides (a ROS parameter sets the bus after the file).
  can::WinchDriverConfig c =
      can::loadWinchDriverConfig(CDPR_CONFIG_DIR "/winch_driver.yaml", geometry());
  c.time_scale = 2.0;
  c.bus_url = "socketcan://can0";
  EXPECT_THROW(can::validateWinchDriverConfig(c), core::ConfigError);
}

TEST(WinchDriverConfig, PacedOnlyAgainstTheSimulatorBus)
{
  // A machine clock that waits for its consumers is the simulator's: refused on can0.
  const std::string error =
      errorOf(replaced("  bus:", "  bus: socketcan://can0") + "\n  paced: true\n");
  EXPECT_NE(error.find("winch_driver.paced"), std::string::npos) << error;
  EXPECT_NE(error.find("unix://"), std::string::npos) << error;
  EXPECT_EQ(errorOf(shipped() + "  paced: true\n  pace_max_wait: 0.5\n"), "");
  EXPECT_NE(errorOf(shipped() + "  pace_max_wait: 0\n").find("winch_driver.pace_max_wait"),
            std::string::npos);
  can::WinchDriverConfig c =
      can::loadWinchDriverConfig(CDPR_CONFIG_DIR "/winch_driver.yaml", geometry());
  EXPECT_FALSE(c.paced);  // the real machine's default
  c.paced = true;
  can::validateWinchDriverConfig(c);
  c.bus_url = "socketcan://can0";
  EXPECT_THROW(can::validateWinchDriverConfig(c), core::ConfigError);
}

TEST(WinchDriverConfig, CommandChecksAndStopEscalation)
{
  const can::WinchDriverConfig c =
      can::loadWinchDriverConfig(CDPR_CONFIG_DIR "/winch_driver.yaml", geometry());
  EXPECT_DOUBLE_EQ(c.command_speed_margin, 0.05);
  EXPECT_DOUBLE_EQ(c.command_clock_tolerance_s, 0.05);
  EXPECT_DOUBLE_EQ(c.stop_confirm_timeout_s, 0.2);
  EXPECT_NE(errorOf(replaced("  command_speed_margin:", "  command_speed_margin: 0.9"))
                .find("winch_driver.command_speed_margin"),
            std::string::npos);
  EXPECT_NE(errorOf(replaced("  command_clock_tolerance:", "  command_clock_tolerance: -1"))
                .find("winch_driver.command_clock_tolerance"),
            std::string::npos);
  EXPECT_NE(errorOf(replaced("  stop_confirm_timeout:", "  stop_confirm_timeout: 0.001"))
                .find("sync_period"),
            std::string::npos);
}
