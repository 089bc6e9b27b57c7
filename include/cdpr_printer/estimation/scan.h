// Lidar scans as the estimators see them (sensor_msgs/LaserScan-like, ROS-free), and
// their preprocessing: no-return and out-of-range rays and returns from the drum itself
// dropped (counted per reason), every point corrected for the drum tilt.
//
// Frames. Drum frame: origin B, z along the drum axis upwards. Horizontal lidar frames are
// the drum frame translated to the lidar position; ray i of the vertical lidar points along
// (cos th_i, 0, sin th_i) in the drum frame (th = -90 deg looks down the axis). The levelled
// frame: origin B, z up (against gravity), x the horizontal projection of the drum's x
// axis; the world is the levelled frame turned by the drum's yaw about z and moved to B.
#ifndef CDPR_PRINTER_ESTIMATION_SCAN_H
#define CDPR_PRINTER_ESTIMATION_SCAN_H

#include "cdpr_printer/estimation/estimation_config.h"

#include <Eigen/Core>

#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace cdpr_printer
{
namespace estimation
{
enum class LidarId : int
{
  kNorth = 0,
  kSouth = 1,
  kVertical = 2,
};

/// "north", "south", "vertical".
const char* lidarName(LidarId id);
bool parseLidarName(const std::string& name, LidarId* id);

struct LaserScan
{
  LidarId lidar = LidarId::kNorth;
  /// Time the ray times are relative to (s).
  double stamp_s = 0.0;
  /// ranges[i] at angle_min + i * angle_increment, counter-clockwise about the lidar's z.
  double angle_min = 0.0;
  double angle_increment = 0.0;
  double range_min = 0.0;
  double range_max = std::numeric_limits<double>::infinity();
  /// NaN, +-inf, 0 and out-of-range values are no return.
  std::vector<float> ranges;
  /// Time of ray i after stamp_s (s); empty: every ray at stamp_s.
  std::vector<float> time_offset_s;

  int size() const { return static_cast<int>(ranges.size()); }
  double angle(int i) const { return angle_min + i * angle_increment; }
  double rayTime(int i) const
  {
    return stamp_s + (time_offset_s.empty() ? 0.0 : static_cast<double>(time_offset_s[i]));
  }
};

/// Ray times of a head turning at a constant rate: `time_increment` between successive rays;
/// a clockwise head (the RPLIDAR A1) measures the last index first, at stamp_s.
void setRayTimes(double time_increment_s, bool clockwise, LaserScan* scan);

/// A scan as a driver lays it out (sensor_msgs/LaserScan's fields, as rplidar_ros publishes
/// them): range_max <= 0 means unbounded; the ray times from time_increment, or from
/// scan_time spread over the rays when time_increment is not given.
LaserScan scanFromDriver(LidarId lidar, double stamp_s, float angle_min, float angle_increment,
                         float time_increment, float scan_time, float range_min, float range_max,
                         const std::vector<float>& ranges, bool clockwise);

/// Gravity direction in the drum frame (unit, pointing down) from an accelerometer's specific
/// force at rest; false when it is not finite or zero.
bool gravityFromSpecificForce(const Eigen::Vector3d& specific_force, Eigen::Vector3d* gravity);

/// Why rays were not used.
struct DropCounts
{
  int no_return = 0;  // NaN, inf, 0
  int below_min = 0;
  int above_max = 0;
  int on_drum = 0;
  int total() const { return no_return + below_min + above_max + on_drum; }
  DropCounts& operator+=(const DropCounts& o);
};

/// Rotation drum frame -> levelled frame from the gravity direction in the drum frame (any
/// length; pointing down). False, with the reason, when it is not finite, zero, or tilted more
/// than max_tilt_deg from the drum axis.
bool levellingRotation(const Eigen::Vector3d& gravity_drum, double max_tilt_deg,
                       Eigen::Matrix3d* drum_to_level, std::string* why);

/// A return of a horizontal lidar in the levelled frame, at its own time.
struct PlanarPoint
{
  /// Horizontal position relative to B (m).
  Eigen::Vector2d q;
  /// Height relative to B (m).
  double z_m = 0.0;
  /// Unit horizontal direction of the ray (for the incidence on a wall).
  Eigen::Vector2d ray;
  double range_m = 0.0;
  double sigma_m = 0.0;
  double time_s = 0.0;
  int index = 0;
};

/// A return of the vertical lidar in the levelled frame (origin B, z up).
struct SpacePoint
{
  Eigen::Vector3d p;
  /// Angle of the ray from the drum axis pointing down (rad).
  double off_axis_rad = 0.0;
  double range_m = 0.0;
  double sigma_m = 0.0;
  double time_s = 0.0;
  int index = 0;
};

/// Where the drum was at a given time, from what knows it between fixes: B in the world
/// and a yaw relative to any fixed origin (the gyro's integral, or 0).
struct DrumMotionSample
{
  Eigen::Vector3d b_world = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
};
/// False when the state at that time is not known.
using MotionAtTime = std::function<bool(double t_s, DrumMotionSample* out)>;

/// Ray direction of index i in the drum frame.
Eigen::Vector3d rayDirectionDrum(const LaserScan& scan, int i);

/// Valid range of ray i, or false with the reason counted.
bool usableRange(const LaserScan& scan, int i, const LidarModelConfig& model, double* range,
                 DropCounts* drops);

/// True when a point (drum frame) is on the drum: within the exclusion radius of the axis,
/// from above B down to the valve bottom (plus the margin).
bool onDrum(const Eigen::Vector3d& p_drum, const core::PlatformConfig& platform,
            const LidarModelConfig& model);

/// Horizontal lidar scan -> levelled points in index order. `out` is cleared (its capacity
/// is kept).
void preprocessHorizontal(const LaserScan& scan, const Eigen::Vector3d& lidar_position_drum,
                          const Eigen::Matrix3d& drum_to_level,
                          const core::PlatformConfig& platform, const LidarModelConfig& model,
                          std::vector<PlanarPoint>* out, DropCounts* drops);

/// Vertical lidar scan -> levelled points in index order.
void preprocessVertical(const LaserScan& scan, const Eigen::Vector3d& lidar_position_drum,
                        const Eigen::Matrix3d& drum_to_level, const core::PlatformConfig& platform,
                        const LidarModelConfig& model, std::vector<SpacePoint>* out,
                        DropCounts* drops);

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_SCAN_H
