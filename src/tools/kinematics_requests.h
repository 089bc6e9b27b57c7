// JSON request handling of the `cdpr_kinematics` command line tool, in a library so that
// its unit test drives the same code. Formats (those of the reference vectors):
//   {"op":"cable","span":[X,Z],"L0":..,"EA":..,"w":..}  -> {"Fx":..,"Fz":..,"iterations":..}
//   {"op":"ik","pose":[x,y,z],"mass":M}                  -> {"solutions":[{"taut":[i,j,k],
//        "L0":[..],"Fx":[..],"Fz":[..],"alpha":[..],"gamma_sensor":[..],"payout":[..]}]}
//   {"op":"fk","L0":[4],"mass":M,"guess":[x,y,z]}         -> {"pose":[..],"Fx":[4],"Fz":[4],
//        "certified":bool,"radius":m,"iterations":n,"method":..,"slack_cable":i}
// Any error -> {"error":"..."}; a mass outside platform.mass_range, a tension above
// cable.max_tension or B outside the workspace name the limit and the value.
#ifndef CDPR_PRINTER_TOOLS_KINEMATICS_REQUESTS_H
#define CDPR_PRINTER_TOOLS_KINEMATICS_REQUESTS_H

#include "json_lines.h"

#include "cdpr_printer/core/kinematics.h"

#include <nlohmann/json.hpp>

#include <string>

namespace cdpr_printer
{
namespace tools
{
/// The JSON-lines server of cdpr_kinematics over `model` (which must outlive it).
JsonLinesServer kinematicsServer(const core::KinematicsModel& model);

/// Parses one input line and answers it as one line of JSON (no newline). Never throws.
std::string handleKinematicsLine(const std::string& line, const core::KinematicsModel& model);

/// The machine's limits in the words of every tool's errors (cdpr_kinematics, cdpr_plant,
/// cdpr_estimate), from the geometry file's values.
/// "B y = 2.5 m is above the workspace's y max 2.2 m (workspace.y)" (empty when B is inside).
std::string workspaceViolationText(const core::KinematicsModel& model, const Eigen::Vector3d& b);
/// The same for one axis (0 x, 1 y, 2 z) of B, e.g. a height alone.
std::string workspaceAxisText(const core::KinematicsModel& model, int axis, double value);
/// "mass 1e+09 kg is outside platform.mass_range [10, 60] kg".
std::string massLimitText(const core::KinematicsModel& model, double mass_kg);
std::string massLimitText(double mass_kg, double min_kg, double max_kg);

}  // namespace tools
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TOOLS_KINEMATICS_REQUESTS_H
