// cdpr_can_hub --bus unix:///PATH [--drop-rate P] [--delay-ms MS] [--seed N]
// The virtual CAN bus: relays struct can_frame packets between connected peers.
// Faults are injected at run time through PATH.ctl (see can_hub.h) or at start by flags.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/can/can_hub.h"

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

int usage(const char* why)
{
  std::fprintf(stderr,
               "cdpr_can_hub: %s\nusage: cdpr_can_hub --bus unix:///PATH [--drop-rate P] "
               "[--delay-ms MS] [--seed N]\n",
               why);
  return 2;
}
}  // namespace

int main(int argc, char** argv)
{
  std::string url;
  can::HubFaults faults;
  unsigned seed = 1;
  for (int i = 1; i < argc; ++i)
  {
    const std::string a = argv[i];
    // roslaunch appends __name:=..., __log:=... and remappings: not ours.
    if (a.find(":=") != std::string::npos)
    {
      continue;
    }
    auto value = [&](const char* name) -> const char*
    {
      if (i + 1 >= argc)
      {
        std::fprintf(stderr, "cdpr_can_hub: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--bus")
      url = value("--bus");
    else if (a == "--drop-rate")
      faults.drop_rate = std::atof(value("--drop-rate"));
    else if (a == "--delay-ms")
      faults.delay_ns = static_cast<int64_t>(std::atof(value("--delay-ms")) * 1e6);
    else if (a == "--seed")
      seed = static_cast<unsigned>(std::strtoul(value("--seed"), nullptr, 10));
    else if (a == "-h" || a == "--help")
    {
      usage("the virtual CAN bus (control commands: see doc/can_protocol.md)");
      return 0;
    }
    else
      return usage(("unknown argument " + a).c_str());
  }
  if (url.empty())
  {
    return usage("--bus is required");
  }
  if (!(faults.drop_rate >= 0.0 && faults.drop_rate <= 1.0) || faults.delay_ns < 0)
  {
    return usage("--drop-rate must be in [0, 1] and --delay-ms >= 0");
  }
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
