// cdpr_drive_sim --bus unix:///PATH --nodes 1,2,3,4 [--config GEOMETRY.yaml]
//                [--time-constant S] [--heartbeat-ms MS]
// N simulated CiA 402 drives on one bus connection, in real time, until SIGINT/SIGTERM.
// Faults are injected over the bus by SDO (object 0x2000/0x2001, see drive_simulator.h).
#include <pthread.h>

#include <csignal>
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/sim/drive_sim_runner.h"
#include "cdpr_printer/core/config.h"
#include "tool_options.h"

using namespace cdpr_printer;

int main(int argc, char** argv)
{
  tools::ToolOptions options("cdpr_drive_sim", "--bus URL [options]",
                             "Simulated CiA 402 drives on one bus connection, in real time");
  options.value("bus", "bus URL, e.g. unix:///tmp/cdpr_can.sock (required)")
      .value("nodes", "1,2,3,4", "distinct CANopen node IDs 1..127, comma-separated")
      .value("config", "geometry file (default: the shipped reference machine)")
      .value("time-constant", "velocity loop time constant, s (> 0, <= 10; default: the model's)")
      .value("heartbeat-ms", "heartbeat period written at reset (0x1017), ms (0 .. 65535)");
  const auto outcome = options.parse(argc, argv, std::cout, std::cerr);
  if (outcome != tools::ToolOptions::Outcome::kRun)
  {
    return tools::ToolOptions::exitStatus(outcome);
  }
  std::string url;
  std::vector<uint8_t> nodes;
  std::string geometry_path = core::defaultGeometryPath();
  double time_constant_s = 0.0;
  long heartbeat_ms = -1;
  try
  {
    url = options.text("bus");
    for (long id : options.integerList("nodes", 1, 127))
    {
      nodes.push_back(static_cast<uint8_t>(id));
    }
    if (options.given("config"))
    {
      geometry_path = options.text("config");
    }
    if (options.given("time-constant"))
    {
      time_constant_s = options.number("time-constant", 1e-6, 10.0);
    }
    if (options.given("heartbeat-ms"))
    {
      heartbeat_ms = options.integer("heartbeat-ms", 0, 65535);
    }
  }
  catch (const tools::OptionError& e)
  {
    return options.fail(e.what(), std::cerr);
  }
  try
  {
    const core::Geometry geometry =
        core::loadGeometryFile(geometry_path);
    sim::DriveModelParams params = sim::driveModelFromGeometry(geometry);
    if (time_constant_s > 0.0)
    {
      params.velocity_time_constant_s = time_constant_s;
    }
    if (heartbeat_ms >= 0)
    {
      params.default_heartbeat_ms = static_cast<uint16_t>(heartbeat_ms);
    }
    // Block the signals in every thread; main waits for them synchronously.
    sigset_t signals;
    sigemptyset(&signals);
    sigaddset(&signals, SIGINT);
    sigaddset(&signals, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &signals, nullptr);
    std::signal(SIGPIPE, SIG_IGN);

    sim::DriveSimRunner runner(can::openBus(url), nodes, params);
    runner.start();
    std::fprintf(stderr, "cdpr_drive_sim: %zu drive(s) on %s (%.0f rpm max, %d counts/turn)\n",
                 nodes.size(), url.c_str(), params.max_speed_rpm, params.encoder_counts_per_turn);
    int sig = 0;
    sigwait(&signals, &sig);
    runner.stop();
    std::fprintf(stderr, "cdpr_drive_sim: stopped by signal %d\n", sig);
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "cdpr_drive_sim: %s\n", e.what());
    return 1;
  }
  return 0;
}
