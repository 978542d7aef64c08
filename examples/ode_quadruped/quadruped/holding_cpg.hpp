// SPDX-License-Identifier: MIT
/// @file
/// Example-side adapter: HopfCpg whose reflex hip boost is released at the next lift-off, not at touchdown.
#pragma once

#include <hurdle/cpg/hopf_cpg.hpp>

#include <array>
#include <cmath>

namespace quadruped {

/// A PatternGenerator that forwards to hurdle::HopfCpg, except for one
/// thing: when the step-over reflex releases a leg's hip boost (at the CPG's
/// touchdown), the boost is held for `hold_time` more (then released, still
/// low-passed by the CPG with tau_a).
///
/// Why: the servos lag the CPG by 30-60 ms, so the CPG's touchdown comes
/// while the reflex paw is still in the air, at the far end of its swing
/// (x = +1). Releasing the hip amplitude there pulls the paw back by up to
/// k_rs times the leg length (3 cm measured) before it lands, right onto
/// the obstacle's far edge. Held until the paw is down (about 0.1-0.15 s),
/// the release then moves the planted leg's set-point back, which only
/// speeds up the body a little. (Held through the whole stance, the leg
/// is swept back by A + k_rs at lift-off, which tipped the robot over.)
/// The knee boost is passed through unchanged (it acts only in swing).
///
/// Optionally (`reflex_ignores_modulation`, on by default) a boosted leg's
/// hip amplitude is A + k_rs whatever the map's stride modulation k_bl bl
/// is: the reflex is a fixed motion and the modulation shapes the approach.
/// Without it, a learned shortening (bl < 0, still active through the STM
/// when the reflex fires) also shortens the reflex swing by about 1.5 cm,
/// which moves the window of start distances that clear the obstacle by as
/// much as the learning moves the paw.
class HoldingCpg {
 public:
  struct Params : hurdle::HopfCpg::Params {
    bool hold_hip_boost = true;  ///< false: exactly HopfCpg (release at touchdown)
    double hold_time = 0.15;     ///< s the hip boost outlasts the CPG's touchdown, >= 0
    bool reflex_ignores_modulation = true;  ///< a boosted leg's hip amplitude is A + k_rs
  };

  explicit HoldingCpg(const Params& p)
      : cpg_(p), hold_(p.hold_hip_boost), fixed_reflex_(p.reflex_ignores_modulation), hold_time_(p.hold_time) {}

  void step(hurdle::Scalar dt) noexcept {
    cpg_.step(dt);
    for (hurdle::Index leg = 0; leg < hurdle::kLegCount; ++leg) {
      if (!held_[leg]) continue;
      hold_left_[leg] -= dt;
      if (hold_left_[leg] <= 0 || cpg_.in_swing(leg)) {
        held_[leg] = false;
        hip_[leg] = requested_hip_[leg];
        apply(leg);
      }
    }
  }
  hurdle::Scalar stride_phase() const noexcept { return cpg_.stride_phase(); }
  bool in_swing(hurdle::Index leg) const noexcept { return cpg_.in_swing(leg); }
  void joint_targets(hurdle::VectorView q) const noexcept { cpg_.joint_targets(q); }
  void set_stride_modulation(hurdle::Scalar a) noexcept {
    cpg_.set_stride_modulation(a);
    if (std::isfinite(a)) modulation_ = a;
    for (hurdle::Index leg = 0; leg < hurdle::kLegCount; ++leg) apply(leg);
  }
  void set_leg_boost(hurdle::Index leg, hurdle::Scalar hip, hurdle::Scalar knee) noexcept {
    if (leg < 0 || leg >= hurdle::kLegCount) return;
    requested_hip_[leg] = hip;
    knee_[leg] = knee;
    if (!hold_ || hip >= hip_[leg]) {
      hip_[leg] = hip;
      held_[leg] = false;
    } else if (cpg_.in_swing(leg)) {
      hip_[leg] = hip;  // lowered during a swing (not a release at touchdown): follow at once
    } else if (!held_[leg]) {
      held_[leg] = true;  // released at touchdown: keep it for hold_time
      hold_left_[leg] = hold_time_;
    }
    apply(leg);
  }
  template <class V>
  void visit_state(V&& v) {
    cpg_.visit_state(v);
  }
  template <class V>
  void visit_state(V&& v) const {
    cpg_.visit_state(v);
  }
  const hurdle::HopfCpg& hopf() const noexcept { return cpg_; }
  hurdle::HopfCpg& hopf() noexcept { return cpg_; }

 private:
  void apply(hurdle::Index leg) noexcept {
    const hurdle::Scalar hip = fixed_reflex_ && hip_[leg] > 0 ? hip_[leg] - modulation_ : hip_[leg];
    cpg_.set_leg_boost(leg, hip, knee_[leg]);
  }

  hurdle::HopfCpg cpg_;
  bool hold_ = true;
  bool fixed_reflex_ = true;
  hurdle::Scalar modulation_ = 0;
  double hold_time_ = 0.15;
  std::array<hurdle::Scalar, 4> hip_{}, requested_hip_{}, knee_{}, hold_left_{};
  std::array<bool, 4> held_{};
};

}  // namespace quadruped
