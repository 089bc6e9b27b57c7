// rostest: the closed loop of the main job (winch_sim + winch_driver + sim_demo) on a quarter
// circle. B must follow the path within the machine's 5 cm goal; on the states paired with
// the truth of their plant step, the FK of the kinematics core must agree with the
// independent plant and be certified, its pay-outs match the plant's, its slack cable too.
#include <diagnostic_msgs/DiagnosticStatus.h>
#include <gtest/gtest.h>
#include <ros/ros.h>

#include <map>
#include <string>

namespace
{
diagnostic_msgs::DiagnosticStatus::ConstPtr g_result;

void onResult(const diagnostic_msgs::DiagnosticStatus::ConstPtr& msg)
{
  g_result = msg;
}

TEST(SimDemo, TracksThePathWithCertifiedKinematics)
{
  ::ros::NodeHandle nh;
  ::ros::Subscriber sub = nh.subscribe("/sim_demo/result", 1, onResult);
  const ::ros::WallTime deadline = ::ros::WallTime::now() + ::ros::WallDuration(80.0);
  while (::ros::ok() && !g_result && ::ros::WallTime::now() < deadline)
  {
    ::ros::spinOnce();
    ::ros::WallDuration(0.05).sleep();
  }
  ASSERT_TRUE(g_result) << "no result from sim_demo";
  std::map<std::string, double> values;
  for (const auto& kv : g_result->values)
  {
    values[kv.key] = std::stod(kv.value);
  }
  EXPECT_EQ(g_result->level, diagnostic_msgs::DiagnosticStatus::OK) << g_result->message;
  // A quarter of a 0.4 m circle is 0.63 m long.
  EXPECT_NEAR(values["path_length_m"], 0.5 * M_PI * 0.4, 0.05);
  EXPECT_LT(values["tracking_max_m"], 0.05);
  EXPECT_LT(values["tracking_rms_m"], 0.02);
  EXPECT_LT(values["fk_error_max_m"], 1e-3);
  EXPECT_DOUBLE_EQ(values["fk_certified_fraction"], 1.0);
  EXPECT_EQ(values["skipped_commands"], 0.0);
  EXPECT_GT(values["cycles"], 1500.0);
  // The checks ran on states paired with the truth of their own plant step, nearly all of
  // them (a state can miss its truth when the simulator's thread runs a step late).
  EXPECT_GT(values["checked_states"], 0.95 * values["cycles"]);
  EXPECT_LT(values["unpaired_states"] + values["repeated_truths"], 0.05 * values["cycles"]);
  // Core pay-out vs the plant's: the wrap stretch the core neglects (< 0.1 mm).
  EXPECT_LT(values["payout_error_max_m"], 1e-4);
  EXPECT_GT(values["single_slack_states"], 0.5 * values["checked_states"]);
  EXPECT_DOUBLE_EQ(values["slack_agreement_fraction"], 1.0);
}
}  // namespace

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  ::ros::init(argc, argv, "sim_demo_test");
  return RUN_ALL_TESTS();
}
