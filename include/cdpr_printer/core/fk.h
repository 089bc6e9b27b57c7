// Forward kinematics with all four cables (slack one included), certified Newton.
//
// Unknowns x = (Bx, By, Bz, fx0, fz0, ..., fx3, fz3) (11), equations: 2 closure equations per
// cable (pulley included) and 3 of equilibrium of B:
//   sum fx_i (cos b_i, sin b_i) = 0,  sum fz_i = -M g.
// Warm start (the previous 10 ms state) runs plain Newton; when it fails, damped Newton; then
// continuation from the IK of the best triplet at the guessed pose (9 equations with the
// three taut cables, then the fourth cable added). ROS-free, allocation-free.
#ifndef CDPR_PRINTER_CORE_FK_H
#define CDPR_PRINTER_CORE_FK_H

#include "cdpr_printer/core/certificate.h"
#include "cdpr_printer/core/kinematics.h"

#include <Eigen/Core>

namespace cdpr_printer
{
namespace core
{
constexpr int kFkSize = 3 + 2 * kNumCables;
using FkVector = Eigen::Matrix<double, kFkSize, 1>;
using FkMatrix = Eigen::Matrix<double, kFkSize, kFkSize>;

FkVector packFkState(const RobotState& state);
RobotState unpackFkState(const FkVector& x);

/// Residual F(x) (cable rows in m, equilibrium rows in N) and, if `jacobian` is non-null, its
/// analytic Jacobian. False when x is outside the domain (some fx <= 0, B on an axis).
bool fkResidual(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                const FkVector& x, FkVector* residual, FkMatrix* jacobian);

/// Scaling used by the solver and the certificate: unknowns y = x ./ col, residuals row .* F.
struct FkScaling
{
  FkVector col;
  FkVector row;
};
FkScaling fkScaling(double mass_kg, double gravity, const RobotState& state);

enum class FkMethod
{
  kNone,
  kNewton,              // plain Newton from the given state
  kDampedNewton,        // damped Newton from the given state
  kTripletContinuation  // from the IK of a triplet at the guessed pose
};
const char* toString(FkMethod method);

struct FkOptions
{
  /// Compute the Kantorovich certificate; without it status kOk means "Newton converged".
  bool certify = true;
  int max_iterations = 40;
};

struct FkResult
{
  KinematicsStatus status = KinematicsStatus::kInvalidInput;
  const char* message = "";
  RobotState state;
  /// Newton iterations over all stages.
  int iterations = 0;
  FkMethod method = FkMethod::kNone;
  /// Cable with the smallest tension at B.
  int slack_cable = -1;
  bool in_workspace = false;
  KantorovichCertificate certificate;
  /// Only kOk is a usable pose: converged, (if requested) certified, inside the workspace.
  /// kNotCertified / kOutsideWorkspace keep the state and certificate for diagnosis.
  bool ok() const { return status == KinematicsStatus::kOk; }
};

/// FK warm-started from a full state (B and the 4 forces, e.g. the previous 10 ms state).
FkResult solveFk(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                 const RobotState& guess, const FkOptions& options = FkOptions());

/// FK from a guessed pose only: forces from the IK of the triplet whose lengths match best.
FkResult solveFkFromPose(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                         const Eigen::Vector3d& guess_b, const FkOptions& options = FkOptions());

}  // namespace core
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_CORE_FK_H
