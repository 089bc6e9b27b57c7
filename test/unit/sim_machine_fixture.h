// A simulated machine built from the shipped configs and started, its frames collected: the
// fixture of the machine and stepper tests.
#ifndef CDPR_PRINTER_TEST_SIM_MACHINE_FIXTURE_H
#define CDPR_PRINTER_TEST_SIM_MACHINE_FIXTURE_H

#include <gtest/gtest.h>

#include <vector>

#include "cdpr_printer/can/frame.h"
#include "cdpr_printer/sim/machine_simulator.h"
#include "test_support.h"

namespace cdpr_printer
{
namespace test
{
class SimMachineFixture : public ::testing::Test
{
protected:
  SimMachineFixture()
    : geometry_(referenceGeometry())
    , machine_(geometry_, sim::loadPlantConfigFile(shippedConfig("sim/plant.yaml"), geometry_),
               sim::loadSensorsConfigFile(shippedConfig("sim/sensors.yaml"), geometry_),
               sim::loadMachineConfigFile(shippedConfig("sim/machine.yaml"), geometry_))
  {
    sink_ = [this](const can::Frame& frame) { frames_.push_back(frame); };
    machine_.start(sink_);
  }

  core::Geometry geometry_;
  sim::MachineSimulator machine_;
  can::FrameSink sink_;
  std::vector<can::Frame> frames_;
};
}  // namespace test
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TEST_SIM_MACHINE_FIXTURE_H
