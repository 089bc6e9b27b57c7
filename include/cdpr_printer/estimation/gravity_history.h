// The gravity direction from the IMU, averaged over a scan, that the lidar estimators read at each
// ray's time. Fixed capacity: no allocation after construction.
#ifndef CDPR_PRINTER_ESTIMATION_GRAVITY_HISTORY_H
#define CDPR_PRINTER_ESTIMATION_GRAVITY_HISTORY_H

#include "cdpr_printer/core/ring_buffer.h"

#include <Eigen/Core>

#include <cstddef>

namespace cdpr_printer
{
namespace estimation
{
/// Gravity direction samples (drum frame, unit, pointing down) with their times.
class GravityHistory
{
public:
  explicit GravityHistory(std::size_t capacity = 512);
  /// Samples must come in time order; an older one, or a non-finite / zero one, is ignored
  /// (returns false).
  bool add(double t_s, const Eigen::Vector3d& gravity_drum);
  /// Mean direction of the samples in [t0, t1]; the latest sample before t1 when none falls
  /// inside. False when there is no sample at or before t1.
  bool mean(double t0_s, double t1_s, Eigen::Vector3d* gravity_drum) const;
  std::size_t size() const { return samples_.size(); }

  /// Levels the IMU at rest: the drum hangs plumb from B (its centre of mass on its axis), so
  /// the mean direction of the samples of the first duration_s is the drum axis, whatever the
  /// accelerometer's bias and mounting error; every later sample is turned by the rotation
  /// that maps that mean onto -z. Samples before that are kept as measured. 0: never.
  /// time_constant_s > 0: afterwards the drum axis follows the running mean of the samples
  /// over that time (the accelerometer's bias walks: ~1 mrad in 2 h), the drum plumb on
  /// average; 0: levelled once.
  void levelAtStart(double duration_s, double time_constant_s = 0.0);
  bool levelled() const { return levelled_; }
  /// The levelling rotation (identity until levelled) and the tilt it removed (rad).
  const Eigen::Matrix3d& levelling() const { return levelling_; }
  double levelledTilt() const { return levelled_tilt_rad_; }

private:
  struct Sample
  {
    double t_s;
    Eigen::Vector3d gravity_drum;
  };
  core::RingBuffer<Sample> samples_;
  double level_duration_s_ = 0.0, level_start_s_ = 0.0, levelled_tilt_rad_ = 0.0;
  double level_time_constant_s_ = 0.0, level_last_s_ = 0.0;
  Eigen::Vector3d level_sum_ = Eigen::Vector3d::Zero();
  int level_samples_ = 0;
  bool levelled_ = false;
  Eigen::Matrix3d levelling_ = Eigen::Matrix3d::Identity();
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_GRAVITY_HISTORY_H
