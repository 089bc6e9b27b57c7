// cdpr_can_latency [--seconds N] [--fifo PRIORITY] [--lock-memory] [--bus unix:///PATH]
//
// Measures, over the same code path the winch driver uses:
//  - command-to-frame latency: from CanopenWinchMaster::setCommand() to the kernel receive
//    timestamp of the resulting RPDO at another bus peer (a sniffer);
//  - SYNC period jitter, as seen by the sniffer (kernel timestamps) and by the SYNC thread;
//  - SYNC-to-state delay: SYNC to "all TPDOs in" (the moment /winch/state is published).
// Without --bus it starts its own hub and four simulated drives in this process.
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/can_hub.h"
#include "cdpr_printer/can/canopen_winch_master.h"
#include "cdpr_printer/sim/drive_sim_runner.h"
#include "cdpr_printer/core/config.h"
#include "tool_options.h"

using namespace cdpr_printer;
using can::detail::monotonicNowNs;
using can::detail::realtimeNowNs;

namespace
{
void printStats(const char* name, std::vector<double> v_us)
{
  if (v_us.empty())
  {
    std::printf("%-34s no samples\n", name);
    return;
  }
  std::sort(v_us.begin(), v_us.end());
  auto pct = [&](double p)
  { return v_us[std::min(v_us.size() - 1, static_cast<std::size_t>(p * v_us.size()))]; };
  double mean = 0.0;
  for (double x : v_us)
    mean += x;
  mean /= v_us.size();
  std::printf("%-34s n=%6zu  min %8.1f  median %8.1f  mean %8.1f  p99 %8.1f  max %8.1f us\n", name,
              v_us.size(), v_us.front(), pct(0.5), mean, pct(0.99), v_us.back());
}
}  // namespace

int main(int argc, char** argv)
{
  tools::ToolOptions options("cdpr_can_latency", "[options]",
                             "Latency and jitter of the winch driver's CAN code path");
  options.value("seconds", "10", "measurement length, s (0.5 .. 86400)")
      .value("bus", "bus URL (default: its own hub and four simulated drives)")
      .value("fifo", "SCHED_FIFO priority of the SYNC thread (1..99)")
      .flag("lock-memory", "mlockall");
  const auto outcome = options.parse(argc, argv, std::cout, std::cerr);
  if (outcome != tools::ToolOptions::Outcome::kRun)
  {
    return tools::ToolOptions::exitStatus(outcome);
  }
  double seconds = 10.0;
  std::string url;
  can::RealtimeRequest rt;
  try
  {
    seconds = options.number("seconds", 0.5, 86400.0);
    if (options.given("bus"))
    {
      url = options.text("bus");
    }
    if (options.given("fifo"))
    {
      rt.sched_fifo = true;
      rt.priority = static_cast<int>(options.integer("fifo", 1, 99));
    }
    rt.lock_memory = options.flagSet("lock-memory");
  }
  catch (const tools::OptionError& e)
  {
    return options.fail(e.what(), std::cerr);
  }
  try
  {
    const core::Geometry geometry = core::loadGeometryFile(core::defaultGeometryPath());
    std::unique_ptr<can::CanHub> hub;
    std::thread hub_thread;
    std::unique_ptr<sim::DriveSimRunner> drives;
    const std::vector<uint8_t> nodes = {1, 2, 3, 4};
    if (url.empty())
    {
      const std::string path = "/tmp/cdpr_can_latency_" + std::to_string(getpid()) + ".sock";
      url = "unix://" + path;
      hub = std::make_unique<can::CanHub>(path);
      hub_thread = std::thread([&] { hub->run(); });
      drives = std::make_unique<sim::DriveSimRunner>(can::openBus(url), nodes,
                                                     sim::driveModelFromGeometry(geometry));
      drives->start();
    }
    can::WinchDriverConfig config;
    config.bus_url = url;
    config.node_ids = nodes;
    config.realtime = rt;
    config.encoder_counts_per_turn = geometry.winch.encoder_counts_per_motor_turn;
    config.max_speed_rpm = geometry.motor.max_speed_rpm;
    config.command_timeout_s = 0.5;

    auto sniffer = can::openBus(url);
    std::atomic<bool> running{true};
    std::mutex mutex;
    std::vector<int64_t> sync_stamps;
    sync_stamps.reserve(static_cast<std::size_t>(seconds * 150));
    int32_t marker = 0;
    int64_t marker_sent_ns = 0;
    bool marker_seen = true;
    std::vector<double> latency_us, reply_us;
    std::thread sniff(
        [&]
        {
          while (running)
          {
            can::Frame f;
            if (!sniffer->receive(f, 10000000).ok())
              continue;
            if (f.id == 0x080 && f.dlc == 0)
            {
              std::lock_guard<std::mutex> lock(mutex);
              sync_stamps.push_back(f.stamp_ns);
            }
            else if (f.id == 0x201 && f.dlc == 6)
            {
              const int32_t v = static_cast<int32_t>(can::canopen::getLe(f.data, 2, 4));
              std::lock_guard<std::mutex> lock(mutex);
              if (!marker_seen && v == marker)
              {
                marker_seen = true;
                latency_us.push_back((f.stamp_ns - marker_sent_ns) * 1e-3);
              }
            }
          }
        });

    can::CanopenWinchMaster master(config, can::openBus(url, nodes));
    master.setCycleCallback(
        [&](const can::CycleState& s)
        {
          if (s.complete && s.safety == can::SafetyState::kEnabled)
          {
            std::lock_guard<std::mutex> lock(mutex);
            reply_us.push_back(s.reply_delay_s * 1e6);
          }
        });
    master.start();
    // Wait for the drives to be configured, then enable.
    const int64_t give_up = monotonicNowNs() + 5000000000LL;
    while (master.latest().safety != can::SafetyState::kReady && monotonicNowNs() < give_up)
      usleep(10000);
    const can::ServiceResult en = master.enable();
    if (!en.success)
      throw std::runtime_error("enable failed: " + en.message);
    std::array<double, 4> cmd{0, 0, 0, 0};
    while (master.latest().safety != can::SafetyState::kEnabled && monotonicNowNs() < give_up)
    {
      master.setCommand(cmd.data(), 4, true);
      usleep(10000);
    }
    {
      std::lock_guard<std::mutex> lock(mutex);
      sync_stamps.clear();
      reply_us.clear();
    }
    std::printf("bus %s, SYNC thread: %s\n", url.c_str(), master.realtimeStatus().c_str());
    const int64_t end = monotonicNowNs() + static_cast<int64_t>(seconds * 1e9);
    int k = 0;
    while (monotonicNowNs() < end)
    {
      // Unique target of drive 1 (0.01 rpm units) so that its RPDO can be recognised.
      const int32_t centi = 1000 + (k++ % 100000);
      cmd[0] = can::cia402::centiRpmToRadPerSec(centi);
      {
        std::lock_guard<std::mutex> lock(mutex);
        marker = centi;
        marker_seen = false;
        marker_sent_ns = realtimeNowNs();
      }
      master.setCommand(cmd.data(), 4, true);
      usleep(7300);  // not a divisor of the SYNC period: commands land at all phases
    }
    const can::CycleState last = master.latest();
    master.stop();
    running = false;
    sniff.join();
    if (drives)
      drives->stop();
    if (hub)
    {
      const can::HubStats hs = hub->stats();
      std::printf("hub: %llu frames relayed, %llu delivered, %llu peer overflows\n",
                  static_cast<unsigned long long>(hs.relayed),
                  static_cast<unsigned long long>(hs.delivered),
                  static_cast<unsigned long long>(hs.peer_overflows));
      hub->stop();
      hub_thread.join();
    }
    std::vector<double> period_us;
    for (std::size_t i = 1; i < sync_stamps.size(); ++i)
      period_us.push_back((sync_stamps[i] - sync_stamps[i - 1]) * 1e-3);
    std::vector<double> jitter_us;
    for (double p : period_us)
      jitter_us.push_back(std::abs(p - config.sync_period_s * 1e6));
    printStats("command -> RPDO at peer", latency_us);
    printStats("SYNC period at peer", period_us);
    printStats("|SYNC period - 10 ms| at peer", jitter_us);
    printStats("SYNC -> all TPDOs in (state)", reply_us);
    const can::PeriodStatistics& j = last.sync_jitter;
    std::printf(
        "SYNC thread: %llu periods, mean %.1f us, std %.1f us, min %.1f, max %.1f us, "
        "wake-up lateness mean %.1f max %.1f us, overruns %llu\n",
        static_cast<unsigned long long>(j.samples), j.mean_period_s * 1e6, j.std_period_s * 1e6,
        j.min_period_s * 1e6, j.max_period_s * 1e6, j.mean_lateness_s * 1e6, j.max_lateness_s * 1e6,
        static_cast<unsigned long long>(last.cycle_overruns));
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "cdpr_can_latency: %s\n", e.what());
    return 1;
  }
  return 0;
}
