// SPDX-License-Identifier: MIT
/// @file
/// A Bioloid-sized quadruped in ODE: torso box, capsule legs, position servos.
#pragma once

#include <ode/ode.h>

#include <array>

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

/// Robot geometry, masses and servos. Lengths in m, masses in kg, angles in
/// rad. World frame: x forward (the walking direction), y left, z up.
struct RobotParams {
  double torso_length = 0.20, torso_width = 0.10, torso_height = 0.05, torso_mass = 1.0;
  double hip_dx = 0.08;  ///< hips at x = +-hip_dx from the torso centre
  double hip_dy = 0.07;  ///< legs at y = +-hip_dy, outside the torso
  double thigh_length = 0.075, thigh_radius = 0.009, thigh_mass = 0.08;
  double shank_length = 0.080, shank_radius = 0.007, shank_mass = 0.05;
  /// The paw: a capsule lying across (along the leg's lateral axis) at the
  /// end of the shank, part of the shank body, so it rolls through stance
  /// and gives two contact points on the floor.
  double paw_radius = 0.010, paw_width = 0.024;
  /// Velocity servo: vel = clamp(gain (q_target - q), +-max_speed), torque <= max_torque.
  /// Defaults are a Dynamixel AX-12's: 1.5 N m stall torque, about 6 rad/s.
  double servo_gain = 50.0;        ///< 1/s
  double servo_max_speed = 12.0;   ///< rad/s
  double servo_max_torque = 1.5;   ///< N m
  /// Joint travel the gait may ask for; stops sit at 1.3x the travel so the
  /// servo, not the stop, limits motion.
  double hip_travel = 0.9;   ///< |hip| <= travel
  double knee_travel = 2.0;  ///< knee flexion in [-0.2, travel]
  double stop_factor = 1.3;
  /// Knee flexion moves the fore paws forward-up (elbow behind, true) or
  /// backward-up (knee in front, false); the hind paws always go backward-up.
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
  dBodyID shank(int leg) const { return shank_[leg]; }
  dGeomID paw(int leg) const { return paw_geom_[leg]; }
  const RobotParams& params() const { return p_; }

  /// Paw centre and its axes in the world.
  void paw_position(int leg, double out[3]) const;
  /// Front and back edge of the paw along the world x axis, m.
  double paw_front_x(int leg) const;
  double paw_back_x(int leg) const;
  /// Hip height of a straight leg: thigh + shank + paw radius, m.
  double leg_length() const { return p_.thigh_length + p_.shank_length + p_.paw_radius; }

  /// Body yaw, pitch, roll (rad) from the torso rotation (ZYX).
  void attitude(double& yaw, double& pitch, double& roll) const;

  /// Rotates the whole robot about the vertical through the torso centre by
  /// angle (rad), velocities included (the heading reset at a trial start).
  void rotate_about_vertical(double angle);
  /// Moves the whole robot by (dx, dy) in the ground plane.
  void translate(double dx, double dy);

  /// Every body, for bookkeeping (logging, resets).
  const std::array<dBodyID, 9>& bodies() const { return bodies_; }

 private:
  RobotParams p_;
  dBodyID torso_ = nullptr;
  std::array<dBodyID, kLegs> thigh_{}, shank_{};
  std::array<dJointID, kLegs> hip_{}, knee_{};
  std::array<dGeomID, kLegs> paw_geom_{};
  std::array<dGeomID, 9 + kLegs> geoms_{};
  std::array<GeomTag, 9 + kLegs> tags_{};
  std::array<dBodyID, 9> bodies_{};
  std::array<double, 8> targets_{};
};

}  // namespace quadruped
