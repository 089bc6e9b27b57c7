// rostest: the controller dies while printing (SIGKILL: it sends nothing more). The winch
// driver's command timeout is the last line: within that timeout (in machine time: the
// configured wall-clock value times the speed-up, as the driver keeps it) the driver reports
// the timeout and commands zero, and the motors' measured speeds go to zero and stay there.
#include "controller_fixture.h"

#include "cdpr_printer/can/winch_driver_config.h"
#include "cdpr_printer/core/config.h"

#include <ros/network.h>
#include <xmlrpcpp/XmlRpc.h>

#include <signal.h>
#include <sys/types.h>

using cdpr_printer::test::ControllerWatch;

namespace
{
constexpr double kAtRest_rad_s = 0.05;

/// The process id of a node, from its own XML-RPC server (getPid); -1 if it cannot be had.
int nodePid(const std::string& node)
{
  XmlRpc::XmlRpcValue args, result, payload;
  args[0] = ::ros::this_node::getName();
  args[1] = node;
  if (!::ros::master::execute("lookupNode", args, result, payload, true))
  {
    return -1;
  }
  std::string host;
  uint32_t port = 0;
  if (!::ros::network::splitURI(static_cast<std::string>(payload), host, port))
  {
    return -1;
  }
  XmlRpc::XmlRpcClient client(host.c_str(), static_cast<int>(port), "/");
  XmlRpc::XmlRpcValue request, response;
  request[0] = ::ros::this_node::getName();
  if (!client.execute("getPid", request, response) || response.getType() != XmlRpc::XmlRpcValue::TypeArray ||
      response.size() < 3 || static_cast<int>(response[0]) != 1)
  {
    return -1;
  }
  return static_cast<int>(response[2]);
}
}  // namespace

TEST(ControllerKilled, TheDriversTimeoutStopsTheDrives)
{
  ::ros::NodeHandle pnh("~");
  double speedup = 1.0;
  std::string config_path;
  ASSERT_TRUE(pnh.getParam("speedup", speedup));
  ASSERT_TRUE(pnh.getParam("winch_driver_config", config_path));
  const cdpr_printer::core::Geometry geometry =
      cdpr_printer::core::loadGeometryFile(cdpr_printer::core::configPath("geometry/reference.yaml"));
  const cdpr_printer::can::WinchDriverConfig config =
      cdpr_printer::can::loadWinchDriverConfig(config_path, geometry);
  // The driver keeps its loss detection at its wall-clock length: machine time x speed-up.
  const double timeout_s = config.command_timeout_s * std::max(1.0, speedup);

  ControllerWatch w;
  ASSERT_TRUE(w.waitForPrinting(5.0, 90.0));
  ASSERT_GT(ControllerWatch::maxAbsMotorSpeed(*w.lastWinch()), 1.0) << "the winches should turn";
  const int pid = nodePid("/velocity_controller");
  ASSERT_GT(pid, 1);
  ASSERT_EQ(::kill(pid, SIGKILL), 0);
  const double killed_s = ::ros::Time::now().toSec();
  ASSERT_TRUE(w.waitSim(3.0, 30.0));

  const auto commands = w.commands();
  ASSERT_FALSE(commands.empty());
  const auto& last = commands.back();
  EXPECT_LT(last.t_s, killed_s + 0.1) << "commands after the kill";
  EXPECT_TRUE(ControllerWatch::nonZero(*last.msg)) << "the last command should be a motion";

  double timeout_at_s = -1.0, at_rest_since_s = -1.0, moving_at_kill = 0.0;
  int after_rest = 0;
  for (const auto& s : w.winchStates())
  {
    const double t = s.msg->header.stamp.toSec();
    const double v = ControllerWatch::maxAbsMotorSpeed(*s.msg);
    if (s.order < last.order)
    {
      moving_at_kill = v;
      continue;
    }
    if (s.msg->command_timeout && timeout_at_s < 0.0)
    {
      timeout_at_s = t;
      for (const auto& d : s.msg->drives)
      {
        EXPECT_EQ(d.commanded_velocity_rad_s, 0.0) << "drive " << int(d.node_id);
      }
    }
    if (timeout_at_s >= 0.0)
    {
      EXPECT_TRUE(s.msg->command_timeout) << "the timeout must hold without commands";
    }
    if (v < kAtRest_rad_s && at_rest_since_s < 0.0)
    {
      at_rest_since_s = t;
    }
    if (at_rest_since_s >= 0.0)
    {
      ++after_rest;
      EXPECT_LT(v, kAtRest_rad_s) << "a motor turned again at " << t << " s";
    }
  }
  ASSERT_GT(moving_at_kill, 1.0);
  ASSERT_GE(timeout_at_s, 0.0) << "the driver never reported the command timeout";
  ASSERT_GE(at_rest_since_s, 0.0) << "the motors never came to rest";
  // From the last command's reception (machine time here, as the driver received it at
  // the same moment): the timeout, the SYNC on which it is seen, the age of this node's clock.
  const double command_s = last.t_s;
  ROS_INFO("last command (state of %.3f s) received at %.3f s; driver timeout reported at %.3f s "
           "(+%.3f s, limit %.3f s); motors at rest at %.3f s (+%.3f s)",
           last.msg->header.stamp.toSec(), command_s, timeout_at_s, timeout_at_s - command_s, timeout_s, at_rest_since_s,
           at_rest_since_s - command_s);
  EXPECT_LE(timeout_at_s - command_s, timeout_s + 5.0 * config.sync_period_s);
  // The motors' own velocity loop needs a few time constants from printing speed.
  EXPECT_LE(at_rest_since_s - command_s, timeout_s + 0.3);
  EXPECT_GT(after_rest, 100);
}

int main(int argc, char** argv)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, "controller_killed_test");
  ros::NodeHandle nh;
  return RUN_ALL_TESTS();
}
