#include "cdpr_printer/sim/room.h"

#include "cdpr_printer/sim/height_map.h"

#include <algorithm>
#include <cmath>

namespace cdpr_printer
{
namespace sim
{
namespace
{
// Theodolite normals are close to unit; make them exactly unit so that t is in metres.
core::WallPlane unitPlane(const core::WallPlane& plane)
{
  core::WallPlane out = plane;
  const double n = plane.normal.norm();
  out.normal = plane.normal / n;
  out.offset_m = plane.offset_m / n;
  return out;
}
}  // namespace

Room::Room(const core::Geometry& geometry, const RoomConfig& config, std::uint64_t seed)
  : config_(config), walls_(geometry.walls), rng_(deriveSeed(seed, 101))
{
  walls_.west = unitPlane(walls_.west);
  walls_.east = unitPlane(walls_.east);
  walls_.north = unitPlane(walls_.north);
  intrusions_ = config.intrusions;
  intrusions_.reserve(intrusions_.size() + 16);
  people_.reserve(config.people_count + intrusions_.size() + 16);
  for (int k = 0; k < config.people_count; ++k)
  {
    Person p;
    p.position = Eigen::Vector2d(rng_.uniform(config.public_x_m[0], config.public_x_m[1]),
                                 rng_.uniform(config.public_y_m[0], config.public_y_m[1]));
    newTarget(p);
    p.pause_left_s = rng_.uniform(config.pause_s[0], config.pause_s[1]);
    people_.push_back(p);
  }
  for (std::size_t k = 0; k < intrusions_.size(); ++k)
  {
    Person p;
    p.intrusion = static_cast<int>(k);
    p.active = false;
    p.position = Eigen::Vector2d(intrusions_[k].x_m, config.public_y_m[1]);
    p.target = p.position;
    people_.push_back(p);
  }
}

void Room::newTarget(Person& p)
{
  p.target = Eigen::Vector2d(rng_.uniform(config_.public_x_m[0], config_.public_x_m[1]),
                             rng_.uniform(config_.public_y_m[0], config_.public_y_m[1]));
  p.speed_m_per_s = rng_.uniform(config_.walk_speed_m_per_s[0], config_.walk_speed_m_per_s[1]);
}

void Room::requestIntrusion(const Intrusion& intrusion)
{
  intrusions_.push_back(intrusion);
  Person p;
  p.intrusion = static_cast<int>(intrusions_.size() - 1);
  p.active = false;
  p.position = Eigen::Vector2d(intrusion.x_m, config_.public_y_m[1]);
  p.target = p.position;
  people_.push_back(p);
  if (started_)
  {
    stepIntruder(people_.back(), t_s_);
  }
}

void Room::stepVisitor(Person& p, double dt)
{
  for (int guard = 0; dt > 0.0 && guard < 16; ++guard)
  {
    if (p.pause_left_s > 0.0)
    {
      const double used = std::min(dt, p.pause_left_s);
      p.pause_left_s -= used;
      dt -= used;
      continue;
    }
    const Eigen::Vector2d to_target = p.target - p.position;
    const double dist = to_target.norm();
    const double reach = p.speed_m_per_s * dt;
    if (reach < dist)
    {
      p.position += to_target * (reach / dist);
      return;
    }
    p.position = p.target;
    dt -= p.speed_m_per_s > 0.0 ? dist / p.speed_m_per_s : dt;
    p.pause_left_s = rng_.uniform(config_.pause_s[0], config_.pause_s[1]);
    newTarget(p);
  }
}

void Room::stepIntruder(Person& p, double t)
{
  const Intrusion& in = intrusions_[p.intrusion];
  const double tau = in.duration_s > 0.0 ? (t - in.start_s) / in.duration_s : -1.0;
  if (tau < 0.0 || tau > 1.0)
  {
    p.active = false;
    return;
  }
  p.active = true;
  // Straight in from the public zone and back out the same way.
  const double y_start = config_.public_y_m[1];
  const double y_end = config_.barrier_y_m + in.depth_m;
  const double s = 1.0 - std::abs(2.0 * tau - 1.0);
  p.position = Eigen::Vector2d(in.x_m, y_start + (y_end - y_start) * s);
}

void Room::step(double t_s)
{
  if (!std::isfinite(t_s))
  {
    return;
  }
  const double dt = started_ ? std::max(0.0, t_s - t_s_) : 0.0;
  started_ = true;
  t_s_ = std::max(t_s, t_s_);
  bool interrupted = barrier_forced_;
  for (Person& p : people_)
  {
    if (p.intrusion < 0)
    {
      stepVisitor(p, dt);
    }
    else
    {
      stepIntruder(p, t_s_);
    }
    const double r = config_.person_radius_m;
    if (p.active && std::abs(p.position.y() - config_.barrier_y_m) <= r &&
        p.position.x() >= config_.barrier_x_m[0] - r &&
        p.position.x() <= config_.barrier_x_m[1] + r)
    {
      interrupted = true;
    }
  }
  if (interrupted && !barrier_interrupted_)
  {
    ++barrier_count_;
  }
  barrier_interrupted_ = interrupted;
}

RayHit Room::castWalls(const Ray& ray, double t_max) const
{
  RayHit best;
  const core::WallPlane* planes[3] = {&walls_.west, &walls_.east, &walls_.north};
  const Surface kinds[3] = {Surface::kWallWest, Surface::kWallEast, Surface::kWallNorth};
  for (int k = 0; k < 3; ++k)
  {
    const core::WallPlane& w = *planes[k];
    const double denom = w.normal.dot(ray.direction);
    if (denom >= 0.0)
    {
      continue;  // moving away from (or along) the wall
    }
    const double t = (w.offset_m - w.normal.dot(ray.origin)) / denom;
    if (!(t > kRayEpsilon) || t >= best.t || t > t_max + 1.0)
    {
      continue;
    }
    const Eigen::Vector3d p = ray.at(t);
    if (k < 2 && p.y() < config_.south_end_y_m)
    {
      continue;  // WEST and EAST end where the room opens to the south
    }
    RayHit hit;
    hit.t = t;
    hit.normal = w.normal;
    hit.surface = kinds[k];
    const core::WallWindow& win = walls_.east_window;
    if (k == 1 && p.y() >= win.y_min_m && p.y() <= win.y_max_m && p.z() >= win.z_min_m &&
        p.z() <= win.z_max_m && win.depth_m > 0.0)
    {
      // Through the opening into the recess box {d - depth <= n.p <= d, y, z in limits}:
      // the ray leaves it through the back or one of the four jambs, all solid.
      double t_exit = (w.offset_m - win.depth_m - w.normal.dot(ray.origin)) / denom;
      Eigen::Vector3d n = w.normal;
      const double dy = ray.direction.y();
      const double dz = ray.direction.z();
      if (std::abs(dy) > 1e-15)
      {
        const double ty = ((dy > 0.0 ? win.y_max_m : win.y_min_m) - ray.origin.y()) / dy;
        if (ty < t_exit)
        {
          t_exit = ty;
          n = Eigen::Vector3d(0.0, dy > 0.0 ? -1.0 : 1.0, 0.0);
        }
      }
      if (std::abs(dz) > 1e-15)
      {
        const double tz = ((dz > 0.0 ? win.z_max_m : win.z_min_m) - ray.origin.z()) / dz;
        if (tz < t_exit)
        {
          t_exit = tz;
          n = Eigen::Vector3d(0.0, 0.0, dz > 0.0 ? -1.0 : 1.0);
        }
      }
      hit.t = std::max(t_exit, t);
      hit.normal = n;
      hit.surface = Surface::kWindowRecess;
    }
    best.takeCloser(hit);
  }
  if (best.t > t_max)
  {
    best = RayHit();
  }
  return best;
}

RayHit Room::castRay(const Ray& ray, double t_max) const
{
  RayHit best = castWalls(ray, t_max);
  const double limit = std::min(best.t, t_max);
  const double dz = ray.direction.z();
  if (dz < -1e-15)
  {
    const double t = -ray.origin.z() / dz;
    if (t > kRayEpsilon && t <= limit && t < best.t)
    {
      best.t = t;
      best.normal = Eigen::Vector3d::UnitZ();
      best.surface = Surface::kFloor;
    }
  }
  else if (dz > 1e-15 && config_.ceiling)
  {
    const double t = (config_.ceiling_height_m - ray.origin.z()) / dz;
    if (t > kRayEpsilon && t <= limit && t < best.t)
    {
      best.t = t;
      best.normal = -Eigen::Vector3d::UnitZ();
      best.surface = Surface::kCeiling;
    }
  }
  if (map_)
  {
    best.takeCloser(map_->castRay(ray, std::min(best.t, t_max)));
  }
  for (const Person& p : people_)
  {
    if (!p.active)
    {
      continue;
    }
    Eigen::Vector3d n;
    const double t = intersectCylinder(ray, Eigen::Vector3d(p.position.x(), p.position.y(), 0.0),
                                       Eigen::Vector3d::UnitZ(), config_.person_radius_m,
                                       config_.person_height_m, std::min(best.t, t_max), &n);
    if (t < best.t)
    {
      best.t = t;
      best.normal = n;
      best.surface = Surface::kPerson;
    }
  }
  if (best.t > t_max)
  {
    best = RayHit();
  }
  return best;
}

}  // namespace sim
}  // namespace cdpr_printer
