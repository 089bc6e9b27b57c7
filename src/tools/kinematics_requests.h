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

/// "B y = 2.5 m is above the workspace's y max 2.2 m" (empty when B is inside).
std::string workspaceViolationText(const core::KinematicsModel& model, const Eigen::Vector3d& b);

}  // namespace tools
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_TOOLS_KINEMATICS_REQUESTS_H
