// The exhibition room as the range sensors see it: the measured wall planes
// (WEST, EAST with its window recess, NORTH), floor and ceiling, the open SOUTH
// side with people walking in the public zone, the light barrier along the
// south edge of the workspace, and the printed structure (a HeightMap).
#ifndef CDPR_PRINTER_SIM_ROOM_H
#define CDPR_PRINTER_SIM_ROOM_H

#include "cdpr_printer/core/config.h"
#include "cdpr_printer/sim/noise.h"
#include "cdpr_printer/sim/ray_cast.h"

#include <Eigen/Core>

#include <cstdint>
#include <vector>

namespace cdpr_printer
{
namespace sim
{
class HeightMap;

/// A scheduled walk into the workspace: the intruder leaves the public zone at x_m, crosses
/// the light barrier, goes `depth_m` beyond it and walks back, all within duration_s.
struct Intrusion
{
  double start_s = 0.0;
  double duration_s = 4.0;
  double x_m = 0.0;
  double depth_m = 0.8;
};

struct RoomConfig
{
  double ceiling_height_m = 4.6;
  /// WEST and EAST walls end at this y; beyond (south) the room opens onto a hall.
  double south_end_y_m = -7.0;
  bool ceiling = true;

  // People in the public zone (vertical cylinders).
  int people_count = 4;
  double person_radius_m = 0.2;
  double person_height_m = 1.75;
  /// Public zone where people walk (x and y ranges of the cylinder centres).
  Eigen::Vector2d public_x_m = Eigen::Vector2d(-2.2, 2.2);
  Eigen::Vector2d public_y_m = Eigen::Vector2d(-6.5, -2.9);
  Eigen::Vector2d walk_speed_m_per_s = Eigen::Vector2d(0.3, 1.2);
  Eigen::Vector2d pause_s = Eigen::Vector2d(0.0, 20.0);

  // Light barrier: vertical plane y = barrier_y_m, x in barrier_x_m, z from 0 to height.
  double barrier_y_m = -2.3;
  Eigen::Vector2d barrier_x_m = Eigen::Vector2d(-2.6, 2.6);
  double barrier_height_m = 2.0;
  std::vector<Intrusion> intrusions;
};

struct Person
{
  Eigen::Vector2d position;
  Eigen::Vector2d target;
  double speed_m_per_s = 1.0;
  double pause_left_s = 0.0;
  /// Index into the intrusion list for an intruder, -1 for a visitor.
  int intrusion = -1;
  bool active = true;
};

class Room
{
public:
  Room(const core::Geometry& geometry, const RoomConfig& config, std::uint64_t seed);

  /// Non-owning; the ray cast includes its columns (may be null).
  void attachHeightMap(const HeightMap* map) { map_ = map; }

  /// Moves people to time t_s (non-decreasing) and updates the light barrier.
  void step(double t_s);
  /// Adds an intrusion at run time (start_s may be now). No allocation when the capacity
  /// reserved at construction (16 run-time intrusions) is not exceeded.
  void requestIntrusion(const Intrusion& intrusion);

  /// First hit of a ray (unit direction) within t_max; surface kNone when nothing
  /// (the open south side, or beyond t_max).
  RayHit castRay(const Ray& ray, double t_max) const;

  /// Someone (or something) is in the barrier's plane right now.
  bool lightBarrierInterrupted() const { return barrier_interrupted_; }
  /// Number of interruptions (rising edges) since construction, so that a consumer sampling
  /// every 10 ms cannot miss a short one.
  std::uint64_t lightBarrierInterruptions() const { return barrier_count_; }
  /// Fault injection: force the barrier state (true = interrupted) regardless of people.
  void forceLightBarrier(bool interrupted) { barrier_forced_ = interrupted; }

  const std::vector<Person>& people() const { return people_; }

private:
  void newTarget(Person& p);
  void stepVisitor(Person& p, double dt);
  void stepIntruder(Person& p, double t);
  RayHit castWalls(const Ray& ray, double t_max) const;

  RoomConfig config_;
  core::WallsConfig walls_;
  NoiseRng rng_;
  const HeightMap* map_ = nullptr;
  std::vector<Person> people_;
  std::vector<Intrusion> intrusions_;
  double t_s_ = 0.0;
  bool started_ = false;
  bool barrier_interrupted_ = false;
  bool barrier_forced_ = false;
  std::uint64_t barrier_count_ = 0;
};

}  // namespace sim
}  // namespace cdpr_printer

#endif  // CDPR_PRINTER_SIM_ROOM_H
