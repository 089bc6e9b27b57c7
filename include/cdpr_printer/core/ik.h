// Inverse kinematics with elastic catenaries and swivel pulleys (ROS-free, allocation-free).
//
// Given B and the load, one triplet of taut cables gives 9 equations (2 closure equations
// per cable, 3 of equilibrium of B) in (fx, fz, L0) x 3. Horizontally the 3 forces are
// fx_i = k c_i with c spanning the null space of [cos b; sin b], so all fx > 0 is possible
// iff B's xy is strictly inside the triangle of the 3 swivel axes: that selects triplets.
#ifndef CDPR_PRINTER_CORE_IK_H
#define CDPR_PRINTER_CORE_IK_H

#include "cdpr_printer/core/kinematics.h"

#include <array>

namespace cdpr_printer
{
namespace core
{
using Triplet = std::array<int, 3>;
/// The 4 triplets of 4 cables, in lexicographic order.
constexpr std::array<Triplet, 4> kTriplets{{{0, 1, 2}, {0, 1, 3}, {0, 2, 3}, {1, 2, 3}}};

struct TripletIkSolution
{
  Triplet taut{{0, 1, 2}};
  /// In triplet order.
  std::array<CableState, 3> cables;
  int iterations = 0;
};

struct IkResult
{
  KinematicsStatus status = KinematicsStatus::kInvalidInput;
  const char* message = "";
  /// Valid solutions in solutions[0 .. count-1], triplets in lexicographic order.
  int count = 0;
  std::array<TripletIkSolution, 4> solutions;
  /// Triplets that hold B but need more than max_tension_n somewhere (solveIk drops them):
  /// the largest such tension and its cable, -1 when none.
  int over_limit_cable = -1;
  double over_limit_tension_n = 0.0;
  bool ok() const { return status == KinematicsStatus::kOk; }
};

/// Largest tension of the cable (at U: the top of the free span carries its weight too).
double maxCableTension(const CableState& cable);

/// True iff the triplet can hold B with all horizontal forces > 0 (B's xy strictly inside
/// the triangle of the three axes). `margin` > 0 demands min c_i / max c_i >= margin.
bool tripletHorizontallyFeasible(const KinematicsModel& model, const Eigen::Vector3d& b,
                                 const Triplet& triplet, double margin = 0.0);

/// IK of one triplet. No workspace check (FK uses it at guesses). Returns kOk and fills
/// `out`, or an error status with `message` set.
KinematicsStatus solveTripletIk(const KinematicsModel& model, const Eigen::Vector3d& b,
                                double mass_kg, const Triplet& triplet, TripletIkSolution* out,
                                const char** message);

/// IK of the robot: every triplet whose tensions are all positive and within the model's
/// max_tension_n (usually two). Errors: non-finite input, mass <= 0, B outside the
/// workspace, no feasible triplet, mass outside the model's range or every triplet over the
/// tension limit (kBeyondLimits).
IkResult solveIk(const KinematicsModel& model, const Eigen::Vector3d& b, double mass_kg);

/// Same without the workspace and limit checks (used for FK guesses and the simulator's plant).
IkResult solveIkAnywhere(const KinematicsModel& model, const Eigen::Vector3d& b, double mass_kg);

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_IK_H
