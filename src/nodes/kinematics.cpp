// kinematics: the state estimator at 100 Hz (estimation::StateEstimator). On each
// /winch/state it publishes /cdpr/state and tf world -> drum at once; lidar fixes
// (/cdpr/lidar_pose, /cdpr/lidar_height) re-anchor it, /cdpr/slack tells which cable is
// slack, /drum/valve/command feeds the load-mass model. Services ~solve_ik, ~solve_fk;
// diagnostics.
#include <cdpr_printer/SolveIk.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <ros/ros.h>
#include <std_msgs/Float64.h>
#include <tf2_ros/transform_broadcaster.h>

#include <algorithm>
#include <string>

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/estimation/sync_clock.h"
#include "cdpr_printer/ros/parameters.h"
#include "cdpr_printer/ros/state_conversions.h"

using namespace cdpr_printer;
namespace cros = cdpr_printer::ros_io;
namespace est = cdpr_printer::estimation;

namespace
{
est::StateEstimatorConfig loadConfig(const ::ros::NodeHandle& pnh, const core::Geometry& g)
{
  est::StateEstimatorConfig c = est::loadStateEstimatorConfigFile(
      cros::stringParam(pnh, "config", core::configPath("estimation.yaml")), g);
  // Overrides for tests and comparisons (e.g. a 5 % wrong start, a constant radius).
  c.radius.initial_radius_m = cros::doubleParam(pnh, "initial_drum_radius",
                                                c.radius.initial_radius_m, c.radius.min_radius_m,
                                                c.radius.max_radius_m);
  c.estimate_radius = cros::boolParam(pnh, "estimate_radius", c.estimate_radius);
  c.initial_mass_kg = cros::doubleParam(pnh, "initial_mass", c.initial_mass_kg, c.empty_mass_kg,
                                        g.platform.empty_mass_kg + g.platform.powder_capacity_kg);
  return c;
}

class KinematicsNode
{
public:
  KinematicsNode(::ros::NodeHandle& nh, ::ros::NodeHandle& pnh)
    : geometry_(cros::loadGeometryParam(pnh))
    , estimator_(geometry_, loadConfig(pnh, geometry_))
    , clock_(cros::doubleParam(pnh, "sync_period", 0.01, 1e-4, 1.0))
  {
    frame_id_ = cros::stringParam(pnh, "frame_id", "world");
    child_frame_id_ = cros::stringParam(pnh, "child_frame_id", "drum");
    // The 10 ms chain: no Nagle delay, publish from the callback.
    state_pub_ = nh.advertise<cdpr_printer::CdprState>("cdpr/state", 20);
    const auto fast = ::ros::TransportHints().tcpNoDelay();
    winch_sub_ = nh.subscribe("winch/state", 20, &KinematicsNode::onWinch, this, fast);
    pose_sub_ = nh.subscribe("cdpr/lidar_pose", 5, &KinematicsNode::onPose, this, fast);
    height_sub_ = nh.subscribe("cdpr/lidar_height", 5, &KinematicsNode::onHeight, this, fast);
    slack_sub_ = nh.subscribe("cdpr/slack", 20, &KinematicsNode::onSlack, this, fast);
    valve_sub_ = nh.subscribe("drum/valve/command", 10, &KinematicsNode::onValve, this);
    mass_sub_ = pnh.subscribe("load_mass", 2, &KinematicsNode::onMass, this);
    ik_srv_ = pnh.advertiseService("solve_ik", &KinematicsNode::onSolveIk, this);
    fk_srv_ = pnh.advertiseService("solve_fk", &KinematicsNode::onSolveFk, this);
    updater_.setHardwareID("state estimator");
    updater_.add("state", this, &KinematicsNode::diagnose);
    diag_timer_ = pnh.createTimer(::ros::Duration(1.0),
                                  [this](const ::ros::TimerEvent&) { updater_.update(); });
    const est::StateEstimatorConfig& c = estimator_.config();
    ROS_INFO("kinematics: initial drum radius %.4f m (%s), load %.1f kg; waiting for a lidar fix",
             c.radius.initial_radius_m, c.estimate_radius ? "estimated" : "constant",
             estimator_.loadMass());
  }

private:
  void onWinch(const cdpr_printer::WinchState::ConstPtr& msg)
  {
    est::WinchSample sample;
    std::string error;
    if (!cros::fromMsg(*msg, &sample, &error))
    {
      ++bad_inputs_;
      ROS_WARN_THROTTLE(5.0, "kinematics: %s", error.c_str());
      return;
    }
    // Fixes are aligned with SYNC times, not with the (possibly late) publishing stamp.
    sample.stamp_s = clock_.time(sample.sequence, sample.stamp_s);
    const est::EstimatedState& s = estimator_.onWinchState(sample);
    cros::toMsg(s, frame_id_, &state_msg_);
    state_pub_.publish(state_msg_);
    // One transform per stamp: a repeat is TF_REPEATED_DATA in every listener.
    if (s.valid() && s.stamp_s > last_tf_stamp_s_)
    {
      cros::toTransform(s, frame_id_, child_frame_id_, &tf_msg_);
      tf_.sendTransform(tf_msg_);
      last_tf_stamp_s_ = s.stamp_s;
    }
    if (s.status != last_status_)
    {
      if (s.status == est::StateStatus::kOk)
        ROS_INFO("kinematics: state ok");
      else
        ROS_WARN("kinematics: state %s: %s", est::toString(s.status), s.text.data());
      last_status_ = s.status;
    }
  }

  template <class Fix, class Msg>
  void applyFix(const Msg& msg, const char* what)
  {
    Fix fix;
    std::string error;
    if (!cros::fromMsg(msg, &fix, &error))
    {
      ++bad_inputs_;
      ROS_WARN_THROTTLE(5.0, "kinematics: %s ignored: %s", what, error.c_str());
      return;
    }
    const est::FixResult r = fixResult(fix);
    if (r.outcome == est::FixOutcome::kRejected || r.outcome == est::FixOutcome::kTooOld ||
        r.outcome == est::FixOutcome::kInvalid)
    {
      ROS_WARN_THROTTLE(2.0, "kinematics: %s %s: %s (innovation %.1f mm)", what,
                        est::toString(r.outcome), r.message, 1e3 * r.innovation_m.norm());
    }
    else if (r.outcome == est::FixOutcome::kAnchored)
    {
      ROS_INFO("kinematics: %s: %s", what, r.message);
    }
  }
  est::FixResult fixResult(const est::PoseFix& f) { return estimator_.onPoseFix(f); }
  est::FixResult fixResult(const est::HeightFix& f) { return estimator_.onHeightFix(f); }

  void onPose(const geometry_msgs::PoseWithCovarianceStamped::ConstPtr& msg)
  {
    applyFix<est::PoseFix>(*msg, "lidar pose");
  }
  void onHeight(const cdpr_printer::HeightEstimate::ConstPtr& msg)
  {
    applyFix<est::HeightFix>(*msg, "lidar height");
  }
  void onSlack(const cdpr_printer::SlackState::ConstPtr& msg)
  {
    estimator_.onSlack(cros::fromMsg(*msg));
  }
  void onValve(const std_msgs::Float64::ConstPtr& msg)
  {
    estimator_.onValve(estimator_.state().stamp_s, msg->data);
  }
  void onMass(const std_msgs::Float64::ConstPtr& msg)
  {
    estimator_.setLoadMass(msg->data);
    ROS_INFO("kinematics: load mass set to %.2f kg", estimator_.loadMass());
  }

  bool onSolveIk(cdpr_printer::SolveIk::Request& req, cdpr_printer::SolveIk::Response& res)
  {
    const double mass = req.mass_kg > 0.0 ? req.mass_kg : estimator_.loadMass();
    const core::IkResult ik =
        core::solveIk(estimator_.model(), Eigen::Vector3d(req.b.x, req.b.y, req.b.z), mass);
    res.success = ik.count > 0;
    res.message = ik.ok() ? "ok" : std::string(core::toString(ik.status)) + ": " + ik.message;
    cros::toMsg(ik, &res.solutions);
    return true;
  }

  bool onSolveFk(cdpr_printer::SolveFk::Request& req, cdpr_printer::SolveFk::Response& res)
  {
    const double mass = req.mass_kg > 0.0 ? req.mass_kg : estimator_.loadMass();
    core::CableArray l0;
    std::copy(req.free_length_m.begin(), req.free_length_m.end(), l0.begin());
    const bool current = req.guess.x == 0.0 && req.guess.y == 0.0 && req.guess.z == 0.0;
    const core::FkResult fk =
        current && estimator_.anchored()
            ? core::solveFk(estimator_.model(), l0, mass, estimator_.state().robot)
            : core::solveFkFromPose(estimator_.model(), l0, mass,
                                    Eigen::Vector3d(req.guess.x, req.guess.y, req.guess.z));
    cros::toMsg(fk, &res);
    return true;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& d)
  {
    const est::EstimatedState& s = estimator_.state();
    const est::EstimatorCounters& c = estimator_.counters();
    using diagnostic_msgs::DiagnosticStatus;
    d.summary(s.status == est::StateStatus::kOk         ? DiagnosticStatus::OK
              : s.status == est::StateStatus::kDegraded ? DiagnosticStatus::WARN
                                                        : DiagnosticStatus::ERROR,
              s.text.data());
    d.addf("B, sigma (m)", "%.4f %.4f %.4f, %.4f", s.robot.b_m.x(), s.robot.b_m.y(),
           s.robot.b_m.z(), std::sqrt(s.b_covariance_m2.trace()));
    d.add("slack cable", s.slack_cable);
    d.add("slack from accelerometers", s.slack_from_accelerometers);
    for (int k = 0; k < core::kNumCables; ++k)
    {
      d.add("drum radius " + std::to_string(k) + " (m)", s.drum_radius_m[k]);
      d.add("radius updates " + std::to_string(k), estimator_.radii().updates(k));
    }
    d.add("load mass (kg)", s.load_mass_kg);
    d.add("lidar fix age (s)", s.lidar_fix_age_s);
    d.add("height fix age (s)", s.height_fix_age_s);
    d.add("winch states", c.winch_states);
    d.add("FK uncertified (total)", c.fk_uncertified_total);
    d.add("FK implausible jumps / anchor pay-outs refused",
          std::to_string(c.fk_implausible) + " / " + std::to_string(c.anchor_refused));
    d.add("fixes x-y / z", std::to_string(c.pose_fixes) + " / " + std::to_string(c.height_fixes));
    d.add("fixes refused / too old", std::to_string(c.fixes_rejected) + " / " +
                                         std::to_string(c.fixes_too_old));
    d.add("re-anchors", c.reanchors);
    d.add("slack answers inconsistent with the pose", c.slack_inconsistent);
    d.addf("update time mean / max (us)", "%.1f / %.1f",
           c.update_time_sum_us / std::max(1L, c.winch_states), c.update_time_max_us);
    d.add("FK time last (us)", s.fk_time_us);
    d.add("bad input messages", bad_inputs_);
    d.add("winch state stamp lateness (s)", clock_.lastLateness());
  }

  core::Geometry geometry_;
  est::StateEstimator estimator_;
  est::SyncClock clock_;
  std::string frame_id_, child_frame_id_;
  ::ros::Publisher state_pub_;
  ::ros::Subscriber winch_sub_, pose_sub_, height_sub_, slack_sub_, valve_sub_, mass_sub_;
  ::ros::ServiceServer ik_srv_, fk_srv_;
  tf2_ros::TransformBroadcaster tf_;
  diagnostic_updater::Updater updater_;
  ::ros::Timer diag_timer_;
  cdpr_printer::CdprState state_msg_;
  geometry_msgs::TransformStamped tf_msg_;
  double last_tf_stamp_s_ = -1.0;
  est::StateStatus last_status_ = est::StateStatus::kInvalid;
  long bad_inputs_ = 0;
};
}  // namespace

int main(int argc, char** argv)
{
  ::ros::init(argc, argv, "kinematics");
  ::ros::NodeHandle nh;
  ::ros::NodeHandle pnh("~");
  try
  {
    KinematicsNode node(nh, pnh);
    // One thread: callbacks are serialised, the estimator needs no lock.
    ::ros::spin();
  }
  catch (const std::exception& e)
  {
    ROS_FATAL("kinematics: %s", e.what());
    return 1;
  }
  return 0;
}
