// cdpr_kinematics: the kinematics core on the command line.
//   cdpr_kinematics [--config FILE]   JSON requests on stdin, one answer per line on stdout
//   cdpr_kinematics --demo            a short readable table of IK and FK at a few poses
#include "kinematics_requests.h"
#include "tool_options.h"

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"

#include <chrono>
#include <cstdio>
#include <iostream>
#include <string>

using namespace cdpr_printer;

namespace
{
template <class F>
double meanMicroseconds(int repeats, F&& f)
{
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < repeats; ++k)
  {
    f();
  }
  const auto t1 = std::chrono::steady_clock::now();
  return std::chrono::duration<double, std::micro>(t1 - t0).count() / repeats;
}

int demo(const core::KinematicsModel& model)
{
  const double mass = 35.0;
  const Eigen::Vector3d poses[] = {
      {0.0, 0.3, 1.0}, {-1.2, 1.5, 0.8}, {1.4, -1.2, 1.5}, {0.6, 1.9, 0.7}};
  std::printf("Kinematics demo (mass %.1f kg, times are means over repeated calls)\n\n", mass);
  std::printf("%-22s %-9s %-30s %-26s %8s\n", "pose B (m)", "triplet", "L0 (m)", "tension (N)",
              "IK (us)");
  for (const Eigen::Vector3d& b : poses)
  {
    core::IkResult ik;
    const double t_ik = meanMicroseconds(200, [&] { ik = core::solveIk(model, b, mass); });
    if (!ik.ok())
    {
      std::printf("(%5.2f %5.2f %5.2f)    IK error: %s\n", b.x(), b.y(), b.z(), ik.message);
      continue;
    }
    for (int s = 0; s < ik.count; ++s)
    {
      const core::TripletIkSolution& sol = ik.solutions[s];
      std::printf(
          "(%5.2f %5.2f %5.2f)    [%d %d %d]   %6.4f %6.4f %6.4f          "
          "%6.1f %6.1f %6.1f  %8.1f\n",
          b.x(), b.y(), b.z(), sol.taut[0], sol.taut[1], sol.taut[2], sol.cables[0].l0_m,
          sol.cables[1].l0_m, sol.cables[2].l0_m, sol.cables[0].tension_b_n,
          sol.cables[1].tension_b_n, sol.cables[2].tension_b_n, s == 0 ? t_ik : 0.0);
    }
  }
  std::printf("\nFK: L0 of the first triplet, 4th cable 5 cm slack, guess 3 cm off\n");
  std::printf("%-22s %-12s %-8s %-10s %-11s %-6s %-21s %8s\n", "pose B (m)", "|B-B_ik| m", "slack",
              "certified", "radius (m)", "iter", "method", "FK (us)");
  for (const Eigen::Vector3d& b : poses)
  {
    const core::IkResult ik = core::solveIk(model, b, mass);
    if (!ik.ok() || ik.count < 2)
    {
      continue;
    }
    // Lengths of the first triplet; the fourth cable's from the other triplet, plus slack.
    core::CableArray l0{};
    const core::TripletIkSolution& a = ik.solutions[0];
    const core::TripletIkSolution& other = ik.solutions[1];
    for (int k = 0; k < 3; ++k)
    {
      l0[a.taut[k]] = a.cables[k].l0_m;
    }
    int missing = 0;
    while (missing == a.taut[0] || missing == a.taut[1] || missing == a.taut[2])
    {
      ++missing;
    }
    for (int k = 0; k < 3; ++k)
    {
      if (other.taut[k] == missing)
      {
        l0[missing] = other.cables[k].l0_m + 0.05;
      }
    }
    const Eigen::Vector3d guess = b + Eigen::Vector3d(0.02, -0.015, 0.015);
    core::FkResult fk;
    const double t_fk =
        meanMicroseconds(50, [&] { fk = core::solveFkFromPose(model, l0, mass, guess); });
    // Warm start: the previous 10 ms state, B displaced by 0.3 mm.
    core::RobotState previous = fk.state;
    previous.b_m += Eigen::Vector3d(0.0003, 0.0, 0.0);
    core::FkResult warm;
    const double t_warm =
        meanMicroseconds(200, [&] { warm = core::solveFk(model, l0, mass, previous); });
    std::printf("(%5.2f %5.2f %5.2f)    %-12.2e %-8d %-10s %-11.1e %-6d %-21s %8.1f\n", b.x(),
                b.y(), b.z(), (fk.state.b_m - b).norm(), fk.slack_cable,
                fk.certificate.certified ? "yes" : "NO", fk.certificate.radius_m, fk.iterations,
                core::toString(fk.method), t_fk);
    std::printf("  warm start (0.3 mm):  certified %s, radius %.1e m, %d iterations, %s, %.1f us\n",
                warm.certificate.certified ? "yes" : "NO", warm.certificate.radius_m,
                warm.iterations, core::toString(warm.method), t_warm);
  }
  return 0;
}
}  // namespace

int main(int argc, char** argv)
{
  tools::ToolOptions options(
      "cdpr_kinematics", "[--config FILE] [--demo]",
      "The kinematics core on JSON lines: one request per line on stdin, one answer per line:\n"
      "  {\"op\":\"cable\",\"span\":[X,Z],\"L0\":..,\"EA\":..,\"w\":..}\n"
      "  {\"op\":\"ik\",\"pose\":[x,y,z],\"mass\":M}\n"
      "  {\"op\":\"fk\",\"L0\":[4 values],\"mass\":M,\"guess\":[x,y,z]}");
  options.value("config", core::defaultGeometryPath(), "geometry file")
      .flag("demo", "print IK and FK at a few poses with timing and certificate");
  const auto outcome = options.parse(argc, argv, std::cout, std::cerr);
  if (outcome != tools::ToolOptions::Outcome::kRun)
  {
    return tools::ToolOptions::exitStatus(outcome);
  }
  core::KinematicsModel model;
  try
  {
    model = core::KinematicsModel::fromGeometry(core::loadGeometryFile(options.text("config")));
  }
  catch (const std::exception& e)
  {
    std::cerr << "cdpr_kinematics: " << e.what() << std::endl;
    return 1;
  }
  if (options.flagSet("demo"))
  {
    return demo(model);
  }
  std::ios::sync_with_stdio(false);
  tools::kinematicsServer(model).run(std::cin, std::cout);
  return 0;
}
