// Helpers of the state estimator's parts (src/estimation/state_estimator*.cpp): not a
// public interface.
#ifndef CDPR_PRINTER_SRC_ESTIMATION_STATE_ESTIMATOR_DETAIL_H
#define CDPR_PRINTER_SRC_ESTIMATION_STATE_ESTIMATOR_DETAIL_H

#include "cdpr_printer/core/fk.h"
#include "cdpr_printer/core/kinematics.h"
#include "cdpr_printer/core/pulley.h"

#include <cmath>

namespace cdpr_printer
{
namespace estimation
{
namespace detail
{
constexpr double kTwoPi = 2.0 * M_PI;

inline double drumTurns(double motor_angle_rad, double reduction)
{
  return motor_angle_rad * reduction / kTwoPi;
}

/// Inverse of the pay-out of core::cableStateFromForces at the forces of `at` (the wrap and
/// the stretched winch-side run depend on the forces, not on L0).
inline double freeSpanFromPayout(const core::KinematicsModel& model, int cable, double payout_m,
                                 const core::CableState& at)
{
  const double w = model.cable.weight_per_length_n_per_m;
  const double run = model.axis_points[cable].z() - model.winch_heights_m[cable];
  const double mean_tension = at.tension_u_n - 0.5 * w * run;
  return payout_m - core::pulleyWrapLength(at.alpha_rad, model.pulley_radius_m) -
         run / (1.0 + mean_tension / model.cable.axial_stiffness_n);
}

inline int leastLoaded(const core::RobotState& s)
{
  int least = 0;
  double t_least = std::hypot(s.fx_n[0], s.fz_n[0]);
  for (int c = 1; c < core::kNumCables; ++c)
  {
    const double t = std::hypot(s.fx_n[c], s.fz_n[c]);
    if (t < t_least)
    {
      least = c;
      t_least = t;
    }
  }
  return least;
}

}  // namespace detail
}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SRC_ESTIMATION_STATE_ESTIMATOR_DETAIL_H
