#include "kinematics_requests.h"

#include "cdpr_printer/core/catenary.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/core/yaml_reader.h"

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

std::string tensionLimitText(const core::KinematicsModel& model, int cable, double tension_n)
{
  return "cable " + std::to_string(cable) + " needs " + formatNumber(tension_n) +
         " N, above cable.max_tension " + formatNumber(model.max_tension_n) + " N";
}

json statusError(core::KinematicsStatus status, const std::string& detail)
{
  return errorAnswer(std::string(core::toString(status)) + ": " + detail);
}

json cableRequest(const json& request)
{
  const std::vector<double> span = requestNumbers(request, "span", 2);
  core::CableParameters cable;
  cable.axial_stiffness_n = requestNumber(request, "EA");
  cable.weight_per_length_n_per_m = requestNumber(request, "w");
  const core::CatenarySolution sol =
      core::solveCatenaryTwoPoint(span[0], span[1], requestNumber(request, "L0"), cable);
  if (!sol.ok())
  {
    return errorAnswer(sol.message);
  }
  return json{{"Fx", sol.fx_n}, {"Fz", sol.fz_n}, {"iterations", sol.iterations}};
}

json ikRequest(const json& request, const core::KinematicsModel& model)
{
  const std::vector<double> pose = requestNumbers(request, "pose", 3);
  const Eigen::Vector3d b(pose[0], pose[1], pose[2]);
  const double mass = requestNumber(request, "mass");
  const core::IkResult ik = core::solveIk(model, b, mass);
  if (!ik.ok())
  {
    std::string detail = ik.message;
    if (ik.status == core::KinematicsStatus::kOutsideWorkspace)
    {
      detail = workspaceViolationText(model, b);
    }
    else if (ik.status == core::KinematicsStatus::kBeyondLimits)
    {
      detail = model.massInRange(mass)
                   ? "every triplet that holds B needs too much tension: " +
                         tensionLimitText(model, ik.over_limit_cable, ik.over_limit_tension_n)
                   : massLimitText(model, mass);
    }
    return statusError(ik.status, detail);
  }
  json solutions = json::array();
  for (int s = 0; s < ik.count; ++s)
  {
    const core::TripletIkSolution& sol = ik.solutions[s];
    json entry;
    entry["taut"] = sol.taut;
    for (const char* key : {"L0", "Fx", "Fz", "alpha", "gamma_sensor", "payout"})
    {
      entry[key] = json::array();
    }
    for (const core::CableState& c : sol.cables)
    {
      entry["L0"].push_back(c.l0_m);
      entry["Fx"].push_back(c.fx_n);
      entry["Fz"].push_back(c.fz_n);
      entry["alpha"].push_back(c.alpha_rad);
      entry["gamma_sensor"].push_back(c.gamma_sensor_rad);
      entry["payout"].push_back(c.payout_m);
    }
    solutions.push_back(entry);
  }
  return json{{"solutions", solutions}};
}

json fkRequest(const json& request, const core::KinematicsModel& model)
{
  const std::vector<double> l0_values = requestNumbers(request, "L0", 4);
  const std::vector<double> guess = requestNumbers(request, "guess", 3);
  const double mass = requestNumber(request, "mass");
  core::CableArray l0{};
  std::copy(l0_values.begin(), l0_values.end(), l0.begin());
  const core::FkResult fk =
      core::solveFkFromPose(model, l0, mass, Eigen::Vector3d(guess[0], guess[1], guess[2]));
  if (fk.status == core::KinematicsStatus::kBeyondLimits)
  {
    if (!model.massInRange(mass))
    {
      return statusError(fk.status, massLimitText(model, mass));
    }
    int cable = 0;
    double tension = 0.0;
    for (int i = 0; i < core::kNumCables; ++i)
    {
      const double t = std::max(
          std::hypot(fk.state.fx_n[i], fk.state.fz_n[i]),
          std::hypot(fk.state.fx_n[i],
                     fk.state.fz_n[i] - model.cable.weight_per_length_n_per_m * l0[i]));
      if (t > tension)
      {
        tension = t;
        cable = i;
      }
    }
    return statusError(fk.status, tensionLimitText(model, cable, tension));
  }
  if (fk.status == core::KinematicsStatus::kOutsideWorkspace)
  {
    return statusError(fk.status, workspaceViolationText(model, fk.state.b_m));
  }
  if (fk.status != core::KinematicsStatus::kOk &&
      fk.status != core::KinematicsStatus::kNotCertified)
  {
    return statusError(fk.status, fk.message);
  }
  json answer;
  answer["pose"] = {fk.state.b_m.x(), fk.state.b_m.y(), fk.state.b_m.z()};
  answer["Fx"] = fk.state.fx_n;
  answer["Fz"] = fk.state.fz_n;
  answer["certified"] = fk.certificate.certified;
  answer["radius"] = fk.certificate.radius_m;
  answer["iterations"] = fk.iterations;
  answer["method"] = core::toString(fk.method);
  answer["slack_cable"] = fk.slack_cable;
  answer["in_workspace"] = fk.in_workspace;
  if (!fk.certificate.certified)
  {
    // The pose is returned for diagnosis only; "certified": false says it is not trusted.
    answer["status"] = fk.message;
  }
  return answer;
}

json dispatch(const std::string& op, const json& request, const core::KinematicsModel& model)
{
  if (op == "cable")
  {
    return cableRequest(request);
  }
  if (op == "ik")
  {
    return ikRequest(request, model);
  }
  return fkRequest(request, model);
}
}  // namespace

std::string massLimitText(double mass_kg, double min_kg, double max_kg)
{
  return "mass " + formatNumber(mass_kg) + " kg is outside platform.mass_range [" +
         formatNumber(min_kg) + ", " + formatNumber(max_kg) + "] kg";
}

std::string massLimitText(const core::KinematicsModel& model, double mass_kg)
{
  return massLimitText(mass_kg, model.min_mass_kg, model.max_mass_kg);
}

std::string workspaceAxisText(const core::KinematicsModel& model, int axis, double value)
{
  const double lo = model.workspace_min_m[axis];
  const double hi = model.workspace_max_m[axis];
  if (value >= lo && value <= hi)
  {
    return "";
  }
  const char* names[] = {"x", "y", "z"};
  const bool below = !(value >= lo);
  return std::string("B ") + names[axis] + " = " + formatNumber(value) + " m is " +
         (below ? "below" : "above") + " the workspace's " + names[axis] +
         (below ? " min " : " max ") + formatNumber(below ? lo : hi) + " m (workspace." +
         names[axis] + ")";
}

std::string workspaceViolationText(const core::KinematicsModel& model, const Eigen::Vector3d& b)
{
  double limit = 0.0;
  const int axis = model.workspaceViolation(b, &limit);
  return axis < 0 ? std::string() : workspaceAxisText(model, axis, b[axis]);
}

JsonLinesServer kinematicsServer(const core::KinematicsModel& model)
{
  return JsonLinesServer({"cable", "ik", "fk"}, [&model](const std::string& op, const json& request)
                         { return dispatch(op, request, model); });
}

std::string handleKinematicsLine(const std::string& line, const core::KinematicsModel& model)
{
  return kinematicsServer(model).answerLine(line);
}

}  // namespace tools
}  // namespace cdpr_printer
