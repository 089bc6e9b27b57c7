// cdpr_plant: the simulated plant's equilibrium on JSON lines (stdin -> stdout), for tests,
// scripts and cross-checks against cdpr_kinematics. Formats: plant_requests.h.
#include "plant_requests.h"
#include "tool_options.h"

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/equilibrium.h"
#include "cdpr_printer/sim/plant_config.h"

#include <iostream>
#include <string>

using namespace cdpr_printer;

int main(int argc, char** argv)
{
  tools::ToolOptions options(
      "cdpr_plant", "[options]",
      "The simulated plant's equilibrium on JSON lines: one request per line on stdin, e.g.\n"
      "  {\"op\":\"equilibrium\",\"L0\":[4 values],\"mass\":M,\"guess\":[x,y,z]}\n"
      "(\"payout\":[4 values] instead of \"L0\" for winch pay-outs)");
  options.value("config", core::defaultGeometryPath(), "geometry file")
      .value("plant", sim::defaultPlantConfigPath(),
             "plant parameters (chain segments, solver tolerances)")
      .value("segments", "override plant.chain.segments (2 .. 128)");
  const auto outcome = options.parse(argc, argv, std::cout, std::cerr);
  if (outcome != tools::ToolOptions::Outcome::kRun)
  {
    return tools::ToolOptions::exitStatus(outcome);
  }
  int segments = 0;
  try
  {
    if (options.given("segments"))
    {
      segments = static_cast<int>(options.integer("segments", 2, sim::kMaxChainSegments));
    }
  }
  catch (const tools::OptionError& e)
  {
    return options.fail(e.what(), std::cerr);
  }
  core::Geometry geometry;
  sim::PlantConfig plant;
  try
  {
    geometry = core::loadGeometryFile(options.text("config"));
    plant = sim::loadPlantConfigFile(options.text("plant"), geometry);
  }
  catch (const std::exception& e)
  {
    std::cerr << "cdpr_plant: " << e.what() << std::endl;
    return 1;
  }
  if (segments > 0)
  {
    plant.chain.segments = segments;
  }
  sim::EquilibriumSolver solver(geometry, plant.chain);
  std::ios::sync_with_stdio(false);
  tools::plantServer(&solver).run(std::cin, std::cout);
  return 0;
}
