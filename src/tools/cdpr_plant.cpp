// cdpr_plant: the simulated plant's equilibrium on JSON lines (stdin -> stdout), for tests,
// scripts and cross-checks against cdpr_kinematics.
//   {"op":"equilibrium","L0":[4],"mass":M,"guess":[x,y,z]}
//     -> {"pose":[x,y,z],"tensions":[4],"slack":[4 bools],"Fx":[4],"Fz":[4],"status":"ok"}
//   "payout":[4] instead of "L0" solves for winch pay-outs (A0 to B) instead of free spans.
// A malformed line gives {"error":"..."} and the next line is read.
#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/equilibrium.h"
#include "cdpr_printer/sim/plant_config.h"

#include <boost/program_options.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <iostream>
#include <string>

namespace po = boost::program_options;
using cdpr_printer::sim::CableArray;

namespace
{
CableArray lengths(const nlohmann::json& j, const char* key)
{
  const auto& a = j.at(key);
  if (!a.is_array() || a.size() != 4)
  {
    throw std::invalid_argument(std::string("\"") + key + "\" must be an array of 4 numbers");
  }
  CableArray out{};
  for (int i = 0; i < 4; ++i)
  {
    out[i] = a.at(i).get<double>();
    if (!std::isfinite(out[i]) || out[i] <= 0.0)
    {
      throw std::invalid_argument(std::string("\"") + key + "\" values must be finite and > 0");
    }
  }
  return out;
}

nlohmann::json answer(cdpr_printer::sim::EquilibriumSolver* solver, const nlohmann::json& rq,
                      const cdpr_printer::core::Geometry& geometry)
{
  if (!rq.is_object())
  {
    throw std::invalid_argument("request must be a JSON object");
  }
  const std::string op = rq.value("op", "");
  if (op != "equilibrium")
  {
    throw std::invalid_argument("unknown op \"" + op + "\" (supported: equilibrium)");
  }
  const double mass = rq.at("mass").get<double>();
  if (!std::isfinite(mass) || mass < 0.0)
  {
    throw std::invalid_argument("\"mass\" must be finite and >= 0");
  }
  Eigen::Vector3d guess(0.5 * (geometry.workspace.min_m + geometry.workspace.max_m));
  guess.z() = geometry.workspace.nominal_height_m;
  if (rq.contains("guess"))
  {
    const auto& g = rq.at("guess");
    if (!g.is_array() || g.size() != 3)
    {
      throw std::invalid_argument("\"guess\" must be an array of 3 numbers");
    }
    guess = Eigen::Vector3d(g.at(0).get<double>(), g.at(1).get<double>(), g.at(2).get<double>());
  }
  // Every line is answered from its own guess, independently of the previous lines.
  solver->resetWarmStart();
  cdpr_printer::sim::EquilibriumResult r;
  if (rq.contains("payout"))
  {
    r = solver->solvePayouts(lengths(rq, "payout"), mass, guess);
  }
  else
  {
    r = solver->solveFreeSpans(lengths(rq, "L0"), mass, guess);
  }
  if (r.status == cdpr_printer::sim::EquilibriumStatus::kInvalidInput)
  {
    throw std::invalid_argument(r.message);
  }
  nlohmann::json out;
  out["pose"] = {r.pose.x(), r.pose.y(), r.pose.z()};
  nlohmann::json tensions = nlohmann::json::array(), slack = nlohmann::json::array(),
                 fx = nlohmann::json::array(), fz = nlohmann::json::array(),
                 l0 = nlohmann::json::array(), payout = nlohmann::json::array();
  for (int i = 0; i < 4; ++i)
  {
    const auto& c = solver->cable(i);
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
  out["status"] = cdpr_printer::sim::toString(r.status);
  if (!r.ok())
  {
    out["message"] = r.message;
  }
  out["residual_force_N"] = r.residual_force_n;
  return out;
}
}  // namespace

int main(int argc, char** argv)
{
  po::options_description options("cdpr_plant: simulated plant equilibrium, JSON lines on stdin");
  options.add_options()("help,h", "this help")(
      "config", po::value<std::string>()->default_value(cdpr_printer::core::defaultGeometryPath()),
      "geometry file")(
      "plant", po::value<std::string>()->default_value(cdpr_printer::sim::defaultPlantConfigPath()),
      "plant parameters (chain segments, solver tolerances)")("segments", po::value<int>(),
                                                              "override plant.chain.segments");
  po::variables_map vm;
  try
  {
    po::store(po::parse_command_line(argc, argv, options), vm);
    po::notify(vm);
  }
  catch (const std::exception& e)
  {
    std::cerr << "cdpr_plant: " << e.what() << "\n" << options << std::endl;
    return 2;
  }
  if (vm.count("help") != 0u)
  {
    std::cout << options << std::endl;
    return 0;
  }
  cdpr_printer::core::Geometry geometry;
  cdpr_printer::sim::PlantConfig plant;
  try
  {
    geometry = cdpr_printer::core::loadGeometryFile(vm["config"].as<std::string>());
    plant = cdpr_printer::sim::loadPlantConfigFile(vm["plant"].as<std::string>(), geometry);
  }
  catch (const std::exception& e)
  {
    std::cerr << "cdpr_plant: " << e.what() << std::endl;
    return 1;
  }
  if (vm.count("segments") != 0u)
  {
    const int n = vm["segments"].as<int>();
    if (n < 2 || n > cdpr_printer::sim::kMaxChainSegments)
    {
      std::cerr << "cdpr_plant: --segments must be in [2, " << cdpr_printer::sim::kMaxChainSegments
                << "]" << std::endl;
      return 2;
    }
    plant.chain.segments = n;
  }
  cdpr_printer::sim::EquilibriumSolver solver(geometry, plant.chain);
  std::string line;
  while (std::getline(std::cin, line))
  {
    if (line.find_first_not_of(" \t\r") == std::string::npos)
    {
      continue;
    }
    nlohmann::json out;
    try
    {
      out = answer(&solver, nlohmann::json::parse(line), geometry);
    }
    catch (const std::exception& e)
    {
      out = nlohmann::json{{"error", e.what()}};
    }
    std::cout << out.dump() << std::endl;
  }
  return 0;
}
