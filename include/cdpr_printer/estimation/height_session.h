// The height estimator's life: the IMU's gravity averaged over each vertical scan, B's height
// and the fictive height from it, and every structure period the scan placed in the world
// (with the state between fixes and the drum yaw of the last lidar fix) and added to the
// per-layer structure model. ROS-free; the height_estimator node and the lockstep
// simulation only feed it.
#ifndef CDPR_PRINTER_ESTIMATION_HEIGHT_SESSION_H
#define CDPR_PRINTER_ESTIMATION_HEIGHT_SESSION_H

#include <algorithm>
#include <vector>

#include "cdpr_printer/estimation/estimation_config.h"
#include "cdpr_printer/estimation/height_estimator.h"
#include "cdpr_printer/estimation/gravity_history.h"
#include "cdpr_printer/estimation/motion_history.h"
#include "cdpr_printer/estimation/structure_model.h"

namespace cdpr_printer
{
namespace estimation
{
class HeightSession
{
public:
  /// What one scan did to the structure model.
  enum class StructureEvent
  {
    kNotDue,      // not a structure period yet
    kNoState,     // due, but no state yet to place the points with
    kNoPoints,    // due, but no usable point
    kAdded,       // the model has the scan's points
  };

  HeightSession(const core::Geometry& geometry, const LidarEstimationConfig& config);

  void addGravity(double t_s, const Eigen::Vector3d& gravity_drum) { gravity_.add(t_s, gravity_drum); }
  /// B of a valid state between fixes.
  void addState(double t_s, const Eigen::Vector3d& b_world)
  {
    motion_.add(t_s, b_world);
    model_.addDrumPosition(t_s, b_world.x(), b_world.y());
  }
  /// The drum yaw of the latest lidar fix (rad).
  void setYaw(double yaw_rad) { yaw_ = yaw_rad; }

  /// A vertical scan (scan_time_s: its revolution period). The result's stamp is
  /// resultStamp(): the time its floor points were measured.
  const HeightResult& addScan(const LaserScan& scan, double scan_time_s);
  const HeightResult& last() const { return last_; }
  double resultStamp() const { return stamp_s_; }
  bool tiltCorrected() const { return tilt_corrected_; }
  /// The IMU's levelling at rest (GravityHistory::levelAtStart).
  const GravityHistory& gravity() const { return gravity_; }
  StructureEvent structureEvent() const { return structure_event_; }
  /// How many of the model's layers the controller has finished (it prints `layer`, 1-based;
  /// `finished`: the print is done): the layers to end now, one PCD file each.
  int layersToEnd(int controller_layer, bool finished) const
  {
    const int done_through = finished ? controller_layer : controller_layer - 1;
    return controller_layer >= 1 ? std::max(0, done_through - (model_.layer() - 1)) : 0;
  }
  const StructureModel& model() const { return model_; }
  StructureModel& model() { return model_; }
  long scans() const { return scans_; }
  long failures() const { return failures_; }
  const HeightEstimatorConfig& config() const { return height_.config(); }

private:
  void addToModel(const LaserScan& scan, const Eigen::Vector3d& g, double t_mid);
  /// Whether a return of the scan centred on t_ref_s hit on or beside the laid track (empty
  /// when there is no state to place it with, nothing laid yet, or by configuration).
  NearKnownStructure nearLaidTrack(double t_ref_s);

  HeightEstimator height_;
  StructureModel model_;
  GravityHistory gravity_{1024};
  MotionHistory motion_{2048};
  std::vector<SpacePoint> points_;
  std::vector<Eigen::Vector3d> world_;
  HeightResult last_;
  bool tilt_correction_ = true, tilt_corrected_ = false;
  bool use_known_structure_ = true;
  DrumMotionSample known_ref_;
  StructureEvent structure_event_ = StructureEvent::kNotDue;
  double yaw_ = 0.0, stamp_s_ = 0.0;
  long scans_ = 0, failures_ = 0;
};

}  // namespace estimation
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_ESTIMATION_HEIGHT_SESSION_H
