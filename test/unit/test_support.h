// Shared helpers of the unit tests: the shipped configuration files.
#ifndef CDPR_PRINTER_TEST_UNIT_TEST_SUPPORT_H
#define CDPR_PRINTER_TEST_UNIT_TEST_SUPPORT_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/plant_config.h"
#include "cdpr_printer/sim/room.h"

#include <string>

namespace cdpr_printer
{
namespace test
{
/// A file of the source tree's config/ directory, e.g. "sim/plant.yaml".
inline std::string shippedConfig(const std::string& relative)
{
  return std::string(CDPR_CONFIG_DIR) + "/" + relative;
}

/// The reference machine (config/geometry/reference.yaml), read once per test binary.
inline const core::Geometry& referenceGeometry()
{
  static const core::Geometry geometry =
      core::loadGeometryFile(shippedConfig("geometry/reference.yaml"));
  return geometry;
}

/// The shipped plant parameters (config/sim/plant.yaml) for the reference machine.
inline sim::PlantConfig shippedPlantConfig()
{
  return sim::loadPlantConfigFile(shippedConfig("sim/plant.yaml"), referenceGeometry());
}

/// A room without people (deterministic scans).
inline sim::RoomConfig emptyRoom()
{
  sim::RoomConfig c;
  c.people_count = 0;
  return c;
}

}  // namespace test
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TEST_UNIT_TEST_SUPPORT_H
