#include "plant_requests.h"

#include "kinematics_requests.h"

#include "cdpr_printer/core/yaml_reader.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace cdpr_printer
{
namespace tools
{
namespace
{
using core::formatNumber;
using nlohmann::json;

sim::CableArray positiveLengths(const json& request, const char* key)
{
  const std::vector<double> values = requestNumbers(request, key, sim::kNumCables);
  sim::CableArray out{};
  for (int i = 0; i < sim::kNumCables; ++i)
  {
    if (!(values[i] > 0.0))
    {
      throw std::invalid_argument(std::string("\"") + key + "\"[" + std::to_string(i) + "] = " +
                                  formatNumber(values[i]) + ": lengths must be > 0");
    }
    out[i] = values[i];
  }
  return out;
}

// Physically impossible equilibria are errors, not answers: the machine cannot be there.
void checkPhysical(const core::Geometry& g, const sim::EquilibriumSolver& solver,
                   const Eigen::Vector3d& pose)
{
  for (int i = 0; i < sim::kNumCables; ++i)
  {
    const sim::CableState& c = solver.cable(i);
    const double tension = std::max(c.tension_at_b_n, c.tension_at_u_n);
    if (tension > g.cable.max_tension_n)
    {
      throw std::invalid_argument("beyond limits: cable " + std::to_string(i) + " tension " +
                                  formatNumber(tension) + " N is above cable.max_tension " +
                                  formatNumber(g.cable.max_tension_n) + " N");
    }
  }
  if (pose.z() < 0.0)
  {
    throw std::invalid_argument("beyond limits: B z = " + formatNumber(pose.z()) +
                                " m is below the floor (z = 0)");
  }
  for (const core::WallPlane* wall : {&g.walls.west, &g.walls.east, &g.walls.north})
  {
    if (wall->signedDistance(pose) < 0.0)
    {
      throw std::invalid_argument("beyond limits: B is " +
                                  formatNumber(-wall->signedDistance(pose)) + " m behind the " +
                                  wall->name + " wall");
    }
  }
}
}  // namespace

json handlePlantRequest(const json& request, sim::EquilibriumSolver* solver)
{
  const core::Geometry& g = solver->geometry();
  const double mass = requestNumber(request, "mass");
  if (!(mass >= g.platform.min_load_mass_kg && mass <= g.platform.max_load_mass_kg))
  {
    throw std::invalid_argument("beyond limits: " +
                                massLimitText(mass, g.platform.min_load_mass_kg,
                                              g.platform.max_load_mass_kg));
  }
  Eigen::Vector3d guess(0.5 * (g.workspace.min_m + g.workspace.max_m));
  guess.z() = g.workspace.nominal_height_m;
  if (request.contains("guess"))
  {
    const std::vector<double> v = requestNumbers(request, "guess", 3);
    guess = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  const bool by_payout = request.contains("payout");
  if (by_payout && request.contains("L0"))
  {
    throw std::invalid_argument("give either \"L0\" (free spans) or \"payout\", not both");
  }
  if (!by_payout && !request.contains("L0"))
  {
    throw std::invalid_argument("missing \"L0\" (free spans) or \"payout\" (A0 to B)");
  }
  const sim::CableArray lengths = positiveLengths(request, by_payout ? "payout" : "L0");
  // Every line is answered from its own guess, independently of the previous lines.
  solver->resetWarmStart();
  const sim::EquilibriumResult r = by_payout ? solver->solvePayouts(lengths, mass, guess)
                                             : solver->solveFreeSpans(lengths, mass, guess);
  if (r.status == sim::EquilibriumStatus::kInvalidInput)
  {
    throw std::invalid_argument(r.message);
  }
  if (!r.ok())
  {
    json out = errorAnswer(std::string(sim::toString(r.status)) + ": " + r.message);
    out["residual_force_N"] = r.residual_force_n;
    return out;
  }
  checkPhysical(g, *solver, r.pose);
  json out;
  out["pose"] = {r.pose.x(), r.pose.y(), r.pose.z()};
  json tensions = json::array(), slack = json::array(), fx = json::array(), fz = json::array(),
       l0 = json::array(), payout = json::array();
  for (int i = 0; i < sim::kNumCables; ++i)
  {
    const sim::CableState& c = solver->cable(i);
    tensions.push_back(c.tension_at_b_n);
    slack.push_back(c.slack);
    fx.push_back(c.force_plane.x());
    fz.push_back(c.force_plane.y());
    l0.push_back(c.free_length_m);
    payout.push_back(c.payout_m);
  }
  out["tensions"] = tensions;
  out["slack"] = slack;
  out["Fx"] = fx;
  out["Fz"] = fz;
  out["L0"] = l0;
  out["payout"] = payout;
  out["status"] = sim::toString(r.status);
  out["residual_force_N"] = r.residual_force_n;
  return out;
}

JsonLinesServer plantServer(sim::EquilibriumSolver* solver)
{
  return JsonLinesServer({"equilibrium"}, [solver](const std::string&, const json& request)
                         { return handlePlantRequest(request, solver); });
}

}  // namespace tools
}  // namespace cdpr_printer
