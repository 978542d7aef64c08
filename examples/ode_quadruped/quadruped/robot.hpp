// SPDX-License-Identifier: MIT
/// @file
/// A quadruped in ODE built from its RobotModel: bodies, geoms, hinges, position servos.
#pragma once

#include <ode/ode.h>

#include <array>
#include <memory>
#include <vector>

#include "quadruped/robot_file.hpp"

namespace quadruped {

/// Leg order used everywhere in the example, the same as hurdle::Leg.
inline constexpr int kLegs = 4;
inline constexpr int kLeftFore = 0, kRightFore = 1, kLeftHind = 2, kRightHind = 3;
inline constexpr bool is_fore(int leg) { return leg == kLeftFore || leg == kRightFore; }
inline constexpr bool is_left(int leg) { return leg == kLeftFore || leg == kLeftHind; }

/// What a geom is, stored as its user data so the collision callback can
/// tell robot parts, paws, the ground and the obstacle apart.
enum class Part { Ground, Obstacle, Torso, Thigh, Shank, Paw };
struct GeomTag {
  Part part = Part::Ground;
  int leg = -1;  ///< 0..3 for leg parts, -1 otherwise
};

/// The robot's body (from its files) and the servo settings the command
/// line may change. Lengths in m, angles in rad. World frame: x forward
/// (the walking direction), y left, z up.
struct RobotParams {
  std::shared_ptr<const RobotModel> model;  ///< apply_robot fills it (robot_file.hpp)
  /// Velocity servo: vel = clamp(gain (q_target - q), +-max_speed), torque <= max_torque.
  /// apply_robot takes speed and torque from the URDF joints' limits.
  double servo_gain = 50.0;        ///< 1/s
  double servo_max_speed = 12.0;   ///< rad/s
  double servo_max_torque = 1.5;   ///< N m
  /// Hinge stops at stop_factor times the URDF limits, so the servo, not
  /// the stop, limits motion (capped at 3 rad: ODE wants stops in (-pi, pi)).
  double stop_factor = 1.3;
  /// false: the fore knees' axes are reversed (knee in front, paw flexing backward-up).
  bool fore_paw_flexes_forward = true;
};

/// The four legs' joints and bodies. Angles follow one convention for every
/// leg: hip > 0 swings the leg forward; knee flexion > 0 bends the knee, the
/// fore paws moving forward-up (elbow behind), the hind paws backward-up
/// (knee in front), like a mammal's legs.
class Robot {
 public:
  Robot(dWorldID world, dSpaceID space, const RobotParams& params, double torso_x, double torso_y);
  ~Robot();
  Robot(const Robot&) = delete;
  Robot& operator=(const Robot&) = delete;

  /// Joint set-points [hip LF, RF, LH, RH, knee LF, RF, LH, RH], rad.
  void set_targets(const std::array<double, 8>& q) { targets_ = q; }
  /// Runs the velocity servos toward the set-points; call before each step.
  void servo();

  /// Measured hip-swing angle of a leg (same convention as the set-points).
  double hip_angle(int leg) const;
  double knee_flexion(int leg) const;

  dBodyID torso() const { return torso_; }
  /// The body holding the paw (the knee's child).
  dBodyID shank(int leg) const { return shank_[leg]; }
  dGeomID paw(int leg) const { return paw_geom_[leg]; }
  const RobotParams& params() const { return p_; }

  /// Paw centre and its axes in the world.
  void paw_position(int leg, double out[3]) const;
  /// Front and back edge of the paw along the world x axis, m.
  double paw_front_x(int leg) const;
  double paw_back_x(int leg) const;
  /// Hip height above the paw's lowest point with the leg straight (the zero pose), m.
  double leg_length() const { return leg_length_; }
  /// Half the paw's extent along the walking direction (its radius for a round paw), m.
  double paw_radius() const { return paw_radius_; }
  /// Extent of the torso's first collision box along x and z, m (0 without one).
  double torso_length() const { return torso_length_; }
  double torso_height() const { return torso_height_; }
  /// Hip joint in the torso's body frame, knee joint in the shank's body frame, m.
  const std::array<double, 3>& hip_point(int leg) const { return hip_point_[leg]; }
  const std::array<double, 3>& knee_point(int leg) const { return knee_point_[leg]; }
  const RobotModel& model() const { return m_; }

  /// Body yaw, pitch, roll (rad) from the torso rotation (ZYX).
  void attitude(double& yaw, double& pitch, double& roll) const;

  /// Rotates the whole robot about the vertical through the torso centre by
  /// angle (rad), velocities included (the heading reset at a trial start).
  void rotate_about_vertical(double angle);
  /// Moves the whole robot by (dx, dy) in the ground plane.
  void translate(double dx, double dy);

  /// Every body, for bookkeeping (logging, resets).
  const std::vector<dBodyID>& bodies() const { return bodies_; }
  /// The body of model link `link` (model().links), nullptr for a link outside the legs' chains.
  dBodyID link_body(std::size_t link) const { return link_body_[link]; }

 private:
  RobotParams p_;
  const RobotModel& m_;
  dBodyID torso_ = nullptr;
  std::vector<dBodyID> link_body_;  ///< per model link
  std::vector<dJointID> joint_;     ///< per model joint
  std::array<dJointID, kLegs> hip_{}, knee_{};
  std::array<dBodyID, kLegs> shank_{};
  std::array<dGeomID, kLegs> paw_geom_{};
  std::array<std::array<double, 3>, kLegs> hip_point_{}, knee_point_{};
  std::vector<std::unique_ptr<GeomTag>> tags_;
  std::vector<dBodyID> bodies_;
  std::array<double, 8> targets_{};
  double leg_length_ = 0.0, paw_radius_ = 0.0, torso_length_ = 0.0, torso_height_ = 0.0;
};

}  // namespace quadruped
