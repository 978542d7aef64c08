// SPDX-License-Identifier: MIT
/// @file
/// A kinematic stand-in for a quadruped, for closed-loop tests without
/// physics: the body advances one stride length per CPG period, the stride
/// length follows the hip-swing amplitude, ten range rays look at the ground
/// ahead, and an obstacle across the path shortens the rays that fall on it.
#pragma once

#include <cmath>
#include <random>

#include "hurdle/controller.hpp"

namespace hurdle_test {

using hurdle::Index;
using hurdle::Scalar;
using hurdle::Vector;

struct KinematicRobot {
  // Geometry, m.
  Scalar stride_at_base_amplitude = 0.07;  ///< L0 at the CPG's base hip amplitude
  Scalar base_amplitude = 0.3;             ///< rad
  Scalar sensor_height = 0.164;
  Scalar first_ray_ahead = 0.068;  ///< ground point of ray 0 ahead of the right fore paw's hip
  Scalar ray_spacing = 0.033;      ///< between consecutive rays' ground points
  Scalar obstacle_height = 0.03;
  Scalar obstacle_depth = 0.02;
  Scalar noise = 0.01;  ///< relative range noise
  /// false: a ray whose ground point lies on the obstacle reads its top, at
  /// (1 - h / H) of its ground range. true: the rays meet a box, as in the
  /// ODE example: its face from the moment it is nearer than the ground
  /// point (read at the face's own distance), then its top.
  bool rays_meet_face = false;

  // State.
  Scalar body_x = 0.0;        ///< hip of the right fore leg
  bool obstacle = false;
  Scalar obstacle_x = 0.0;    ///< near edge
  std::mt19937 rng{1};

  /// Stride length now, from the hind legs' amplitude (they carry the
  /// stride modulation but never the fore-right reflex boost).
  template <class Cpg>
  Scalar stride_length(const Cpg& cpg) const {
    return stride_at_base_amplitude * cpg.hip_amplitude()(hurdle::kLeftHind) / base_amplitude;
  }

  /// Right fore paw, m. Kinematically it is enough to follow the hip: the
  /// reflex's lift-off gap and the arming distance are measured from it.
  template <class Cpg>
  Scalar paw_x(const Cpg&) const {
    return body_x;
  }

  template <class Cpg>
  void advance(const Cpg& cpg, Scalar dt) {
    body_x += stride_length(cpg) / cpg.period() * dt;
  }

  /// Raw range readings in the sensor's units (Table 4.2: 1000 per metre
  /// above 0.1 m), with the body's pitch bobbing twice per stride.
  template <class Cpg>
  void ranges(const Cpg& cpg, Vector& out) {
    std::normal_distribution<Scalar> gauss(0.0, 1.0);
    const Scalar pitch = 0.02 * std::sin(4.0 * M_PI * cpg.stride_phase());
    for (Index i = 0; i < out.size(); ++i) {
      const Scalar ahead = first_ray_ahead + ray_spacing * static_cast<Scalar>(i);
      const Scalar ground_point = body_x + ahead;
      const Scalar slant = std::hypot(ahead, sensor_height) * (1.0 + pitch * static_cast<Scalar>(i + 1) / 10.0);
      Scalar distance = slant;
      const Scalar to_top = (sensor_height - obstacle_height) / sensor_height;  // of the way to the ground point
      if (obstacle && rays_meet_face) {
        const Scalar face = obstacle_x - body_x;  // ahead of the sensors
        if (face >= ahead * to_top && face <= ahead) {
          distance = slant * face / ahead;
        } else if (face < ahead * to_top && face + obstacle_depth >= ahead * to_top) {
          distance = slant * to_top;
        }
      } else if (obstacle && ground_point >= obstacle_x && ground_point <= obstacle_x + obstacle_depth) {
        distance = slant * to_top;
      }
      out(i) = 1000.0 * distance * (1.0 + noise * gauss(rng));
    }
  }

  /// The n_f = 8 features: four hip set-points and four base touches.
  template <class Cpg>
  static void features(const Cpg& cpg, const Vector& targets, Vector& out) {
    for (Index leg = 0; leg < 4; ++leg) {
      out(leg) = targets(leg);
      out(4 + leg) = cpg.in_swing(leg) ? 0.0 : 1.0;
    }
  }
};

/// Outcome of one trial of the closed loop.
struct TrialOutcome {
  int signal = 0;             ///< learning signal given: +1, -1 or 0 (cleared)
  Scalar takeoff_gap = 0.0;   ///< obstacle edge minus paw at the reflex lift-off, m
  bool reflex_fired = false;
};

/// Runs trials of the dissertation's protocol on a KinematicRobot: the
/// obstacle appears `distance` ahead of the right fore paw at that paw's
/// touchdown; the reflex (armed by the true distance at 1.3 L) lifts the
/// paw; a lift-off gap below `gap_low` means the front of the paw hits the
/// obstacle (delta = -1), above `gap_high` the paw lands on it and its back
/// touches (delta = +1); the obstacle is then removed and the robot walks
/// on for `rest_strides` before the next trial.
template <class ControllerT>
class ClosedLoop {
 public:
  ClosedLoop(ControllerT& controller, KinematicRobot& robot) : c_(controller), robot_(robot) {
    features_ = Vector::Zero(8);
    ranges_ = Vector::Zero(controller.shape().sensors);
    targets_ = Vector::Zero(8);
  }

  Scalar gap_low = 0.025;
  Scalar gap_high = 0.050;
  Scalar rest_strides = 4.0;
  Scalar dt = 0.002;

  /// Walks for `seconds` on flat ground.
  void walk(Scalar seconds) {
    for (Scalar t = 0.0; t < seconds; t += dt) tick(std::numeric_limits<Scalar>::quiet_NaN());
  }

  TrialOutcome trial(Scalar distance) {
    wait_for_touchdown();
    robot_.obstacle = true;
    robot_.obstacle_x = robot_.paw_x(c_.cpg()) + distance;
    TrialOutcome out;
    Scalar lift_off = 0.0;
    bool was_active = false;
    for (Scalar t = 0.0; t < 30.0; t += dt) {
      tick(robot_.obstacle_x - robot_.paw_x(c_.cpg()));
      const bool active = c_.reflex().active();
      if (active && !was_active) lift_off = robot_.paw_x(c_.cpg());
      if (!active && was_active) {
        out.reflex_fired = true;
        break;
      }
      was_active = active;
    }
    out.takeoff_gap = robot_.obstacle_x - lift_off;
    if (out.reflex_fired) {
      if (out.takeoff_gap < gap_low) out.signal = -1;
      if (out.takeoff_gap > gap_high) out.signal = +1;
      if (out.signal != 0) (void)c_.learning_signal(out.signal);
    }
    robot_.obstacle = false;
    walk(rest_strides * c_.cpg().period());
    return out;
  }

  Scalar stride_length() const { return robot_.stride_length(c_.cpg()); }
  /// Ticks whose status was not ok (none expected).
  Index failed_ticks() const { return failed_ticks_; }

 private:
  void tick(Scalar distance) {
    robot_.ranges(c_.cpg(), ranges_);
    KinematicRobot::features(c_.cpg(), targets_, features_);
    hurdle::TickInput in;
    in.dt = dt;
    in.obstacle_distance = distance;
    in.stride_length = robot_.stride_at_base_amplitude;  // the usual stride, not the modulated one
    const auto result = c_.tick(features_, ranges_, in, targets_);
    if (result.status != hurdle::TickStatus::ok) ++failed_ticks_;
    robot_.advance(c_.cpg(), dt);
  }

  void wait_for_touchdown() {
    bool swing = c_.cpg().in_swing(hurdle::kRightFore);
    for (Scalar t = 0.0; t < 10.0; t += dt) {
      tick(std::numeric_limits<Scalar>::quiet_NaN());
      const bool now = c_.cpg().in_swing(hurdle::kRightFore);
      if (swing && !now) return;
      swing = now;
    }
  }

  ControllerT& c_;
  KinematicRobot& robot_;
  Vector features_, ranges_, targets_;
  Index failed_ticks_ = 0;
};

}  // namespace hurdle_test
