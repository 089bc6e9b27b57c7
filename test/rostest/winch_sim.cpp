// rostest: winch_sim + winch_driver on the virtual bus, on simulated time (5x).
// Rates are measured in simulated time; B is moved through /winch/command and checked
// against /sim/truth; faults are injected through /sim/inject_fault.
#include <cdpr_printer/CableAccelerations.h>
#include <cdpr_printer/InjectFault.h>
#include <cdpr_printer/SimTruth.h>
#include <cdpr_printer/WinchCommand.h>
#include <cdpr_printer/WinchState.h>
#include <gtest/gtest.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/Imu.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/Range.h>
#include <std_msgs/Bool.h>
#include <std_srvs/Trigger.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <mutex>
#include <string>
#include <type_traits>
#include <vector>

#include "cdpr_printer/core/config.h"

namespace
{
std::mutex g_mutex;
std::map<std::string, std::vector<double>> g_stamps;
cdpr_printer::SimTruth g_truth;
cdpr_printer::WinchState g_state;
sensor_msgs::LaserScan g_north;
bool g_barrier = false;
// Motor angle of drive 0 by stamp (ms) in the driver's state and in the plant's truth.
bool g_record_angles = false;
std::map<long, double> g_state_angle, g_truth_angle;
long msKey(const ::ros::Time& t) { return std::lround(t.toSec() * 1000.0); }

// Records each message's header stamp (the arrival time for messages without header).
template <class M>
double stampOf(const M& m, std::true_type)
{
  return m.header.stamp.toSec();
}
template <class M>
double stampOf(const M&, std::false_type)
{
  return ::ros::Time::now().toSec();
}

template <class M>
::ros::Subscriber counter(::ros::NodeHandle& nh, const std::string& topic)
{
  return nh.subscribe<M>(
      topic, 2000,
      boost::function<void(const typename M::ConstPtr&)>(
          [topic](const typename M::ConstPtr& m)
          {
            const double t = stampOf(
                *m, std::integral_constant<bool, ::ros::message_traits::HasHeader<M>::value>());
            std::lock_guard<std::mutex> lock(g_mutex);
            g_stamps[topic].push_back(t);
          }));
}

void onTruth(const cdpr_printer::SimTruth::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_truth = *m;
  if (g_record_angles)
  {
    g_truth_angle[msKey(m->header.stamp)] = m->motor_angle_rad[0];
  }
}

void onState(const cdpr_printer::WinchState::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_state = *m;
  if (g_record_angles && m->drives.size() == 4)
  {
    g_state_angle[msKey(m->header.stamp)] = m->drives[0].motor_angle_rad;
  }
}

void onNorthScan(const sensor_msgs::LaserScan::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_north = *m;
}

void onBarrier(const std_msgs::Bool::ConstPtr& m)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_barrier = m->data;
}

// Messages of a topic stamped in [t0, t1).
int countIn(const std::string& topic, double t0, double t1)
{
  std::lock_guard<std::mutex> lock(g_mutex);
  int n = 0;
  for (double t : g_stamps[topic])
  {
    n += (t >= t0 && t < t1) ? 1 : 0;
  }
  return n;
}

// Waits until `sim_s` of simulated time have passed (false on a wall-clock timeout).
bool waitSim(double sim_s, double wall_timeout_s = 20.0)
{
  const ::ros::Time end = ::ros::Time::now() + ::ros::Duration(sim_s);
  const ::ros::WallTime wall_end = ::ros::WallTime::now() + ::ros::WallDuration(wall_timeout_s);
  while (::ros::ok() && ::ros::Time::now() < end)
  {
    if (::ros::WallTime::now() > wall_end)
    {
      return false;
    }
    ::ros::WallDuration(0.002).sleep();
  }
  return true;
}

template <class F>
bool waitFor(F condition, double wall_timeout_s)
{
  const ::ros::WallTime end = ::ros::WallTime::now() + ::ros::WallDuration(wall_timeout_s);
  while (::ros::ok() && ::ros::WallTime::now() < end)
  {
    {
      std::lock_guard<std::mutex> lock(g_mutex);
      if (condition())
      {
        return true;
      }
    }
    ::ros::WallDuration(0.005).sleep();
  }
  return false;
}

cdpr_printer::SimTruth truth()
{
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_truth;
}

bool injectFault(const std::string& fault, const std::string& target, double duration_s,
                 bool clear = false)
{
  cdpr_printer::InjectFault srv;
  srv.request.fault = fault;
  srv.request.target = target;
  srv.request.duration_s = duration_s;
  srv.request.clear = clear;
  return ::ros::service::call("/sim/inject_fault", srv) && srv.response.success;
}

TEST(WinchSimGraph, PublishesEveryTopicAtItsRateMovesBAndInjectsFaults)
{
  ::ros::NodeHandle nh;
  ::ros::Subscriber subs[] = {
      counter<sensor_msgs::LaserScan>(nh, "/lidar_north/scan"),
      counter<sensor_msgs::LaserScan>(nh, "/lidar_south/scan"),
      counter<sensor_msgs::LaserScan>(nh, "/lidar_vertical/scan"),
      counter<sensor_msgs::Imu>(nh, "/drum/imu"),
      counter<cdpr_printer::CableAccelerations>(nh, "/drum/cable_accel"),
      counter<sensor_msgs::Range>(nh, "/drum/valve_distance"),
      counter<cdpr_printer::WinchState>(nh, "/winch/state"),
      counter<cdpr_printer::SimTruth>(nh, "/sim/truth"),
      counter<std_msgs::Bool>(nh, "/safety/light_barrier"),
      counter<sensor_msgs::PointCloud2>(nh, "/sim/structure"),
  };
  ::ros::Subscriber truth_sub = nh.subscribe("/sim/truth", 10, onTruth);
  ::ros::Subscriber state_sub = nh.subscribe("/winch/state", 10, onState);
  ::ros::Subscriber scan_sub = nh.subscribe("/lidar_north/scan", 10, onNorthScan);
  ::ros::Subscriber barrier_sub = nh.subscribe("/safety/light_barrier", 10, onBarrier);
  ::ros::Publisher command_pub = nh.advertise<cdpr_printer::WinchCommand>("/winch/command", 10);

  // Drives configured and ready (the driver boots them over the bus).
  ASSERT_TRUE(
      waitFor([] { return g_state.safety == cdpr_printer::WinchState::SAFETY_READY; }, 20.0))
      << "winch driver not ready: " << g_state.safety_text;

  // Rates in simulated time over 4 s.
  const char* const topics[] = {"/lidar_north/scan", "/lidar_south/scan", "/lidar_vertical/scan",
                                "/drum/imu",         "/drum/cable_accel", "/drum/valve_distance",
                                "/winch/state",      "/sim/truth",        "/safety/light_barrier"};
  // Expected rates (Hz, sim time): config/sim/sensors.yaml and the 10 ms SYNC / step.
  const double rates[] = {1.0, 1.0, 1.0, 100.0, 100.0, 50.0, 100.0, 100.0, 100.0};
  // Count by stamps over a window of simulated time, read once delivery has caught up (an
  // accelerated run delivers in bursts).
  const double window_s = 4.0;
  const double window_start = ::ros::Time::now().toSec() + 0.5;
  ASSERT_TRUE(waitSim(window_s + 1.5));
  // /clock is the drives' time; a loaded plant publishes its sensors a little later.
  const double window_end = window_start + window_s;
  ASSERT_TRUE(waitFor([window_end] { return g_truth.header.stamp.toSec() > window_end + 0.6; }, 30.0))
      << "the plant's truth did not reach the end of the window";
  for (int k = 0; k < 9; ++k)
  {
    const double measured = countIn(topics[k], window_start, window_start + window_s) / window_s;
    // Scans: 3 to 5 revolutions in the window; the fast topics within 10 %.
    const double tolerance = rates[k] < 2.0 ? 0.26 : 0.1 * rates[k];
    EXPECT_NEAR(measured, rates[k], tolerance) << topics[k];
  }

  // Pay out the taut cable 0 at 100 rad/s of motor for 2 s of simulated time.
  std_srvs::Trigger enable;
  ASSERT_TRUE(::ros::service::call("/winch/enable", enable) && enable.response.success)
      << enable.response.message;
  ASSERT_TRUE(
      waitFor([] { return g_state.safety == cdpr_printer::WinchState::SAFETY_ENABLED; }, 10.0));
  const cdpr_printer::SimTruth t0 = truth();
  const double driver_angle0 = []
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    return g_state.drives.size() == 4 ? g_state.drives[0].motor_angle_rad : 0.0;
  }();
  const double truth_angle0 = t0.motor_angle_rad[0];
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_record_angles = true;
  }
  const double speed_rad_s = 100.0;
  const ::ros::Time end = ::ros::Time::now() + ::ros::Duration(2.0);
  cdpr_printer::WinchCommand command;
  command.enable = true;
  while (::ros::ok() && ::ros::Time::now() < end)
  {
    command.header.stamp = ::ros::Time::now();
    command.motor_velocity_rad_s = {speed_rad_s, 0.0, 0.0, 0.0};
    command_pub.publish(command);
    ASSERT_TRUE(waitSim(0.01));
  }
  command.header.stamp = ::ros::Time::now();
  command.motor_velocity_rad_s = {0.0, 0.0, 0.0, 0.0};
  command_pub.publish(command);
  ASSERT_TRUE(waitSim(0.3));
  // The stamp of a /winch/state is the time its encoders were read: at 100 rad/s the angle
  // the driver reports at stamp t matches the plant's at t (a 10 ms error would be 1 rad).
  std::vector<double> lag_s;
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_record_angles = false;
    for (const auto& [ms, angle] : g_state_angle)
    {
      const auto truth_it = g_truth_angle.find(ms);
      const double plant_turned = truth_it == g_truth_angle.end() ? 0.0 : truth_it->second - truth_angle0;
      if (truth_it != g_truth_angle.end() && plant_turned > 40.0 && plant_turned < 160.0)
      {
        lag_s.push_back(((truth_it->second - truth_angle0) - (angle - driver_angle0)) / speed_rad_s);
      }
    }
  }
  ASSERT_GT(lag_s.size(), 50u) << "states paired with truth by stamp";
  std::sort(lag_s.begin(), lag_s.end());
  const double median_lag_s = lag_s[lag_s.size() / 2];
  std::printf("winch state stamp vs plant: median %.4f s, p10 %.4f s, p90 %.4f s (%zu pairs)\n",
              median_lag_s, lag_s[lag_s.size() / 10], lag_s[lag_s.size() * 9 / 10], lag_s.size());
  EXPECT_LT(std::abs(median_lag_s), 0.003) << "the encoder angles are not those of their stamp";
  const cdpr_printer::SimTruth t1 = truth();
  const double turned = t1.motor_angle_rad[0] - t0.motor_angle_rad[0];
  // 2 s at 100 rad/s: 200 rad, less the loop lag and the command latency.
  EXPECT_NEAR(turned, 200.0, 12.0);
  EXPECT_NEAR(t1.motor_angle_rad[1] - t0.motor_angle_rad[1], 0.0, 0.05);
  // The driver reports the same motor angle as the plant turned (encoder resolution).
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    ASSERT_EQ(g_state.drives.size(), 4u);
    // Both at rest now: the encoder (4096 counts per turn) saw the plant's motor turn.
    EXPECT_NEAR(g_state.drives[0].motor_angle_rad - driver_angle0, turned, 0.01);
    EXPECT_NEAR(g_state.drives[0].motor_velocity_rad_s, 0.0, 0.1);
  }
  const double paid = t1.payout_m[0] - t0.payout_m[0];
  const double reduction = 4.0 / 459.0;
  // Pay-out = drum angle times the coiled radius (bare core 3 cm, a few layers of 3 mm).
  EXPECT_GT(paid, turned * reduction * 0.030);
  EXPECT_LT(paid, turned * reduction * 0.080);
  // Cable 0 (north-west) got longer: B moved down and away from its pulley.
  EXPECT_LT(t1.b.z, t0.b.z - 0.1 * paid);
  const double d0 = std::hypot(t0.b.x + 2.40, t0.b.y - 2.90);
  const double d1 = std::hypot(t1.b.x + 2.40, t1.b.y - 2.90);
  EXPECT_GT(d1, d0);

  // Faults: light barrier, lidar blackout.
  ASSERT_TRUE(injectFault("light_barrier", "", 1.0));
  EXPECT_TRUE(waitFor([] { return g_barrier; }, 5.0));
  EXPECT_TRUE(waitFor([] { return !g_barrier; }, 10.0));
  ASSERT_TRUE(injectFault("lidar_blackout", "north", 0.0));
  // A scan begun after the fault is dark. (Counting scans from the latest received one is
  // not enough on a loaded machine: scans from before the fault may still be queued.)
  const double t_fault = ::ros::Time::now().toSec();
  ASSERT_TRUE(waitFor([t_fault] { return g_north.header.stamp.toSec() > t_fault + 0.05; }, 10.0));
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    int finite = 0;
    for (float r : g_north.ranges)
    {
      finite += std::isfinite(r) ? 1 : 0;
    }
    EXPECT_EQ(finite, 0);
  }
  ASSERT_TRUE(injectFault("lidar_blackout", "north", 0.0, true));
  EXPECT_FALSE(injectFault("no_such_fault", "", 0.0));
}
}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ::ros::init(argc, argv, "winch_sim_test");
  ::ros::AsyncSpinner spinner(2);
  spinner.start();
  const int result = RUN_ALL_TESTS();
  spinner.stop();
  return result;
}
