// JSON request handling of the `cdpr_plant` command line tool (the simulated plant's
// equilibrium), in a library so that its unit test drives the same code:
//   {"op":"equilibrium","L0":[4],"mass":M,"guess":[x,y,z]}
//     -> {"pose":[x,y,z],"tensions":[4],"slack":[4 bools],"Fx":[4],"Fz":[4],"L0":[4],
//         "payout":[4],"status":"ok","residual_force_N":..}
//   "payout":[4] instead of "L0" solves for winch pay-outs (A0 to B) instead of free spans.
// Errors -> {"error":"..."}: a bad field (named), a mass outside platform.mass_range, an
// equilibrium that did not converge (no forces: they would be those of the last iterate),
// a tension above cable.max_tension, B below the floor or behind a wall.
#ifndef CDPR_PRINTER_TOOLS_PLANT_REQUESTS_H
#define CDPR_PRINTER_TOOLS_PLANT_REQUESTS_H

#include "json_lines.h"

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/equilibrium.h"

#include <nlohmann/json.hpp>

namespace cdpr_printer
{
namespace tools
{
/// Answers one "equilibrium" request; throws std::invalid_argument for a bad request.
nlohmann::json handlePlantRequest(const nlohmann::json& request, sim::EquilibriumSolver* solver);

/// The JSON-lines server of cdpr_plant over `solver` (which must outlive it).
JsonLinesServer plantServer(sim::EquilibriumSolver* solver);

}  // namespace tools
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TOOLS_PLANT_REQUESTS_H
