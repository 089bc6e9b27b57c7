// The velocity law in closed loop with the core's own kinematics as the machine (L0 from the
// motor speeds, B from the certified FK), and the limits on their own.
#include "cdpr_printer/control/velocity_controller.h"

#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cdpr_printer;
namespace test = cdpr_printer::test;

namespace
{
const control::Trajectory& defaultCurve()
{
  static const control::Trajectory curve(
      control::loadTrajectoryFile(test::shippedConfig("trajectories/default.yaml"),
                                  test::referenceGeometry())
          .points);
  return curve;
}

/// A machine made of the core kinematics: the free spans follow the motor speeds exactly
/// (known drum radius), B is the FK of the free spans.
class KinematicMachine
{
public:
  KinematicMachine(const Eigen::Vector3d& b0, double mass_kg)
    : model_(core::KinematicsModel::fromGeometry(test::referenceGeometry())), mass_kg_(mass_kg)
  {
    // Lengths of the first feasible triplet; the fourth cable's taut length from another
    // triplet that holds it, plus 2 cm of slack.
    const core::IkResult ik = core::solveIk(model_, b0, mass_kg);
    EXPECT_GE(ik.count, 2);
    const core::TripletIkSolution& s = ik.solutions[0];
    int slack = 0 + 1 + 2 + 3;
    for (int k = 0; k < 3; ++k)
    {
      l0_[s.taut[k]] = s.cables[k].l0_m;
      slack -= s.taut[k];
    }
    for (int n = 1; n < ik.count; ++n)
    {
      for (int k = 0; k < 3; ++k)
      {
        if (ik.solutions[n].taut[k] == slack)
        {
          l0_[slack] = ik.solutions[n].cables[k].l0_m + 0.02;
        }
      }
    }
    const core::FkResult fk = core::solveFkFromPose(model_, l0_, mass_kg, b0);
    EXPECT_TRUE(fk.ok()) << fk.message;
    state_ = fk.state;
    slack_ = fk.slack_cable;
  }

  void step(const std::array<double, 4>& motor_rad_s, double radius_m, double dt)
  {
    for (int i = 0; i < 4; ++i)
    {
      l0_[i] += motor_rad_s[i] * test::referenceGeometry().winch.reduction * radius_m * dt;
    }
    const core::FkResult fk = core::solveFk(model_, l0_, mass_kg_, state_);
    ASSERT_TRUE(fk.ok()) << fk.message;
    state_ = fk.state;
    slack_ = fk.slack_cable;
  }

  control::ControlInput input(double radius_m) const
  {
    control::ControlInput in;
    in.b_m = state_.b_m;
    in.inverse_jacobian = core::inverseJacobian(model_, state_);
    in.drum_radius_m.fill(radius_m);
    in.slack_cable = -1;
    return in;
  }
  const Eigen::Vector3d& b() const { return state_.b_m; }
  const core::CableArray& l0() const { return l0_; }
  int slackCable() const { return slack_; }

private:
  core::KinematicsModel model_;
  double mass_kg_;
  core::CableArray l0_{};
  core::RobotState state_;
  int slack_ = -1;
};
}  // namespace

TEST(CommandScale, KeepsTheDirectionUnderSpeedAndAccelerationLimits)
{
  // Over-speed: one factor for all four motors.
  const double s1 = control::commandScale({800, -400, 200, 0}, {780, -390, 190, 0}, 400.0, 50.0);
  EXPECT_DOUBLE_EQ(s1, 0.5);
  // Acceleration: from rest, the largest change is the bound.
  const double s2 = control::commandScale({100, -50, 25, 10}, {0, 0, 0, 0}, 400.0, 4.0);
  EXPECT_NEAR(s2, 0.04, 1e-12);
  // Within the limits: untouched.
  EXPECT_DOUBLE_EQ(control::commandScale({10, 10, 10, 10}, {9, 9, 9, 9}, 400.0, 4.0), 1.0);
  // A reversal faster than allowed cannot keep the bound: the factor stays in [0, 1].
  const double s3 = control::commandScale({100, -100, 0, 0}, {-100, 100, 0, 0}, 400.0, 4.0);
  EXPECT_GE(s3, 0.0);
  EXPECT_LE(s3, 1.0);
}

TEST(VelocityController, ConvergesToTheCurveFromAnOffsetAndHoldsTheSpeed)
{
  const control::Trajectory& curve = defaultCurve();
  const double radius = 0.035;
  // Start 4 cm to the side of the curve, 3 cm below the layer height.
  const Eigen::Vector2d p0 = curve.point(1.0);
  const Eigen::Vector2d t0 = curve.tangent(1.0);
  const Eigen::Vector3d b0(p0.x() - 0.04 * t0.y(), p0.y() + 0.04 * t0.x(), 0.97);
  KinematicMachine machine(b0, 30.0);
  control::VelocityController controller(control::VelocityControllerConfig(),
                                         test::referenceGeometry(), curve);
  controller.startAt(machine.b());
  const double dt = 0.01;
  double first_s = 0.0;
  double worst_late = 0.0;
  for (int k = 0; k < 6000; ++k)  // 60 s
  {
    const control::ControlOutput out = controller.update(machine.input(radius), 0.03, 1.0, dt);
    if (k == 0)
    {
      first_s = out.s_m;
      EXPECT_NEAR(std::abs(out.lateral_error_m), 0.04, 2e-3);
    }
    for (double w : out.motor_rad_s)
    {
      ASSERT_LE(std::abs(w), controller.maxMotorSpeed_rad_s() + 1e-9);
    }
    machine.step(out.motor_rad_s, radius, dt);
    if (k > 1500)
    {
      worst_late = std::max(worst_late, std::hypot(out.lateral_error_m, out.height_error_m));
    }
    if (k == 5999)
    {
      // 60 s at 3 cm/s along the curve (the first seconds converge sideways).
      EXPECT_NEAR(out.s_m - first_s, 1.8, 0.03);
    }
  }
  EXPECT_LT(worst_late, 2e-3);
}

TEST(VelocityController, SlackTermReelsInASaggingCable)
{
  const control::Trajectory& curve = defaultCurve();
  KinematicMachine machine(Eigen::Vector3d(curve.point(0).x(), curve.point(0).y(), 1.0), 30.0);
  control::VelocityController controller(control::VelocityControllerConfig(),
                                         test::referenceGeometry(), curve);
  controller.startAt(machine.b());
  control::ControlInput in = machine.input(0.035);
  in.slack_cable = machine.slackCable();
  in.slack_gamma_error_rad = 0.3;  // much slacker than the target
  const control::ControlOutput out = controller.update(in, 0.0, machine.b().z(), 0.01);
  EXPECT_LT(out.slack_rate_m_s, 0.0);
  EXPECT_LT(out.motor_rad_s[in.slack_cable], 0.0);  // pays in
  in.slack_gamma_error_rad = 0.0;  // taut: let it out to the target
  controller.resetMotion();
  EXPECT_GT(controller.update(in, 0.0, machine.b().z(), 0.01).slack_rate_m_s, 0.0);
  in.slack_gamma_error_rad = std::nan("");  // not measured: no term
  EXPECT_EQ(controller.update(in, 0.0, machine.b().z(), 0.01).slack_rate_m_s, 0.0);
}

TEST(VelocityController, KeepsItsBranchAcrossASelfIntersectionInClosedLoop)
{
  const control::Trajectory& curve = defaultCurve();
  // Find the first crossing after s = 0.5 m, start 30 cm before it on the curve.
  const std::vector<Eigen::Vector2d> p = curve.sample(0.005);
  const double ds = curve.length_m() / p.size();
  double crossing_s = -1.0;
  for (int i = 100; i < static_cast<int>(p.size()) && crossing_s < 0; ++i)
  {
    for (int j = 0; j < static_cast<int>(p.size()); ++j)
    {
      if (std::abs(i - j) * ds > 1.0 && (p[i] - p[j]).norm() < 0.004)
      {
        crossing_s = i * ds;
        break;
      }
    }
  }
  ASSERT_GT(crossing_s, 0.0);
  const double s0 = crossing_s - 0.3;
  KinematicMachine machine(Eigen::Vector3d(curve.point(s0).x(), curve.point(s0).y(), 1.0), 30.0);
  control::VelocityController controller(control::VelocityControllerConfig(),
                                         test::referenceGeometry(), curve);
  controller.startAt(machine.b());
  double s = 0.0;
  for (int k = 0; k < 2000; ++k)  // 20 s: 60 cm, through the crossing
  {
    const control::ControlOutput out = controller.update(machine.input(0.035), 0.03, 1.0, 0.01);
    machine.step(out.motor_rad_s, 0.035, 0.01);
    s = out.s_m;
    ASSERT_LT(std::abs(out.lateral_error_m), 0.01) << "at step " << k;
  }
  EXPECT_NEAR(s - s0, 0.6, 0.02);
}
