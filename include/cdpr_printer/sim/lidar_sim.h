// Simulated RPLIDAR A1M8 on the drum: ray casting in the lidar's scan plane,
// which tilts and turns with the drum, each point cast with the drum pose at its
// own time along the revolution; output laid out like rplidar_ros's LaserScan.
#ifndef CDPR_PRINTER_SIM_LIDAR_SIM_H
#define CDPR_PRINTER_SIM_LIDAR_SIM_H

#include "cdpr_printer/sim/noise.h"
#include "cdpr_printer/sim/ray_cast.h"
#include "cdpr_printer/sim/room.h"
#include "cdpr_printer/sim/sensor_types.h"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace sim
{
/// A solid cylinder fixed to the drum (drum frame) that hides part of a lidar's view.
struct DrumMaskCylinder
{
  Eigen::Vector3d base_drum = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_drum = Eigen::Vector3d::UnitZ();
  double radius_m = 0.1;
  double length_m = 0.1;
};

struct LidarConfig
{
  std::string name = "lidar";
  int points_per_revolution = 720;  // 0.5 deg
  double rate_hz = 1.0;
  double range_min_m = 0.15;
  double range_max_m = 12.0;
  /// Range noise sigma = sqrt(abs^2 + (rel * range)^2).
  double range_sigma_abs_m = 0.002;
  double range_sigma_rel = 0.01;
  /// Reported distance resolution (rplidar: 1/4 mm).
  double range_quantum_m = 0.00025;
  double dropout_probability = 0.01;
  /// Beyond this incidence angle the return fades: dropout probability rises linearly to 1
  /// at 90 deg.
  double grazing_angle_deg = 80.0;
  /// Physical sense of rotation in the lidar frame (the A1 turns clockwise seen from above).
  bool clockwise = true;
  /// Offset of the revolution grid (s), so that the three lidars are not synchronous.
  double phase_s = 0.0;
  /// Lidar frame in the drum frame: centre and rotation lidar -> drum.
  Eigen::Vector3d position_drum = Eigen::Vector3d::Zero();
  Eigen::Quaterniond lidar_to_drum = Eigen::Quaterniond::Identity();
  std::vector<DrumMaskCylinder> masks;
};

class LidarSim
{
public:
  LidarSim(const LidarConfig& config, std::uint64_t seed);

  const LidarConfig& config() const { return config_; }
  int size() const { return n_; }
  /// Angle of index i in the lidar frame (rad), rplidar_ros layout.
  double angleOf(int index) const { return angle_min_ + index * angle_increment_; }
  /// Unit ray direction of index i in the lidar frame.
  Eigen::Vector3d directionLidar(int index) const;
  /// Measurement order j (0 = first) -> index in ranges.
  int indexOfOrder(int order) const { return config_.clockwise ? n_ - 1 - order : order; }

  /// Restarts the revolution grid: revolution k starts at t0_s + phase + k / rate.
  void reset(double t0_s);
  /// Incremental generation: casts every sample whose time is in (previous t, t_s], with
  /// the drum pose interpolated between the previous call's pose and `pose` (the first call
  /// only starts). Returns true when a revolution was completed during this call; read it
  /// with latestScan(). No allocation.
  bool advance(double t_s, const DrumPose& pose, const Room& room);
  const LaserScanData& latestScan() const { return done_; }

  /// One whole revolution starting at t_start_s, each sample cast with pose_at(its time).
  void generateScan(double t_start_s, const std::function<DrumPose(double)>& pose_at,
                    const Room& room, LaserScanData* out);

  /// Range of one sample at a given pose; noisy = false gives the exact geometric range
  /// (+inf outside [range_min, range_max]) without noise nor dropouts.
  float measure(int index, const DrumPose& pose, const Room& room, bool noisy,
                float* intensity = nullptr);
  /// Exact distance to the drum masks along sample `index` (+inf when not masked).
  double maskRange(int index) const { return mask_range_[index]; }

  /// Fault injection: no returns at all while set.
  void setBlackout(bool blackout) { blackout_ = blackout; }

private:
  void initScan(LaserScanData* scan) const;
  void castOrder(int order, const DrumPose& pose, const Room& room, LaserScanData* scan);

  LidarConfig config_;
  NoiseRng rng_;
  int n_;
  double angle_min_, angle_increment_;
  double sample_dt_s_, period_s_;
  std::vector<double> mask_range_;
  std::vector<Eigen::Vector3d> dir_drum_;

  // Incremental state.
  double grid_t0_s_ = 0.0;
  std::uint64_t revolution_ = 0;
  int next_order_ = 0;
  bool have_prev_ = false;
  double prev_t_s_ = 0.0;
  DrumPose prev_pose_;
  LaserScanData building_, done_;
  std::uint64_t scans_done_ = 0;
  bool blackout_ = false;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_LIDAR_SIM_H
