// cdpr_drive_sim --bus unix:///PATH --nodes 1,2,3,4 [--config GEOMETRY.yaml]
//                [--time-constant S] [--heartbeat-ms MS]
// N simulated CiA 402 drives on one bus connection, in real time, until SIGINT/SIGTERM.
// Faults are injected over the bus by SDO (object 0x2000/0x2001, see drive_simulator.h).
#include <pthread.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/sim/drive_sim_runner.h"
#include "cdpr_printer/core/config.h"

using namespace cdpr_printer;

namespace
{
int usage(const char* why)
{
  std::fprintf(stderr,
               "cdpr_drive_sim: %s\nusage: cdpr_drive_sim --bus URL --nodes 1,2,3,4 "
               "[--config GEOMETRY.yaml] [--time-constant S] [--heartbeat-ms MS]\n",
               why);
  return 2;
}
}  // namespace

int main(int argc, char** argv)
{
  std::string url;
  std::string nodes_text = "1,2,3,4";
  std::string geometry_path;
  double time_constant_s = -1.0;
  long heartbeat_ms = -1;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    if (a.find(":=") != std::string::npos)
    {
      continue;  // roslaunch arguments (__name:=, __log:=)
    }
    if (i + 1 >= argc && a.rfind("--", 0) == 0)
    {
      return usage((a + " needs a value").c_str());
    }
    if (a == "--bus")
      url = argv[++i];
    else if (a == "--nodes")
      nodes_text = argv[++i];
    else if (a == "--config")
      geometry_path = argv[++i];
    else if (a == "--time-constant")
      time_constant_s = std::atof(argv[++i]);
    else if (a == "--heartbeat-ms")
      heartbeat_ms = std::strtol(argv[++i], nullptr, 10);
    else
      return usage(("unknown argument " + a).c_str());
  }
  if (url.empty())
  {
    return usage("--bus is required");
  }
  std::vector<uint8_t> nodes;
  {
    std::stringstream in(nodes_text);
    std::string item;
    while (std::getline(in, item, ','))
    {
      char* end = nullptr;
      const long id = std::strtol(item.c_str(), &end, 10);
      if (end == item.c_str() || *end != '\0' || !can::canopen::validNodeId(id))
      {
        return usage(("--nodes: '" + item + "' is not a node ID 1..127").c_str());
      }
      nodes.push_back(static_cast<uint8_t>(id));
    }
  }
  if (nodes.empty())
  {
    return usage("--nodes: at least one node ID");
  }
  try
  {
    const core::Geometry geometry =
        core::loadGeometryFile(geometry_path.empty() ? core::defaultGeometryPath() : geometry_path);
    sim::DriveModelParams params = sim::driveModelFromGeometry(geometry);
    if (time_constant_s > 0.0)
      params.velocity_time_constant_s = time_constant_s;
    else if (time_constant_s == 0.0 || time_constant_s < -1.0)
      return usage("--time-constant must be > 0");
    if (heartbeat_ms >= 0)
    {
      if (heartbeat_ms > 65535)
        return usage("--heartbeat-ms must be 0..65535");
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
