#include "cdpr_printer/core/fk.h"

#include "cdpr_printer/core/ik.h"
#include "cdpr_printer/core/newton.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace core
{
namespace
{
/// Residual and Jacobian with the N cables `idx` (N = 3: a triplet, N = 4: the robot).
/// Layout: x = (B, fx_0, fz_0, ..., fx_{N-1}, fz_{N-1}); rows: 2 per cable, then 3 of
/// equilibrium.
template <int N>
bool residualN(const KinematicsModel& model, const std::array<int, N>& idx,
               const std::array<double, N>& l0, double load_n,
               const Eigen::Matrix<double, 3 + 2 * N, 1>& x, Eigen::Matrix<double, 3 + 2 * N, 1>& r,
               Eigen::Matrix<double, 3 + 2 * N, 3 + 2 * N>* j)
{
  const Eigen::Vector3d b = x.template head<3>();
  const double rad = model.pulley_radius_m;
  if (j)
  {
    j->setZero();
  }
  double ex = 0.0, ey = 0.0, ez = load_n;
  for (int k = 0; k < N; ++k)
  {
    const double fx = x(3 + 2 * k);
    const double fz = x(4 + 2 * k);
    if (!(fx > 0.0))
    {
      return false;
    }
    const CablePlane plane = cablePlane(model.axis_points[idx[k]], b);
    if (!(plane.rho_m > 1e-9))
    {
      return false;
    }
    Eigen::Matrix<double, 2, 3> jc;
    r.template segment<2>(2 * k) =
        pulleyCableResidual(fx, fz, l0[k], plane, rad, model.cable, j ? &jc : nullptr);
    const double c = plane.cos_beta, s = plane.sin_beta;
    ex += fx * c;
    ey += fx * s;
    ez += fz;
    if (j)
    {
      const int row = 2 * k, col = 3 + 2 * k;
      (*j).template block<2, 2>(row, col) = jc.template leftCols<2>();
      // d rho / dB = (cos b, sin b, 0); d height / dB = (0, 0, 1).
      (*j)(row, 0) = -c;
      (*j)(row, 1) = -s;
      (*j)(row + 1, 2) = -1.0;
      // Equilibrium: d cos b / d(dx, dy) = (s^2, -c s) / rho, d sin b = (-c s, c^2) / rho.
      const int e = 2 * N;
      const double inv_rho = 1.0 / plane.rho_m;
      (*j)(e, 0) += fx * s * s * inv_rho;
      (*j)(e, 1) -= fx * c * s * inv_rho;
      (*j)(e + 1, 0) -= fx * c * s * inv_rho;
      (*j)(e + 1, 1) += fx * c * c * inv_rho;
      (*j)(e, col) = c;
      (*j)(e + 1, col) = s;
      (*j)(e + 2, col + 1) = 1.0;
    }
  }
  r(2 * N) = ex;
  r(2 * N + 1) = ey;
  r(2 * N + 2) = ez;
  return true;
}

constexpr std::array<int, 4> kAllCables{{0, 1, 2, 3}};

template <int N>
Eigen::Matrix<double, 3 + 2 * N, 1> scalingColumns(const Eigen::Matrix<double, 3 + 2 * N, 1>& x,
                                                   double f_ref)
{
  Eigen::Matrix<double, 3 + 2 * N, 1> col;
  col.template head<3>().setOnes();
  for (int k = 0; k < N; ++k)
  {
    // Each cable's forces in units of its own tension: the slack cable (0.2 N) and the taut
    // ones (400 N) then have comparable curvatures, which keeps the certificate's K small.
    // fx in units of itself: the certificate's box then keeps fx > 0 whenever eta < 1/2.
    const double floor = 1e-12 * f_ref;
    col(3 + 2 * k) = std::max(x(3 + 2 * k), floor);
    col(4 + 2 * k) = std::max(std::hypot(x(3 + 2 * k), x(4 + 2 * k)), floor);
  }
  return col;
}

template <int N>
Eigen::Matrix<double, 3 + 2 * N, 1> scalingRows(double f_ref)
{
  Eigen::Matrix<double, 3 + 2 * N, 1> row;
  row.setOnes();
  row.template tail<3>().setConstant(1.0 / f_ref);
  return row;
}

template <int N>
Eigen::Matrix<bool, 3 + 2 * N, 1> positiveMask()
{
  Eigen::Matrix<bool, 3 + 2 * N, 1> m;
  m.setConstant(false);
  for (int k = 0; k < N; ++k)
  {
    m(3 + 2 * k) = true;
  }
  return m;
}

bool validInputs(const KinematicsModel& model, const CableArray& l0, double mass,
                 FkResult* result)
{
  const char** message = &result->message;
  for (double l : l0)
  {
    if (!std::isfinite(l))
    {
      *message = "non-finite L0";
      return false;
    }
    if (!(l > 0.0))
    {
      *message = "L0 must be > 0";
      return false;
    }
  }
  if (!std::isfinite(mass) || !(mass > 0.0))
  {
    *message = "mass must be finite and > 0";
    return false;
  }
  if (!model.massInRange(mass))
  {
    result->status = KinematicsStatus::kBeyondLimits;
    *message = "mass outside the platform's mass range";
    return false;
  }
  return true;
}

void finish(const KinematicsModel& model, const CableArray& l0, double mass,
            const FkOptions& options, const FkVector& x, FkResult* result)
{
  result->state = unpackFkState(x);
  result->in_workspace = model.inWorkspace(result->state.b_m);
  double t_min = HUGE_VAL;
  for (int i = 0; i < kNumCables; ++i)
  {
    const double t = std::hypot(result->state.fx_n[i], result->state.fz_n[i]);
    if (t < t_min)
    {
      t_min = t;
      result->slack_cable = i;
    }
  }
  double max_tension = 0.0;
  for (int i = 0; i < kNumCables; ++i)
  {
    max_tension = std::max(max_tension, std::hypot(result->state.fx_n[i], result->state.fz_n[i]));
    max_tension = std::max(max_tension,
                           std::hypot(result->state.fx_n[i],
                                      result->state.fz_n[i] -
                                          model.cable.weight_per_length_n_per_m * l0[i]));
  }
  const bool over_limit = max_tension > model.max_tension_n;
  if (!options.certify)
  {
    result->status =
        result->in_workspace ? KinematicsStatus::kOk : KinematicsStatus::kOutsideWorkspace;
    result->message = "converged (not certified: certificate not requested)";
    if (over_limit)
    {
      result->status = KinematicsStatus::kBeyondLimits;
      result->message = "a cable tension is above the cable's working limit";
    }
    return;
  }
  result->certificate = certifyFk(model, l0, mass, result->state);
  if (over_limit)
  {
    result->status = KinematicsStatus::kBeyondLimits;
    result->message = "a cable tension is above the cable's working limit";
  }
  else if (result->certificate.certified && !result->in_workspace)
  {
    result->status = KinematicsStatus::kOutsideWorkspace;
    result->message = "certified, but B is outside the workspace";
  }
  else if (result->certificate.certified)
  {
    result->status = KinematicsStatus::kOk;
    result->message = "certified";
  }
  else
  {
    result->status = KinematicsStatus::kNotCertified;
    result->message = result->certificate.message;
  }
}
}  // namespace

FkVector packFkState(const RobotState& state)
{
  FkVector x;
  x.head<3>() = state.b_m;
  for (int i = 0; i < kNumCables; ++i)
  {
    x(3 + 2 * i) = state.fx_n[i];
    x(4 + 2 * i) = state.fz_n[i];
  }
  return x;
}

RobotState unpackFkState(const FkVector& x)
{
  RobotState s;
  s.b_m = x.head<3>();
  for (int i = 0; i < kNumCables; ++i)
  {
    s.fx_n[i] = x(3 + 2 * i);
    s.fz_n[i] = x(4 + 2 * i);
  }
  return s;
}

bool fkResidual(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                const FkVector& x, FkVector* residual, FkMatrix* jacobian)
{
  FkVector r;
  const bool ok =
      residualN<4>(model, kAllCables, l0_m, mass_kg * model.gravity_m_per_s2, x, r, jacobian);
  if (residual)
  {
    *residual = r;
  }
  return ok;
}

FkScaling fkScaling(double mass_kg, double gravity, const RobotState& state)
{
  const double f_ref = 0.5 * mass_kg * gravity;
  FkScaling s;
  s.col = scalingColumns<4>(packFkState(state), f_ref);
  s.row = scalingRows<4>(f_ref);
  return s;
}

const char* toString(FkMethod method)
{
  switch (method)
  {
    case FkMethod::kNone:
      return "none";
    case FkMethod::kNewton:
      return "newton";
    case FkMethod::kDampedNewton:
      return "damped_newton";
    case FkMethod::kTripletContinuation:
      return "triplet_continuation";
  }
  return "unknown";
}

namespace
{
/// The triplets of `ik`, best first: those whose IK lengths are closest to the given ones.
std::array<int, 4> tripletOrder(const IkResult& ik, const CableArray& l0_m)
{
  std::array<double, 4> score{};
  std::array<int, 4> order{{0, 1, 2, 3}};
  for (int s = 0; s < ik.count; ++s)
  {
    for (int k = 0; k < 3; ++k)
    {
      const double d = l0_m[ik.solutions[s].taut[k]] - ik.solutions[s].cables[k].l0_m;
      score[s] += d * d;
    }
  }
  for (int a = 1; a < ik.count; ++a)  // insertion sort of at most 4 entries
  {
    for (int b = a; b > 0 && score[order[b]] < score[order[b - 1]]; --b)
    {
      std::swap(order[b], order[b - 1]);
    }
  }
  return order;
}

/// The continuation from one triplet's IK at the guessed pose into *x (all four cables);
/// Newton iterations are added to *iterations. False when a stage does not converge.
bool continueFromTriplet(const KinematicsModel& model, const CableArray& l0_m, double load_n,
                         const Eigen::Vector3d& guess_b, const TripletIkSolution& sol,
                         const NewtonOptions& newton, FkVector* x, int* iterations)
{
  const double f_ref = 0.5 * load_n;
  // Stage 1: the triplet alone (9 equations), from its IK forces at the guessed pose.
  std::array<double, 3> l0_t;
  Eigen::Matrix<double, 9, 1> x9;
  x9.head<3>() = guess_b;
  for (int k = 0; k < 3; ++k)
  {
    l0_t[k] = l0_m[sol.taut[k]];
    x9(3 + 2 * k) = sol.cables[k].fx_n;
    x9(4 + 2 * k) = sol.cables[k].fz_n;
  }
  auto eval9 = [&](const Eigen::Matrix<double, 9, 1>& x, Eigen::Matrix<double, 9, 1>& r,
                   Eigen::Matrix<double, 9, 9>& j)
  { return residualN<3>(model, sol.taut, l0_t, load_n, x, r, &j); };
  const NewtonReport rep9 = dampedNewton<9>(eval9, x9, scalingColumns<3>(x9, f_ref),
                                            scalingRows<3>(f_ref), positiveMask<3>(), newton);
  *iterations += rep9.iterations;
  if (!rep9.converged)
  {
    return false;
  }
  // Stage 2: the fourth cable at that pose, then all four together.
  int missing = 0;
  while (missing == sol.taut[0] || missing == sol.taut[1] || missing == sol.taut[2])
  {
    ++missing;
  }
  const CablePlane plane = cablePlane(model.axis_points[missing], x9.head<3>());
  const CatenarySolution fourth =
      solvePulleyCable(plane, l0_m[missing], model.pulley_radius_m, model.cable);
  if (!fourth.ok())
  {
    return false;
  }
  x->head<3>() = x9.head<3>();
  for (int k = 0; k < 3; ++k)
  {
    (*x)(3 + 2 * sol.taut[k]) = x9(3 + 2 * k);
    (*x)(4 + 2 * sol.taut[k]) = x9(4 + 2 * k);
  }
  (*x)(3 + 2 * missing) = fourth.fx_n;
  (*x)(4 + 2 * missing) = fourth.fz_n;
  auto eval = [&](const FkVector& xx, FkVector& r, FkMatrix& j)
  { return residualN<4>(model, kAllCables, l0_m, load_n, xx, r, &j); };
  const NewtonReport rep = dampedNewton<kFkSize>(
      eval, *x, scalingColumns<4>(*x, f_ref), scalingRows<4>(f_ref), positiveMask<4>(), newton);
  *iterations += rep.iterations;
  return rep.converged;
}
}  // namespace

FkResult solveFkFromPose(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                         const Eigen::Vector3d& guess_b, const FkOptions& options)
{
  FkResult result;
  result.state.b_m = guess_b;
  if (!validInputs(model, l0_m, mass_kg, &result))
  {
    return result;
  }
  if (!guess_b.allFinite())
  {
    result.message = "non-finite guess";
    return result;
  }
  const double load_n = mass_kg * model.gravity_m_per_s2;
  const IkResult ik = solveIkAnywhere(model, guess_b, mass_kg);
  if (ik.count == 0)
  {
    result.status = KinematicsStatus::kNoConvergence;
    result.message = "no triplet IK at the guessed pose to start from";
    return result;
  }
  const std::array<int, 4> order = tripletOrder(ik, l0_m);
  NewtonOptions newton;
  newton.max_iterations = options.max_iterations;
  FkResult rejected;
  bool have_rejected = false;
  for (int o = 0; o < ik.count; ++o)
  {
    FkVector x;
    if (!continueFromTriplet(model, l0_m, load_n, guess_b, ik.solutions[order[o]], newton, &x,
                             &result.iterations))
    {
      continue;
    }
    FkResult candidate = result;
    candidate.method = FkMethod::kTripletContinuation;
    finish(model, l0_m, mass_kg, options, x, &candidate);
    if (candidate.ok() || candidate.certificate.certified)
    {
      return candidate;
    }
    // Converged to a point that is not a certified root (two nearly unloaded cables can
    // leave Newton on a fold): another triplet's start may reach the root.
    if (!have_rejected)
    {
      rejected = candidate;
      have_rejected = true;
    }
    result.iterations = candidate.iterations;
  }
  if (have_rejected)
  {
    return rejected;
  }
  result.status = KinematicsStatus::kNoConvergence;
  result.message = "FK did not converge from any triplet";
  return result;
}

FkResult solveFk(const KinematicsModel& model, const CableArray& l0_m, double mass_kg,
                 const RobotState& guess, const FkOptions& options)
{
  FkResult result;
  result.state = guess;
  if (!validInputs(model, l0_m, mass_kg, &result))
  {
    return result;
  }
  FkVector x = packFkState(guess);
  if (!x.allFinite())
  {
    result.message = "non-finite guess";
    return result;
  }
  const double load_n = mass_kg * model.gravity_m_per_s2;
  const double f_ref = 0.5 * load_n;
  auto eval = [&](const FkVector& xx, FkVector& r, FkMatrix& j)
  { return residualN<4>(model, kAllCables, l0_m, load_n, xx, r, &j); };
  bool guess_forces_valid = true;
  for (int i = 0; i < kNumCables; ++i)
  {
    guess_forces_valid = guess_forces_valid && guess.fx_n[i] > 0.0;
  }
  if (guess_forces_valid)
  {
    NewtonOptions newton;
    newton.max_iterations = options.max_iterations;
    newton.allow_damping = false;
    const FkVector col = scalingColumns<4>(x, f_ref);
    const FkVector row = scalingRows<4>(f_ref);
    NewtonReport rep = dampedNewton<kFkSize>(eval, x, col, row, positiveMask<4>(), newton);
    result.iterations = rep.iterations;
    FkMethod method = FkMethod::kNewton;
    if (!rep.converged)
    {
      x = packFkState(guess);
      newton.allow_damping = true;
      rep = dampedNewton<kFkSize>(eval, x, col, row, positiveMask<4>(), newton);
      result.iterations += rep.iterations;
      method = FkMethod::kDampedNewton;
    }
    if (rep.converged)
    {
      result.method = method;
      finish(model, l0_m, mass_kg, options, x, &result);
      if (result.ok())
      {
        return result;
      }
    }
  }
  // Continuation from the ideal/IK solution at the guessed pose.
  const int iterations = result.iterations;
  result = solveFkFromPose(model, l0_m, mass_kg, guess.b_m, options);
  result.iterations += iterations;
  return result;
}

}  // namespace core
}  // namespace cdpr_printer
