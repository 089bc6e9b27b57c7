#include "kinematics_requests.h"

#include "cdpr_printer/core/catenary.h"
#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/ik.h"

#include <cmath>
#include <stdexcept>

namespace cdpr_printer
{
namespace tools
{
namespace
{
using nlohmann::json;

/// Thrown for a request that is well-formed JSON but not a valid request.
struct RequestError : std::runtime_error
{
  using std::runtime_error::runtime_error;
};

double number(const json& request, const char* key)
{
  if (!request.contains(key))
  {
    throw RequestError(std::string("missing \"") + key + "\"");
  }
  const json& v = request.at(key);
  if (!v.is_number())
  {
    throw RequestError(std::string("\"") + key + "\" must be a number");
  }
  const double d = v.get<double>();
  if (!std::isfinite(d))
  {
    throw RequestError(std::string("\"") + key + "\" must be finite");
  }
  return d;
}

template <size_t N>
std::array<double, N> numbers(const json& request, const char* key)
{
  if (!request.contains(key))
  {
    throw RequestError(std::string("missing \"") + key + "\"");
  }
  const json& v = request.at(key);
  if (!v.is_array() || v.size() != N)
  {
    throw RequestError(std::string("\"") + key + "\" must be an array of " + std::to_string(N) +
                       " numbers");
  }
  std::array<double, N> out;
  for (size_t i = 0; i < N; ++i)
  {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
    {
      throw RequestError(std::string("\"") + key + "\" must contain finite numbers");
    }
    out[i] = v[i].get<double>();
  }
  return out;
}

json cableRequest(const json& request)
{
  const std::array<double, 2> span = numbers<2>(request, "span");
  core::CableParameters cable;
  cable.axial_stiffness_n = number(request, "EA");
  cable.weight_per_length_n_per_m = number(request, "w");
  const core::CatenarySolution sol =
      core::solveCatenaryTwoPoint(span[0], span[1], number(request, "L0"), cable);
  if (!sol.ok())
  {
    return json{{"error", sol.message}};
  }
  return json{{"Fx", sol.fx_n}, {"Fz", sol.fz_n}, {"iterations", sol.iterations}};
}

json ikRequest(const json& request, const core::KinematicsModel& model)
{
  const std::array<double, 3> pose = numbers<3>(request, "pose");
  const core::IkResult ik =
      core::solveIk(model, Eigen::Vector3d(pose[0], pose[1], pose[2]), number(request, "mass"));
  if (!ik.ok())
  {
    return json{{"error", std::string(core::toString(ik.status)) + ": " + ik.message}};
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
  const std::array<double, 4> l0 = numbers<4>(request, "L0");
  const std::array<double, 3> guess = numbers<3>(request, "guess");
  const double mass = number(request, "mass");
  const core::FkResult fk =
      core::solveFkFromPose(model, l0, mass, Eigen::Vector3d(guess[0], guess[1], guess[2]));
  if (fk.status != core::KinematicsStatus::kOk &&
      fk.status != core::KinematicsStatus::kNotCertified)
  {
    return json{{"error", std::string(core::toString(fk.status)) + ": " + fk.message}};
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
}  // namespace

nlohmann::json handleKinematicsRequest(const nlohmann::json& request,
                                       const core::KinematicsModel& model)
{
  try
  {
    if (!request.is_object())
    {
      return json{{"error", "request must be a JSON object"}};
    }
    if (!request.contains("op") || !request.at("op").is_string())
    {
      return json{{"error", "missing \"op\" (cable, ik or fk)"}};
    }
    const std::string op = request.at("op").get<std::string>();
    if (op == "cable")
    {
      return cableRequest(request);
    }
    if (op == "ik")
    {
      return ikRequest(request, model);
    }
    if (op == "fk")
    {
      return fkRequest(request, model);
    }
    return json{{"error", "unknown op \"" + op + "\" (cable, ik or fk)"}};
  }
  catch (const std::exception& e)
  {
    return json{{"error", e.what()}};
  }
}

std::string handleKinematicsLine(const std::string& line, const core::KinematicsModel& model)
{
  json request;
  try
  {
    request = json::parse(line);
  }
  catch (const std::exception& e)
  {
    return json{{"error", std::string("malformed JSON: ") + e.what()}}.dump(
        -1, ' ', false, json::error_handler_t::replace);
  }
  // Invalid UTF-8 echoed in a message must not make dump() throw.
  return handleKinematicsRequest(request, model)
      .dump(-1, ' ', false, json::error_handler_t::replace);
}

}  // namespace tools
}  // namespace cdpr_printer
