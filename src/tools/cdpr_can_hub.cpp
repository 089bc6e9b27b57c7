// cdpr_can_hub --bus unix:///PATH [--drop-rate P] [--delay-ms MS] [--seed N]
// The virtual CAN bus: relays struct can_frame packets between connected peers.
// Faults are injected at run time through PATH.ctl (see can_hub.h) or at start by flags.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/can_hub.h"
#include "tool_options.h"

using namespace cdpr_printer;

namespace
{
can::CanHub* g_hub = nullptr;

void onSignal(int)
{
  if (g_hub)
  {
    g_hub->stop();
  }
}

}  // namespace

int main(int argc, char** argv)
{
  tools::ToolOptions options("cdpr_can_hub", "--bus unix:///PATH [options]",
                             "The virtual CAN bus (control commands: see doc/can_protocol.md)");
  options.value("bus", "unix:///PATH of the bus socket (required)")
      .value("drop-rate", "0", "probability in [0, 1] of dropping each relayed frame")
      .value("delay-ms", "0", "delay of every relayed frame, ms (0 .. 10000)")
      .value("seed", "1", "seed of the drop decisions (0 .. 4294967295)");
  const auto outcome = options.parse(argc, argv, std::cout, std::cerr);
  if (outcome != tools::ToolOptions::Outcome::kRun)
  {
    return tools::ToolOptions::exitStatus(outcome);
  }
  std::string url;
  can::HubFaults faults;
  unsigned seed = 1;
  try
  {
    url = options.text("bus");
    faults.drop_rate = options.number("drop-rate", 0.0, 1.0);
    faults.delay_ns = static_cast<int64_t>(options.number("delay-ms", 0.0, 10000.0) * 1e6);
    seed = static_cast<unsigned>(options.integer("seed", 0, 4294967295L));
  }
  catch (const tools::OptionError& e)
  {
    return options.fail(e.what(), std::cerr);
  }
  auto usage = [&](const std::string& why) { return options.fail(why, std::cerr); };
  try
  {
    const can::BusUrl parsed = can::parseBusUrl(url);
    if (parsed.scheme != can::BusUrl::Scheme::kUnix)
    {
      return usage("the hub serves unix:///PATH buses only");
    }
    can::CanHub hub(parsed.target, faults, seed);
    g_hub = &hub;
    struct sigaction sa
    {
    };
    sa.sa_handler = onSignal;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
    std::fprintf(stderr, "cdpr_can_hub: serving %s (control: %s)\n", url.c_str(),
                 can::CanHub::controlPath(parsed.target).c_str());
    hub.run();
    g_hub = nullptr;
    const can::HubStats s = hub.stats();
    std::fprintf(stderr, "cdpr_can_hub: stopped; relayed %llu frames, dropped %llu\n",
                 static_cast<unsigned long long>(s.relayed),
                 static_cast<unsigned long long>(s.dropped));
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "cdpr_can_hub: %s\n", e.what());
    return 1;
  }
  return 0;
}
