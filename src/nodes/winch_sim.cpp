// winch_sim: the simulated machine on the virtual CAN bus. Its drives answer the winch
// driver over the bus; it publishes the drum sensors, the light barrier, ground truth
// (/sim/truth), the structure and /clock, and offers fault injection and refill services.
// All the work is in sim::MachineSimulator; this file wires it to ROS and to the bus.
#include <cdpr_printer/InjectFault.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <std_srvs/Trigger.h>

#include <atomic>
#include <cmath>
#include <deque>
#include <memory>
#include <mutex>
#include <thread>

#include "cdpr_printer/can/can_bus.h"
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/yaml_reader.h"
#include "cdpr_printer/ros/parameters.h"
#include "cdpr_printer/ros/sim_conversions.h"
#include "cdpr_printer/sim/machine_simulator.h"
#include "cdpr_printer/sim/sync_stepper.h"

using namespace cdpr_printer;
namespace cros = cdpr_printer::ros_io;

namespace
{
const char* const kLidarTopics[sim::kNumLidars] = {"lidar_north/scan", "lidar_south/scan",
                                                   "lidar_vertical/scan"};
// Accelerated runs publish in bursts when the machine catches up with the SYNCs: queues hold
// a few seconds of the 100 Hz topics so that subscribers (and bags) lose nothing.
constexpr uint32_t kFastQueue = 1000;
const char* const kLidarFrames[sim::kNumLidars] = {"lidar_north", "lidar_south", "lidar_vertical"};

class WinchSimNode
{
public:
  WinchSimNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh)
  {
    const core::Geometry geometry = cros::loadGeometryParam(pnh);
    const std::string plant_path =
        cros::stringParam(pnh, "plant_config", sim::defaultPlantConfigPath());
    const std::string sensors_path =
        cros::stringParam(pnh, "sensors_config", sim::defaultSensorsConfigPath());
    const std::string machine_path =
        cros::stringParam(pnh, "machine_config", sim::defaultMachineConfigPath());
    sim::SensorsConfig sensors = sim::loadSensorsConfigFile(sensors_path, geometry);
    // ~seed (0: the file's) draws another run of every sensor's noise.
    const double seed = cros::doubleParam(pnh, "seed", 0.0, 0.0, 4294967295.0);
    if (seed > 0.0)
    {
      sensors.seed = static_cast<std::uint64_t>(seed);
    }
    machine_ = std::make_unique<sim::MachineSimulator>(
        geometry, sim::loadPlantConfigFile(plant_path, geometry), sensors,
        sim::loadMachineConfigFile(machine_path, geometry));
    speedup_ = cros::doubleParam(pnh, "speedup", 1.0, 0.1, 100.0);
    time_offset_s_ = cros::doubleParam(pnh, "time_offset", 1.0, 0.0, 1e9);
    structure_period_s_ = cros::doubleParam(pnh, "structure_period", 5.0, 0.1, 3600.0);
    structure_min_height_m_ = cros::doubleParam(pnh, "structure_min_height", 0.0005, 0.0, 1.0);
    duration_s_ = cros::doubleParam(pnh, "duration", 0.0, 0.0, 1e9);
    structure_file_ = cros::stringParam(pnh, "structure_file", "");
    // With a master on the bus, the machine advances one step per SYNC: the master sets the
    // pace (a paced driver waits for its consumers). Without SYNCs for free_run_after wall
    // seconds (longer than a paced driver's pace_max_wait) it steps on its own at `speedup`.
    stepper_ = std::make_unique<sim::SyncStepper>(
        *machine_, cros::boolParam(pnh, "step_on_sync", true),
        cros::doubleParam(pnh, "free_run_after", 5.0, 0.01, 60.0));
    const std::string bus_url = cros::stringParam(pnh, "bus", "unix:///tmp/cdpr_can.sock");
    bus_ = openBusWhenReady(bus_url, cros::doubleParam(pnh, "bus_wait", 10.0, 0.0, 300.0));

    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", kFastQueue);
    for (int id = 0; id < sim::kNumLidars; ++id)
    {
      scan_pub_[id] = nh.advertise<sensor_msgs::LaserScan>(kLidarTopics[id], 20);
    }
    imu_pub_ = nh.advertise<sensor_msgs::Imu>("drum/imu", kFastQueue);
    cable_pub_ = nh.advertise<cdpr_printer::CableAccelerations>("drum/cable_accel", kFastQueue);
    range_pub_ = nh.advertise<sensor_msgs::Range>("drum/valve_distance", kFastQueue);
    temperature_pub_ = nh.advertise<sensor_msgs::Temperature>("drum/temperature", 2);
    humidity_pub_ = nh.advertise<sensor_msgs::RelativeHumidity>("drum/humidity", 2);
    barrier_pub_ = nh.advertise<std_msgs::Bool>("safety/light_barrier", kFastQueue);
    truth_pub_ = nh.advertise<cdpr_printer::SimTruth>("sim/truth", kFastQueue);
    structure_pub_ = nh.advertise<sensor_msgs::PointCloud2>("sim/structure", 1, true);
    valve_sub_ = nh.subscribe("drum/valve/command", 10, &WinchSimNode::onValve, this);
    fault_srv_ = nh.advertiseService("sim/inject_fault", &WinchSimNode::onFault, this);
    refill_srv_ = nh.advertiseService("sim/refill", &WinchSimNode::onRefill, this);
    save_srv_ = nh.advertiseService("sim/save_structure", &WinchSimNode::onSave, this);

    sink_ = [this](const can::Frame& frame)
    {
      const can::BusResult r = bus_->send(frame);
      if (!r.ok())
      {
        ROS_WARN_THROTTLE(1.0, "winch_sim: CAN send failed: %s", can::toString(r.status));
      }
    };
    {
      std::lock_guard<std::mutex> drives_lock(stepper_->drivesMutex());
      std::lock_guard<std::mutex> lock(mutex_);
      machine_->start(sink_);
    }
    publishClock(machine_->time());
    rx_thread_ = std::thread([this] { receiveLoop(); });
    ROS_INFO("winch_sim: %s, step %.1f ms, speed-up %.1fx, B at (%.2f, %.2f, %.2f)",
             bus_url.c_str(), machine_->config().step_s * 1e3, speedup_,
             machine_->plant().position().x(), machine_->plant().position().y(),
             machine_->plant().position().z());
  }

  ~WinchSimNode()
  {
    running_ = false;
    stepper_->wake();
    if (rx_thread_.joinable())
    {
      rx_thread_.join();
    }
  }

  /// Steps the machine against the wall clock (step / speed-up per step) until shutdown.
  void run()
  {
    const double period_s = machine_->config().step_s / speedup_;
    ::ros::WallTime next = ::ros::WallTime::now();
    const ::ros::WallTime start = next;
    long steps = 0;
    long late_steps = 0;
    next_structure_s_ = structure_period_s_;
    while (::ros::ok() && running_)
    {
      if (duration_s_ > 0.0 && machine_->time() >= duration_s_)
      {
        break;
      }
      if (stepper_->synced())
      {
        // The bus thread runs the drives and queues their samples (sim::SyncStepper); the
        // plant and sensors follow here, in order.
        std::deque<sim::DriveSample> samples;
        stepper_->takeSamples(samples, 0.02);
        if (samples.size() > 100)
        {
          ROS_WARN_THROTTLE(5.0, "winch_sim: the plant is %zu steps behind the drives",
                            samples.size());
        }
        for (const sim::DriveSample& sample : samples)
        {
          stepAndPublish(sample, &next_structure_s_);
        }
        next = ::ros::WallTime::now();
        continue;
      }
      next += ::ros::WallDuration(period_s);
      stepAndPublish(stepper_->freeRunSample(sink_), &next_structure_s_);
      ++steps;
      const ::ros::WallTime now = ::ros::WallTime::now();
      if (now < next)
      {
        (next - now).sleep();
      }
      else if ((now - next).toSec() > 10.0 * period_s)
      {
        // Far behind (machine too slow for this speed-up): do not try to catch up.
        ++late_steps;
        next = now;
      }
    }
    const double wall_s = (::ros::WallTime::now() - start).toSec();
    ROS_INFO(
        "winch_sim: %.1f s simulated in %.1f s wall (%.2fx real time; %ld free-run steps, "
        "%ld late; %ld steps on SYNC)",
        machine_->time(), wall_s, wall_s > 0 ? machine_->time() / wall_s : 0.0, steps, late_steps,
        static_cast<long>(stepper_->syncSteps()));
    saveStructure(structure_file_);
  }

private:
  static std::unique_ptr<can::CanBus> openBusWhenReady(const std::string& url, double wait_s)
  {
    // roslaunch starts the hub and this node together: wait for the hub's socket.
    const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(wait_s);
    while (true)
    {
      try
      {
        return can::openBus(url);
      }
      catch (const can::BusError& e)
      {
        if (::ros::WallTime::now() > deadline || !::ros::ok())
        {
          throw;
        }
        ::ros::WallDuration(0.1).sleep();
      }
    }
  }

  ::ros::Time stamp(double t_s) const { return ::ros::Time(time_offset_s_ + t_s); }

  /// /clock never goes back. It is the plant's time after its step, published once the
  /// step's messages are out: a node that sees the clock has (on its way) what the machine
  /// did until then, the light barrier included, and a paced master waits for it before its
  /// next SYNC (the next SYNC reads the encoders at this time: the master stamps it so).
  void publishClock(double t_s)
  {
    std::lock_guard<std::mutex> lock(clock_mutex_);
    if (t_s <= last_clock_s_)
    {
      return;
    }
    last_clock_s_ = t_s;
    rosgraph_msgs::Clock clock;
    clock.clock = stamp(t_s);
    clock_pub_.publish(clock);
  }

  void receiveLoop()
  {
    can::Frame frame;
    while (running_ && ::ros::ok())
    {
      const can::BusResult r = bus_->receive(frame, 20000000);
      if (r.ok())
      {
        // /clock follows when the plant has caught up with this step (stepAndPublish).
        stepper_->onFrame(frame, sink_);
      }
      else if (r.status == can::BusStatus::kClosed)
      {
        ROS_ERROR_THROTTLE(5.0, "winch_sim: the CAN hub went away");
        ::ros::WallDuration(0.1).sleep();
      }
    }
  }

  void stepAndPublish(const sim::DriveSample& sample, double* next_structure_s)
  {
    sim::MachineStepResult r;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      r = machine_->stepPlant(sample);
      if (!r.plant.ok)
      {
        ROS_WARN_THROTTLE(5.0, "winch_sim: plant step at t = %.2f s: %s", machine_->time(),
                          r.plant.message);
      }
      const double t = machine_->time();
      for (int id = 0; id < sim::kNumLidars; ++id)
      {
        if (r.sensors.scan[id])
        {
          cros::toMsg(machine_->scan(static_cast<sim::LidarId>(id)), kLidarFrames[id],
                      &scan_msg_[id]);
          scan_msg_[id].header.stamp = stamp(machine_->scan(static_cast<sim::LidarId>(id)).stamp_s);
        }
      }
      if (r.sensors.imu)
      {
        cros::toMsg(machine_->sensors().imuSample(), "drum_imu", &imu_msg_);
        imu_msg_.header.stamp = stamp(machine_->sensors().imuSample().stamp_s);
      }
      if (r.sensors.cable_accel)
      {
        cros::toMsg(machine_->sensors().cableAccelSample(), "drum", &cable_msg_);
        cable_msg_.header.stamp = stamp(machine_->sensors().cableAccelSample().stamp_s);
      }
      if (r.sensors.distance)
      {
        cros::toMsg(machine_->sensors().distanceSample(), "valve", &range_msg_);
        range_msg_.header.stamp = stamp(machine_->sensors().distanceSample().stamp_s);
      }
      if (r.sensors.environment)
      {
        cros::toMsg(machine_->sensors().environmentSample(), "drum", &temperature_msg_,
                    &humidity_msg_);
        temperature_msg_.header.stamp = humidity_msg_.header.stamp = stamp(t);
      }
      cros::toTruthMsg(*machine_, "world", &truth_msg_);
      truth_msg_.header.stamp = stamp(t);
      if (t >= *next_structure_s)
      {
        *next_structure_s += structure_period_s_;
        cros::toPointCloud(machine_->sensors().deposition().map(), structure_min_height_m_,
                           time_offset_s_ + t, "world", &structure_msg_);
        structure_pub_.publish(structure_msg_);
      }
      for (int id = 0; id < sim::kNumLidars; ++id)
      {
        if (r.sensors.scan[id])
        {
          scan_pub_[id].publish(scan_msg_[id]);
        }
      }
      if (r.sensors.imu)
      {
        imu_pub_.publish(imu_msg_);
      }
      if (r.sensors.cable_accel)
      {
        cable_pub_.publish(cable_msg_);
      }
      if (r.sensors.distance)
      {
        range_pub_.publish(range_msg_);
      }
      if (r.sensors.environment)
      {
        temperature_pub_.publish(temperature_msg_);
        humidity_pub_.publish(humidity_msg_);
      }
      std_msgs::Bool barrier;
      barrier.data = r.sensors.light_barrier_interrupted;
      barrier_pub_.publish(barrier);
      truth_pub_.publish(truth_msg_);
      publishClock(t);
    }  // lock: message buffers are shared by the SYNC-driven and the free-running steps
  }

  void onValve(const std_msgs::Float64::ConstPtr& msg)
  {
    if (!std::isfinite(msg->data))
    {
      ROS_WARN_THROTTLE(1.0, "winch_sim: non-finite valve command ignored, valve closed");
    }
    std::lock_guard<std::mutex> lock(mutex_);
    machine_->setValveOpening(std::isfinite(msg->data) ? msg->data : 0.0);
  }

  bool onFault(cdpr_printer::InjectFault::Request& req, cdpr_printer::InjectFault::Response& res)
  {
    sim::FaultRequest request;
    if (!sim::parseFaultKind(req.fault, &request.kind))
    {
      res.success = false;
      res.message = "unknown fault '" + req.fault + "'";
      return true;
    }
    if (!parseTarget(req.target, &request.target))
    {
      res.success = false;
      res.message = "unknown target '" + req.target + "'";
      return true;
    }
    request.duration_s = req.duration_s;
    request.clear = req.clear;
    std::lock_guard<std::mutex> drives_lock(stepper_->drivesMutex());
    std::lock_guard<std::mutex> lock(mutex_);
    const sim::FaultResult result = machine_->injectFault(request, sink_);
    res.success = result.ok;
    res.message = result.message;
    ROS_WARN("winch_sim: %s", result.message.c_str());
    return true;
  }

  static bool parseTarget(const std::string& text, int* target)
  {
    const char* const names[] = {"north", "south", "vertical"};
    *target = -1;
    if (text.empty() || text == "all")
    {
      return true;
    }
    for (int id = 0; id < sim::kNumLidars; ++id)
    {
      if (text == names[id] || text == kLidarFrames[id])
      {
        *target = id;
        return true;
      }
    }
    char* end = nullptr;
    const long value = std::strtol(text.c_str(), &end, 10);
    if (end == text.c_str() || *end != '\0' || value < 0 || value > 127)
    {
      return false;
    }
    *target = static_cast<int>(value);
    return true;
  }

  bool onRefill(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    std::lock_guard<std::mutex> lock(mutex_);
    machine_->refill();
    res.success = true;
    res.message = "drum refilled to " + core::formatNumber(machine_->plant().powderMass()) + " kg";
    return true;
  }

  bool onSave(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res)
  {
    const std::string path = structure_file_.empty() ? "/tmp/cdpr_structure.pcd" : structure_file_;
    res.success = saveStructure(path);
    res.message = res.success ? "structure saved to " + path : "cannot write " + path;
    return true;
  }

  bool saveStructure(const std::string& path)
  {
    if (path.empty())
    {
      return false;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    return machine_->sensors().deposition().writePcd(path, false, structure_min_height_m_);
  }

  std::unique_ptr<sim::MachineSimulator> machine_;
  std::unique_ptr<can::CanBus> bus_;
  can::FrameSink sink_;
  std::mutex mutex_;
  std::atomic<bool> running_{true};
  std::thread rx_thread_;
  double speedup_ = 1.0;
  double time_offset_s_ = 1.0;
  double structure_period_s_ = 5.0;
  double structure_min_height_m_ = 0.0005;
  double duration_s_ = 0.0;
  std::string structure_file_;
  // The drives' lock is the stepper's; mutex_: plant, sensors and messages (stepping
  // thread). Whoever needs both takes the drives' lock first.
  std::unique_ptr<sim::SyncStepper> stepper_;
  // Touched by the stepping thread (run()) only.
  double next_structure_s_ = 5.0;

  std::mutex clock_mutex_;
  double last_clock_s_ = -1.0;
  ::ros::Publisher clock_pub_, imu_pub_, cable_pub_, range_pub_, temperature_pub_, humidity_pub_,
      barrier_pub_, truth_pub_, structure_pub_;
  std::array<::ros::Publisher, sim::kNumLidars> scan_pub_;
  ::ros::Subscriber valve_sub_;
  ::ros::ServiceServer fault_srv_, refill_srv_, save_srv_;
  std::array<sensor_msgs::LaserScan, sim::kNumLidars> scan_msg_;
  sensor_msgs::Imu imu_msg_;
  cdpr_printer::CableAccelerations cable_msg_;
  sensor_msgs::Range range_msg_;
  sensor_msgs::Temperature temperature_msg_;
  sensor_msgs::RelativeHumidity humidity_msg_;
  cdpr_printer::SimTruth truth_msg_;
  sensor_msgs::PointCloud2 structure_msg_;
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "winch_sim");
  ::ros::NodeHandle nh;
  ::ros::NodeHandle pnh("~");
  try
  {
    WinchSimNode node(nh, pnh);
    ::ros::AsyncSpinner spinner(2);
    spinner.start();
    node.run();
    spinner.stop();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("winch_sim: %s", e.what());
    return 1;
  }
  return 0;
}
