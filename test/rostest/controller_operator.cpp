// rostest: what an operator does to a printing machine, checked on what the controller
// publishes. A stop and a pause called at once from two threads end stopped (never paused),
// with no enabled non-zero command after the stop's answer, and a later resume prints again.
// A resume while the light barrier is interrupted is refused with the reason. /winch/disable
// stops the print with its reason and closes the valve; /winch/enable alone moves nothing, a
// resume does, under the ramp.
#include "controller_fixture.h"

#include <std_msgs/Float64.h>
#include <std_srvs/Trigger.h>

#include <thread>

using cdpr_printer::ControllerStatus;
using cdpr_printer::test::ControllerWatch;

namespace
{
std_srvs::Trigger::Response call(const std::string& name)
{
  std_srvs::Trigger t;
  EXPECT_TRUE(ros::service::waitForService(name, ros::Duration(30.0))) << name;
  EXPECT_TRUE(ros::service::call(name, t)) << name;
  return t.response;
}

bool phaseIs(const ControllerWatch& w, uint8_t phase)
{
  const auto s = w.lastStatus();
  return s && s->phase == phase;
}

/// Enabled non-zero commands received after reception order `from`.
int movingCommandsAfter(const ControllerWatch& w, uint64_t from)
{
  int n = 0;
  for (const auto& c : w.commands())
  {
    n += c.order > from && c.msg->enable && ControllerWatch::nonZero(*c.msg) ? 1 : 0;
  }
  return n;
}

uint64_t lastOrder(const ControllerWatch& w)
{
  const auto s = w.statuses();
  return s.empty() ? 0 : s.back().order;
}
}  // namespace

TEST(ControllerOperator, StopWinsOverAPauseAtOnceAndTheDriversDisableStopsThePrint)
{
  ros::NodeHandle nh;
  std::mutex valve_mutex;
  double valve = -1.0;
  ros::Subscriber valve_sub = nh.subscribe<std_msgs::Float64>(
      "/drum/valve/command", 10, [&](const std_msgs::Float64::ConstPtr& m) {
        std::lock_guard<std::mutex> lock(valve_mutex);
        valve = m->data;
      });
  ControllerWatch w;
  ASSERT_TRUE(w.waitForPrinting(3.0, 90.0));

  // 1. Stop and pause at once, three times over (the race is in one control period).
  for (int attempt = 0; attempt < 3; ++attempt)
  {
    std_srvs::Trigger::Response stop, pause;
    std::thread a([&] { stop = call("/velocity_controller/stop"); });
    std::thread b([&] { pause = call("/velocity_controller/pause"); });
    a.join();
    b.join();
    EXPECT_TRUE(stop.success) << stop.message;
    const uint64_t after_stop = lastOrder(w);
    ASSERT_TRUE(w.waitUntil([&] { return phaseIs(w, ControllerStatus::PHASE_STOPPED); }, 10.0))
        << "attempt " << attempt << ": " << w.lastStatus()->state;
    ASSERT_TRUE(w.waitSim(1.0, 30.0));
    EXPECT_EQ(w.lastStatus()->phase, ControllerStatus::PHASE_STOPPED) << "attempt " << attempt;
    EXPECT_EQ(w.lastStatus()->stop_reason, "operator stop");
    // At most the one command computed before the stop was heard.
    EXPECT_LE(movingCommandsAfter(w, after_stop), 1) << "attempt " << attempt;
    const std_srvs::Trigger::Response resume = call("/velocity_controller/resume");
    EXPECT_TRUE(resume.success) << resume.message;
    ASSERT_TRUE(w.waitUntil([&] { return phaseIs(w, ControllerStatus::PHASE_PRINTING); }, 30.0))
        << "attempt " << attempt << ": no printing after the resume: " << w.lastStatus()->state;
  }

  // 2. A resume while the light barrier is interrupted: refused, and why.
  ASSERT_TRUE(w.inject("light_barrier", "", 0.0, false));
  ASSERT_TRUE(w.waitUntil([&] { return w.lastStatus()->stop_reason == "light barrier"; }, 10.0));
  ASSERT_TRUE(w.waitSim(0.5, 30.0));
  const std_srvs::Trigger::Response refused = call("/velocity_controller/resume");
  EXPECT_FALSE(refused.success);
  EXPECT_NE(refused.message.find("light barrier"), std::string::npos) << refused.message;
  ASSERT_TRUE(w.inject("light_barrier", "", 0.0, true));
  ASSERT_TRUE(w.waitUntil([&] { return phaseIs(w, ControllerStatus::PHASE_PRINTING); }, 60.0))
      << w.lastStatus()->state << " / " << w.lastStatus()->stop_text;
  ASSERT_TRUE(w.waitSim(2.0, 30.0));

  // 3. /winch/disable during the print: stopped with the reason, the valve closed.
  {
    std::lock_guard<std::mutex> lock(valve_mutex);
    EXPECT_EQ(valve, 1.0) << "the valve should be open while printing";
  }
  EXPECT_TRUE(call("/winch/disable").success);
  ASSERT_TRUE(w.waitUntil([&] { return phaseIs(w, ControllerStatus::PHASE_STOPPED); }, 10.0))
      << w.lastStatus()->state;
  EXPECT_EQ(w.lastStatus()->stop_reason, "winch driver stopped");
  EXPECT_NE(w.lastStatus()->stop_text.find("not enabled"), std::string::npos) << w.lastStatus()->stop_text;
  ASSERT_TRUE(w.waitSim(1.0, 30.0));
  {
    std::lock_guard<std::mutex> lock(valve_mutex);
    EXPECT_EQ(valve, 0.0) << "the valve must close";
  }
  // Enabling alone moves nothing: the stop waits for the operator.
  EXPECT_TRUE(call("/winch/enable").success);
  const uint64_t after_enable = lastOrder(w);
  ASSERT_TRUE(w.waitSim(2.0, 30.0));
  EXPECT_EQ(w.lastStatus()->phase, ControllerStatus::PHASE_STOPPED);
  EXPECT_EQ(movingCommandsAfter(w, after_enable), 0);
  const std_srvs::Trigger::Response resume = call("/velocity_controller/resume");
  EXPECT_TRUE(resume.success) << resume.message;
  ASSERT_TRUE(w.waitUntil([&] { return phaseIs(w, ControllerStatus::PHASE_PRINTING); }, 30.0))
      << w.lastStatus()->state << " / " << w.lastStatus()->stop_text;
  ASSERT_TRUE(w.waitSim(3.0, 30.0));
  EXPECT_GT(ControllerWatch::maxAbsMotorSpeed(*w.lastWinch()), 1.0) << "printing again";
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "controller_operator_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();  // the watch's spinner serves every subscription
}
