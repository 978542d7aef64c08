// SPDX-License-Identifier: MIT
/// @file
/// The ODE world: floor, obstacle, robot, contacts and sensors, stepped at a fixed dt.
#pragma once

#include <ode/ode.h>

#include <array>
#include <cstdint>
#include <memory>

#include "quadruped/robot.hpp"
#include "quadruped/sensors.hpp"

namespace quadruped {

/// Physics and obstacle settings. SI units.
struct WorldParams {
  double dt = 0.001;            ///< s, dWorldQuickStep step
  double gravity = -9.81;       ///< m/s^2 along z
  double erp = 0.2;             ///< world error reduction
  double cfm = 1e-5;            ///< world constraint force mixing
  /// Quick-step SOR iterations per step; a robot file may set fewer
  /// (`physics.quickstep_iterations`, docs/robot-files.md).
  int quickstep_iterations = 40;
  double friction = 1.0;        ///< Coulomb mu of paw/floor and paw/obstacle (rubber on wood)
  double contact_erp = 0.3;     ///< per-contact softness
  double contact_cfm = 1e-4;
  /// The obstacle: a box lying across the right legs' track, centred on the
  /// fore-right paw at the trial's start (the left legs never meet it; the
  /// trial ends, and the obstacle is moved on, before the right hind paw
  /// reaches it). 14 cm across keeps both the paw's track and the scan
  /// line, 2 cm inboard of it, >= 5 cm inside its edges: the gait drifts up
  /// to 3 cm sideways over a far start, and at 8 cm the rays missed the
  /// obstacle the paw then hit (docs/learning.md §26).
  double obstacle_height = 0.025; ///< m
  double obstacle_depth = 0.01;   ///< m, along the walking direction
  double obstacle_width = 0.14;   ///< m, across
};

/// Everything ODE, owned in one place. dInitODE2/dCloseODE are reference
/// counted so several worlds (tests) may live in one process.
class World {
 public:
  World(const WorldParams& world, const RobotParams& robot, const RangeParams& range, std::uint64_t seed);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// One physics step: servos, collisions and touches, quick step, then the
  /// range scan of the new state.
  void step();

  /// Puts the obstacle's near face at world x, centred at world y (the
  /// walking direction is +x after a heading reset).
  void place_obstacle(double near_x, double center_y);
  /// Takes the obstacle out of the world (no collisions, no ray hits).
  void park_obstacle();
  bool obstacle_active() const { return obstacle_active_; }
  double obstacle_near_x() const { return obstacle_near_x_; }
  double obstacle_far_x() const { return obstacle_near_x_ + p_.obstacle_depth; }
  /// Centre of the obstacle's box in the world, m (far below the floor while parked).
  std::array<double, 3> obstacle_center() const {
    const dReal* c = dGeomGetPosition(obstacle_);
    return {c[0], c[1], c[2]};
  }

  Robot& robot() { return *robot_; }
  const Robot& robot() const { return *robot_; }
  RangeScanner& range() { return *range_; }
  const RangeScanner& range() const { return *range_; }
  const std::array<PawTouch, kLegs>& touch() const { return touch_; }
  /// True when any robot part touched the obstacle during the last step.
  bool robot_hit_obstacle() const { return obstacle_parts_ != 0; }
  /// Which parts touched the obstacle during the last step: bit 1 << Part.
  unsigned obstacle_parts() const { return obstacle_parts_; }
  double time() const { return time_; }
  const WorldParams& params() const { return p_; }

 private:
  static void near_callback(void* data, dGeomID a, dGeomID b);
  void collide_pair(dGeomID a, dGeomID b);

  WorldParams p_;
  dWorldID world_ = nullptr;
  dSpaceID space_ = nullptr;
  dJointGroupID contacts_ = nullptr;
  dGeomID floor_ = nullptr, obstacle_ = nullptr;
  GeomTag floor_tag_{Part::Ground, -1}, obstacle_tag_{Part::Obstacle, -1};
  std::unique_ptr<Robot> robot_;
  std::unique_ptr<RangeScanner> range_;
  std::array<PawTouch, kLegs> touch_{};
  unsigned obstacle_parts_ = 0;
  bool obstacle_active_ = false;
  double obstacle_near_x_ = 0.0;
  double time_ = 0.0;
};

}  // namespace quadruped
