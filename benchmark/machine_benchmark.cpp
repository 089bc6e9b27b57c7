// Cost of one 10 ms step of the whole simulated machine (sim::MachineSimulator): the four
// CiA 402 drives, the plant (warm-started chain equilibrium, pendulum), and every drum
// sensor (three lidars casting their slices, IMU, cable accelerometers, distance, deposition
// with the valve open). The real-time factor is 10 ms divided by the time per step.
//   rosrun cdpr_printer machine_benchmark
#include "cdpr_printer/can/cia402.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/machine_simulator.h"

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

namespace
{
using namespace cdpr_printer;

std::string shipped(const std::string& relative)
{
  return std::string(CDPR_CONFIG_DIR) + "/" + relative;
}

void BM_MachineStep100Hz(benchmark::State& state)
{
  const core::Geometry geometry = core::loadGeometryFile(shipped("geometry/reference.yaml"));
  sim::MachineSimulator machine(geometry,
                                sim::loadPlantConfigFile(shipped("sim/plant.yaml"), geometry),
                                sim::loadSensorsConfigFile(shipped("sim/sensors.yaml"), geometry),
                                sim::loadMachineConfigFile(shipped("sim/machine.yaml"), geometry));
  long frames = 0;
  const can::FrameSink sink = [&frames](const can::Frame&) { ++frames; };
  machine.start(sink);
  for (int i = 0; i < core::kNumCables; ++i)
  {
    sim::SimulatedDrive& drive = machine.drives().at(i);
    drive.writeObject(can::cia402::kModesOfOperation, 0, 3, 1, machine.time(), sink);
    for (uint32_t controlword : {0x06u, 0x07u, 0x0Fu})
    {
      drive.writeObject(can::cia402::kControlword, 0, controlword, 2, machine.time(), sink);
    }
  }
  machine.setValveOpening(1.0);
  long k = 0;
  long failures = 0;
  for (auto _ : state)
  {
    // Cable 0 and 2 (opposite corners) pay in and out slowly, in phase opposition: B sways
    // by a few cm at printing speed, the equilibrium is solved anew every step.
    if (k % 10 == 0)
    {
      const double rpm = 300.0 * std::sin(2.0 * M_PI * k / 2000.0);
      const int32_t target = static_cast<int32_t>(std::lround(rpm * 100.0));
      machine.drives().at(0).writeObject(can::cia402::kTargetVelocity, 0,
                                         static_cast<uint32_t>(target), 4, machine.time(), sink);
      machine.drives().at(2).writeObject(can::cia402::kTargetVelocity, 0,
                                         static_cast<uint32_t>(-target), 4, machine.time(), sink);
    }
    const sim::MachineStepResult r = machine.step(sink);
    failures += r.plant.ok ? 0 : 1;
    ++k;
  }
  state.counters["failed_steps"] = static_cast<double>(failures);
  state.counters["sim_s"] = machine.time();
  state.counters["realtime_factor"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * machine.config().step_s,
                         benchmark::Counter::kIsRate);
}
BENCHMARK(BM_MachineStep100Hz)->Unit(benchmark::kMicrosecond)->MinTime(2.0);

}  // namespace

BENCHMARK_MAIN();
