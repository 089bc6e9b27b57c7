#include "cdpr_printer/core/ik.h"

#include "cdpr_printer/core/newton.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace core
{
namespace
{
using Vec9 = Eigen::Matrix<double, 9, 1>;
using Mat9 = Eigen::Matrix<double, 9, 9>;

/// Null vector of [cos b_i; sin b_i] (3 columns): c_i = sin(b_k - b_j) (cyclic).
Eigen::Vector3d horizontalNullVector(const std::array<CablePlane, 3>& planes)
{
  auto cross = [&](int j, int k)
  { return planes[j].cos_beta * planes[k].sin_beta - planes[k].cos_beta * planes[j].sin_beta; };
  return Eigen::Vector3d(cross(1, 2), cross(2, 0), cross(0, 1));
}

bool finiteVector(const Eigen::Vector3d& v)
{
  return v.allFinite();
}
}  // namespace

bool tripletHorizontallyFeasible(const KinematicsModel& model, const Eigen::Vector3d& b,
                                 const Triplet& triplet, double margin)
{
  std::array<CablePlane, 3> planes;
  for (int k = 0; k < 3; ++k)
  {
    planes[k] = cablePlane(model.axis_points[triplet[k]], b);
    if (!(planes[k].rho_m > 0.0))
    {
      return false;
    }
  }
  Eigen::Vector3d c = horizontalNullVector(planes);
  if (c.sum() < 0.0)
  {
    c = -c;
  }
  return c.minCoeff() > 0.0 && c.minCoeff() >= margin * c.maxCoeff();
}

KinematicsStatus solveTripletIk(const KinematicsModel& model, const Eigen::Vector3d& b,
                                double mass_kg, const Triplet& triplet, TripletIkSolution* out,
                                const char** message)
{
  const double w = model.cable.weight_per_length_n_per_m;
  const double ea = model.cable.axial_stiffness_n;
  const double r = model.pulley_radius_m;
  const double load_n = mass_kg * model.gravity_m_per_s2;
  if (!finiteVector(b) || !std::isfinite(mass_kg))
  {
    *message = "non-finite pose or mass";
    return KinematicsStatus::kInvalidInput;
  }
  if (!(mass_kg > 0.0))
  {
    *message = "mass must be > 0";
    return KinematicsStatus::kInvalidInput;
  }
  if (!tripletHorizontallyFeasible(model, b, triplet))
  {
    *message = "B is not inside the triangle of the triplet's axes";
    return KinematicsStatus::kInfeasible;
  }
  std::array<CablePlane, 3> planes;
  std::array<IdealPulleyCable, 3> ideal;
  Eigen::Matrix3d u;  // columns: unit vectors from B towards U (force of the cable on B / T)
  for (int k = 0; k < 3; ++k)
  {
    planes[k] = cablePlane(model.axis_points[triplet[k]], b);
    ideal[k] = idealPulleyCable(planes[k], r);
    if (!ideal[k].ok || planes[k].height_m >= 0.0)
    {
      *message = "B must be below the pulleys and outside the wheels";
      return KinematicsStatus::kInvalidInput;
    }
    u.col(k) << -ideal[k].direction.x() * planes[k].cos_beta,
        -ideal[k].direction.x() * planes[k].sin_beta, -ideal[k].direction.y();
  }
  // Ideal straight cables: sum T_k u_k = (0, 0, M g).
  const Eigen::Vector3d tension = u.partialPivLu().solve(Eigen::Vector3d(0.0, 0.0, load_n));
  Vec9 x;
  for (int k = 0; k < 3; ++k)
  {
    const double t = std::max(tension(k), 1e-3 * load_n);
    x(3 * k) = t * ideal[k].direction.x();
    x(3 * k + 1) = t * ideal[k].direction.y() + 0.5 * w * ideal[k].length_m;
    x(3 * k + 2) = ideal[k].length_m / (1.0 + t / ea);
  }
  auto eval = [&](const Vec9& z, Vec9& res, Mat9& jac)
  {
    jac.setZero();
    for (int k = 0; k < 3; ++k)
    {
      if (!(z(3 * k) > 0.0) || !(z(3 * k + 2) > 0.0))
      {
        return false;
      }
      Eigen::Matrix<double, 2, 3> jk;
      res.segment<2>(2 * k) =
          pulleyCableResidual(z(3 * k), z(3 * k + 1), z(3 * k + 2), planes[k], r, model.cable, &jk);
      jac.block<2, 3>(2 * k, 3 * k) = jk;
      jac(6, 3 * k) = planes[k].cos_beta;
      jac(7, 3 * k) = planes[k].sin_beta;
      jac(8, 3 * k + 1) = 1.0;
    }
    res(6) = z(0) * planes[0].cos_beta + z(3) * planes[1].cos_beta + z(6) * planes[2].cos_beta;
    res(7) = z(0) * planes[0].sin_beta + z(3) * planes[1].sin_beta + z(6) * planes[2].sin_beta;
    res(8) = z(1) + z(4) + z(7) + load_n;
    return true;
  };
  // Scales: forces in units of M g / 2, lengths in metres; equilibrium rows likewise.
  const double f_ref = 0.5 * load_n;
  Vec9 col_scale, row_scale;
  Eigen::Matrix<bool, 9, 1> positive;
  for (int k = 0; k < 3; ++k)
  {
    col_scale.segment<3>(3 * k) << f_ref, f_ref, 1.0;
    positive.segment<3>(3 * k) << true, false, true;
  }
  row_scale << 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0 / f_ref, 1.0 / f_ref, 1.0 / f_ref;
  NewtonOptions options;
  options.step_tolerance = 1e-12;
  const NewtonReport report = dampedNewton<9>(eval, x, col_scale, row_scale, positive, options);
  if (!report.converged)
  {
    *message = "triplet IK did not converge";
    return KinematicsStatus::kNoConvergence;
  }
  out->taut = triplet;
  out->iterations = report.iterations;
  for (int k = 0; k < 3; ++k)
  {
    out->cables[k] = cableStateFromForces(model, triplet[k], x(3 * k), x(3 * k + 1), x(3 * k + 2));
  }
  *message = "ok";
  return KinematicsStatus::kOk;
}

IkResult solveIkAnywhere(const KinematicsModel& model, const Eigen::Vector3d& b, double mass_kg)
{
  // B within this ratio of a triplet's edge (one cable's horizontal share vs the largest):
  // that cable carries almost nothing and hangs in an ever longer loop, its IK degenerates.
  // Such a triplet is given when it converges; its failure is not an error of the others.
  constexpr double kEdgeMargin = 1e-3;
  IkResult result;
  if (!finiteVector(b) || !std::isfinite(mass_kg))
  {
    result.message = "non-finite pose or mass";
    return result;
  }
  if (!(mass_kg > 0.0))
  {
    result.message = "mass must be > 0";
    return result;
  }
  const char* last_error = "no triplet holds B with all tensions positive";
  KinematicsStatus last_status = KinematicsStatus::kInfeasible;
  for (const Triplet& t : kTriplets)
  {
    if (!tripletHorizontallyFeasible(model, b, t))
    {
      continue;
    }
    const char* msg = "";
    const KinematicsStatus s =
        solveTripletIk(model, b, mass_kg, t, &result.solutions[result.count], &msg);
    if (s == KinematicsStatus::kOk)
    {
      ++result.count;
    }
    else if (tripletHorizontallyFeasible(model, b, t, kEdgeMargin))
    {
      last_error = msg;
      last_status = s;
    }
  }
  if (result.count == 0 || last_status != KinematicsStatus::kInfeasible)
  {
    // Also when some feasible triplet failed: a partial answer is not presented as complete.
    result.status = last_status;
    result.message = last_error;
    return result;
  }
  result.status = KinematicsStatus::kOk;
  result.message = "ok";
  return result;
}

double maxCableTension(const CableState& cable)
{
  return std::max(cable.tension_b_n, cable.tension_u_n);
}

IkResult solveIk(const KinematicsModel& model, const Eigen::Vector3d& b, double mass_kg)
{
  if (finiteVector(b) && !model.inWorkspace(b))
  {
    IkResult result;
    result.status = KinematicsStatus::kOutsideWorkspace;
    result.message = "B is outside the workspace";
    return result;
  }
  if (std::isfinite(mass_kg) && mass_kg > 0.0 && !model.massInRange(mass_kg))
  {
    IkResult result;
    result.status = KinematicsStatus::kBeyondLimits;
    result.message = "mass outside the platform's mass range";
    return result;
  }
  IkResult result = solveIkAnywhere(model, b, mass_kg);
  if (!result.ok())
  {
    return result;
  }
  int kept = 0;
  for (int s = 0; s < result.count; ++s)
  {
    bool within = true;
    for (int k = 0; k < 3; ++k)
    {
      const double t = maxCableTension(result.solutions[s].cables[k]);
      if (t > model.max_tension_n)
      {
        within = false;
        if (t > result.over_limit_tension_n)
        {
          result.over_limit_tension_n = t;
          result.over_limit_cable = result.solutions[s].taut[k];
        }
      }
    }
    if (within)
    {
      result.solutions[kept++] = result.solutions[s];
    }
  }
  result.count = kept;
  if (kept == 0)
  {
    result.status = KinematicsStatus::kBeyondLimits;
    result.message = "every triplet that holds B needs a tension above the cable's working limit";
  }
  return result;
}

}  // namespace core
}  // namespace cdpr_printer
