// SPDX-License-Identifier: MIT
/// @file
/// StepOverReflex: raises one leg's knee and hip-swing amplitude for one swing near an obstacle.
#pragma once

#include <algorithm>
#include <cmath>

#include "hurdle/cpg/concept.hpp"
#include "hurdle/params.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Extra amplitudes (rad) for PatternGenerator::set_leg_boost.
struct ReflexBoost {
  Scalar hip = 0;   ///< added to the hip-swing amplitude, rad
  Scalar knee = 0;  ///< added to the knee amplitude, rad
  Status status = Status::ok;  ///< bad_dt: the tick was refused, nothing changed, no boost
};

/// The dissertation's step-over reflex (sections 4.1 and 4.2, docs/cpg.md).
///
/// States, advanced once per controller tick by update():
/// - **idle**: waiting for a trigger. Two triggers, usable together:
///   1. distance (the dissertation's): update() arms it when the stepping paw
///      is closer to the obstacle than k·L, 0 <= distance < k · stride_length,
///      both in the same unit (k = 1.3, L the usual stride length). A
///      distance that is NaN (unknown), negative (obstacle behind) or a stride
///      length that is not > 0 never arms. Since the swings are one stride
///      apart, this boosts the first swing lifting off within k L: lift-offs
///      fall in ((k - 1) L, k L], centred on (k - 1/2) L;
///      with `arming_hysteresis` h > 0 (**beyond**, docs/departures.md) the
///      bound moves to (k + c) L, c = clamp(d / L - (k - 1/2), -h, 0), d
///      the lift-off distance of the last distance-armed reflex swing: an
///      approach whose last lift-off was on the near side stays there,
///      instead of flipping by one stride between trials. The bound never
///      goes beyond k L: farther lift-offs give touches of either sign;
///   2. a trigger of the caller's own calls arm_from_detection(). (The
///      controller's detection trigger gives update() a distance instead:
///      ObstacleTracker's, so both triggers arm the same swing.)
///   Triggers that arrive during the cool-down are ignored.
/// - **armed**: waiting for the next *full* swing of the stepping leg. If it
///   is armed while that leg is already in swing, that swing is let go and
///   the next one is boosted, so the boost always covers a whole swing.
/// - **active**: from the tick the leg lifts off (leg_in_swing goes false →
///   true) to the tick it touches down, update() returns
///   (hip_boost, knee_boost) = (k_rs, k_rk); at all other times (0, 0), except
///   for the hold below.
///   fired_count() counts activations.
/// - on touchdown the boost is released and the cool-down starts: no trigger
///   is accepted for `cooldown` seconds, so one obstacle gives one reflex.
///   With `hip_hold` > 0 the hip boost (not the knee's) outlasts that
///   touchdown by up to hip_hold seconds, ended early by the leg's next
///   lift-off (the state is already idle; holding() says so).
///
/// Pass the result to cpg.set_leg_boost(leg(), b.hip, b.knee) every tick;
/// the CPG low-passes it (HopfCpg: τ_a) so the set-points do not jump.
/// update() is noexcept and does not allocate.
class StepOverReflex {
 public:
  /// The dissertation tunes k_rk, k_rs by trial (AIBO 50 and 50, Bioloid 60
  /// and 200, in its robots' joint units); the defaults here are in rad for
  /// a small quadruped and should be tuned the same way.
  struct Params {
    Index leg = kRightFore;
    Scalar distance_factor = 1.3;
    Scalar hip_boost = 0.2;
    Scalar knee_boost = 0.4;
    Scalar cooldown = 2.0;
    /// 0 (the dissertation's) releases the hip boost at the CPG's touchdown.
    /// Why hold it: position servos lag the CPG by tens of ms, so the CPG's
    /// touchdown comes while the paw is still in the air at the far end of
    /// its long swing, and dropping the hip amplitude there pulls the paw
    /// back onto the obstacle's far edge. Hold it until the paw is down
    /// (the ODE example: 0.15 s for a 30-60 ms lag); much longer and the
    /// planted leg is swept back by the whole boost at the next lift-off.
    Scalar hip_hold = 0.0;
    /// h, in stride lengths, in [0, 0.5); 0 is the dissertation's fixed k L.
    /// Why: an approach whose lift-off sits at k L flips, with the world's
    /// small variations, between lift-offs one stride apart, whose touches
    /// ask the learned stride change for opposite signs, so it never
    /// settles. After a near-side lift-off the bound comes closer, by at
    /// most h L, and keeps the next approaches on that side. It never moves
    /// beyond k L: the ODE example's lift-offs beyond ~1.55 L gave touches
    /// of the wrong sign (docs/learning.md §10).
    Scalar arming_hysteresis = 0.0;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"leg", "", "the stepping leg (the dissertation's: right fore)", "", Bounds::from_below(0, 4)},
        p.leg);
      v(ParamInfo{"distance_factor", "k", "arming distance in stride lengths, k L (1.3)", "", Bounds::above(0)},
        p.distance_factor);
      // At most HopfCpg::kMaxAngle, the largest amplitude the CPG accepts.
      v(ParamInfo{"hip_boost", "k_rs", "extra hip-swing amplitude in the reflex swing", "rad", Bounds::in(0, 100)},
        p.hip_boost);
      v(ParamInfo{"knee_boost", "k_rk", "extra knee amplitude in the reflex swing", "rad", Bounds::in(0, 100)},
        p.knee_boost);
      v(ParamInfo{"cooldown", "", "time after the reflex swing during which no trigger is accepted", "s",
                  Bounds::at_least(0)},
        p.cooldown);
      v(ParamInfo{"hip_hold", "", "time the hip boost outlasts the touchdown that ends the reflex swing", "s",
                  Bounds::at_least(0)},
        p.hip_hold);
      v(ParamInfo{"arming_hysteresis", "h",
                  "how far the arming bound comes closer after a near-side lift-off: (k + c) L, -h <= c <= 0",
                  "stride lengths",
                  Bounds::from_below(0, 0.5)},
        p.arming_hysteresis);
    }
  };

  enum class State { kIdle, kArmed, kActive };

  /// Throws ConfigError naming the parameter and its bound.
  explicit StepOverReflex(const Params& params) : p_(params) {
    detail::check_params(p_, "hurdle::StepOverReflex");
  }

  /// Advances the reflex by one tick of dt (s) and returns the boost for this tick.
  /// @param distance       stepping paw to obstacle edge, >= 0 ahead; NaN if unknown
  /// @param stride_length  L, the usual stride length, same unit, > 0
  /// @param leg_in_swing   the CPG's in_swing(leg()) after this tick's step
  /// @return the boost; status bad_dt (no boost, nothing changed) for a dt
  ///         not finite and > 0. A NaN or negative distance or stride
  ///         length arms nothing: "unknown" is a valid input.
  ReflexBoost update(Scalar dt, Scalar distance, Scalar stride_length, bool leg_in_swing) noexcept {
    if (!(dt > 0) || !std::isfinite(dt)) return ReflexBoost{0, 0, Status::bad_dt};
    cooldown_left_ = cooldown_left_ > dt ? cooldown_left_ - dt : 0;
    hold_left_ = hold_left_ > dt ? hold_left_ - dt : 0;
    const bool distance_known =
        distance >= 0 && std::isfinite(distance) && stride_length > 0 && std::isfinite(stride_length);
    if (state_ == State::kIdle && distance_known && distance < (p_.distance_factor + arming_shift_) * stride_length) {
      armed_by_distance_ = arm();
    }
    const bool lift_off = leg_in_swing && !was_in_swing_;
    const bool touch_down = !leg_in_swing && was_in_swing_;
    was_in_swing_ = leg_in_swing;
    if (lift_off) hold_left_ = 0;
    if (state_ == State::kArmed && lift_off) {
      state_ = State::kActive;
      ++fired_;
      if (armed_by_distance_ && distance_known) {
        const Scalar h = p_.arming_hysteresis;
        arming_shift_ = std::clamp(distance / stride_length - (p_.distance_factor - Scalar(0.5)), -h, Scalar(0));
      }
    } else if (state_ == State::kActive && touch_down) {
      state_ = State::kIdle;
      cooldown_left_ = p_.cooldown;
      hold_left_ = p_.hip_hold;
    }
    if (state_ == State::kActive) return ReflexBoost{p_.hip_boost, p_.knee_boost};
    return holding() ? ReflexBoost{p_.hip_boost, 0} : ReflexBoost{};
  }

  /// Arms the reflex from the robot's own detections; ignored unless idle and
  /// out of cool-down. Returns true if it armed.
  bool arm_from_detection() noexcept {
    const bool armed = arm();
    if (armed) armed_by_distance_ = false;
    return armed;
  }

  /// The first state member outside what its type or the parameters allow
  /// (a loaded file), or nullptr; each member's own range is its
  /// visit_state rule, checked first.
  const char* invalid_state() const noexcept {
    if (state_ != State::kIdle && state_ != State::kArmed && state_ != State::kActive)
      return "reflex.state (idle, armed or active)";
    if (!(arming_shift_ <= 0 && arming_shift_ >= -p_.arming_hysteresis))
      return "reflex.arming_shift (in [-arming_hysteresis, 0])";
    return nullptr;
  }

  /// Back to idle with no cool-down and no hold; fired_count() and the
  /// arming shift (the last lift-off's side) are kept.
  void reset() noexcept {
    state_ = State::kIdle;
    cooldown_left_ = 0;
    hold_left_ = 0;
    was_in_swing_ = true;
  }

  State state() const noexcept { return state_; }
  /// Armed and waiting for the stepping leg's next lift-off.
  bool armed() const noexcept { return state_ == State::kArmed; }
  /// In the boosted swing.
  bool active() const noexcept { return state_ == State::kActive; }
  /// After the reflex swing, the hip boost is still held (Params::hip_hold).
  bool holding() const noexcept { return hold_left_ > 0; }
  /// Seconds of cool-down left, >= 0.
  Scalar cooldown_left() const noexcept { return cooldown_left_; }
  /// Number of boosted swings so far.
  long fired_count() const noexcept { return fired_; }
  /// c, the arming bound's shift in stride lengths: the bound is (k + c) L, -h <= c <= 0.
  Scalar arming_shift() const noexcept { return arming_shift_; }
  Index leg() const noexcept { return p_.leg; }
  const Params& params() const noexcept { return p_; }

  /// Calls v("name", member) for the reflex's state (state, cool-down and
  /// hold left, last swing flag, activation count), e.g. for hurdle/io/state_file.hpp.
  template <class V>
  void visit_state(V&& v) {
    visit_impl(*this, v);
  }
  template <class V>
  void visit_state(V&& v) const {
    visit_impl(*this, v);
  }

 private:
  template <class Self, class V>
  static void visit_impl(Self& self, V& v) {
    v("state", self.state_);
    v("cooldown_left", self.cooldown_left_, StateRule::non_negative);
    v("hold_left", self.hold_left_, StateRule::non_negative);
    v("was_in_swing", self.was_in_swing_);
    v("fired", self.fired_, StateRule::count);
    v("arming_shift", self.arming_shift_);
    v("armed_by_distance", self.armed_by_distance_);
  }

  bool arm() noexcept {
    if (state_ != State::kIdle || cooldown_left_ > 0) return false;
    state_ = State::kArmed;
    return true;
  }

  Params p_;
  State state_ = State::kIdle;
  Scalar cooldown_left_ = 0;
  Scalar hold_left_ = 0;  // s the hip boost is still held after the reflex swing
  // Starts true so a leg already in swing at the first tick is taken as
  // mid-swing, not as a lift-off: a boost never covers only part of a swing.
  bool was_in_swing_ = true;
  long fired_ = 0;
  Scalar arming_shift_ = 0;        // c, stride lengths
  bool armed_by_distance_ = false;  // the pending arming came from the distance, not a detection
};

}  // namespace hurdle
