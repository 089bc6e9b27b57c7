#include "cdpr_printer/estimation/height_session.h"

namespace cdpr_printer
{
namespace estimation
{
HeightSession::HeightSession(const core::Geometry& geometry, const LidarEstimationConfig& config)
  : height_(geometry, config.lidar, config.height_estimator)
  , model_(geometry, config.structure)
  , tilt_correction_(config.lidar.tilt_correction)
  , use_known_structure_(config.height_estimator.use_known_structure)
{
  gravity_.levelAtStart(config.lidar.level_at_start_s, config.lidar.level_time_constant_s);
}

const HeightResult& HeightSession::addScan(const LaserScan& scan, double scan_time_s)
{
  Eigen::Vector3d g(0.0, 0.0, -1.0);
  tilt_corrected_ = tilt_correction_ && gravity_.mean(scan.stamp_s, scan.stamp_s + scan_time_s, &g);
  if (!tilt_corrected_)
  {
    g = Eigen::Vector3d(0.0, 0.0, -1.0);  // taken as level
  }
  last_ = height_.estimate(scan, g, nearLaidTrack(scan.stamp_s + 0.5 * scan_time_s));
  // z refers to the time its floor points were measured.
  stamp_s_ = last_.ok ? last_.time_s : scan.stamp_s + 0.5 * scan_time_s;
  ++scans_;
  if (!last_.ok)
  {
    ++failures_;
  }
  addToModel(scan, g, stamp_s_);
  return last_;
}

NearKnownStructure HeightSession::nearLaidTrack(double t_ref_s)
{
  if (!use_known_structure_ || model_.maxPasses() == 0 || !motion_.at(t_ref_s, &known_ref_))
  {
    return NearKnownStructure();
  }
  return [this](const SpacePoint& pt) {
    DrumMotionSample s;
    if (!motion_.at(pt.time_s, &s))
    {
      return false;
    }
    const Eigen::Vector3d w = worldPoint(pt, s, known_ref_, yaw_);
    return model_.nearLaidTrack(w.x(), w.y());
  };
}

void HeightSession::addToModel(const LaserScan& scan, const Eigen::Vector3d& g, double t_mid)
{
  // Every scan measures the structure's height map; one every period_s also goes into the
  // layer's cloud.
  const bool due = model_.due(t_mid);
  structure_event_ = StructureEvent::kNoState;
  if (motion_.size() == 0)
  {
    return;
  }
  structure_event_ = StructureEvent::kNoPoints;
  DropCounts drops;
  std::string why;
  if (!height_.levelledPoints(scan, g, &points_, &drops, &why))
  {
    return;
  }
  const MotionAtTime motion = [this](double t, DrumMotionSample* m) { return motion_.at(t, m); };
  placeInWorld(points_, motion, yaw_, t_mid, &world_);
  if (world_.empty())
  {
    return;
  }
  model_.addScan(world_, t_mid, due);
  structure_event_ = due ? StructureEvent::kAdded : StructureEvent::kNotDue;
}

}  // namespace estimation
}  // namespace cdpr_printer
