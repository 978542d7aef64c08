// SPDX-License-Identifier: MIT
/// @file
/// The robot's walk (CPG settings) and a brain that only walks: HopfCpg plus the reflex.
#pragma once

#include <hurdle/cpg/hopf_cpg.hpp>

#include "quadruped/holding_cpg.hpp"

#include <array>
#include <limits>

#include "quadruped/robot.hpp"
#include "quadruped/trial.hpp"

namespace quadruped {

/// The walk the robot uses, in the robot's joint convention (robot.hpp).
/// Angles in rad, time in s.
struct GaitSettings {
  double period = 1.0;        ///< stride period T
  double duty_factor = 0.75;  ///< walk
  double phase_relation = 0.75;
  double hip_amplitude = 0.16;  ///< A_hip of every leg: L ≈ 7 cm, the dissertation's
  double knee_amplitude = 0.5;  ///< A_knee: knee flexion at mid-swing
  /// Stance posture: thigh and shank at equal and opposite angles put the paw
  /// under the hip with the knee flexed by knee_offset.
  double knee_offset = 0.4;
  double fore_hip_offset = -0.2;
  double hind_hip_offset = 0.2;
  /// Step-over reflex (k_rs, k_rk): extra hip and knee amplitude for one swing.
  double reflex_hip = 0.35;
  double reflex_knee = 1.0;
  /// Hold the reflex hip boost 0.15 s past the CPG's touchdown, so the
  /// lagging paw lands before it is released (see HoldingCpg).
  bool hold_hip_boost = true;
  /// The reflex swing's hip amplitude is A + k_rs, whatever the stride
  /// modulation k_bl bl (see HoldingCpg).
  bool reflex_ignores_modulation = true;
};

/// CPG parameters for a GaitSettings.
inline HoldingCpg::Params cpg_params(const GaitSettings& g) {
  HoldingCpg::Params p;
  p.hold_hip_boost = g.hold_hip_boost;
  p.reflex_ignores_modulation = g.reflex_ignores_modulation;
  p.period = g.period;
  p.gait = hurdle::Gait::make(g.duty_factor, g.phase_relation);
  p.reference_leg = hurdle::kRightFore;
  p.hip_amplitude.setConstant(g.hip_amplitude);
  p.knee_amplitude.setConstant(g.knee_amplitude);
  p.knee_offset.setConstant(g.knee_offset);
  for (int leg = 0; leg < kLegs; ++leg) p.hip_offset(leg) = is_fore(leg) ? g.fore_hip_offset : g.hind_hip_offset;
  return p;
}

/// A brain that walks with the CPG and fires the step-over reflex from the
/// true distance, but learns nothing: for the walking checks and as the
/// baseline of the learning runs.
class CpgBrain {
 public:
  CpgBrain(const GaitSettings& gait, double reflex_k) : g_(gait), k_(reflex_k), cpg_(cpg_params(gait)) {}

  void tick(const SensorFrame& s, double dt, std::array<double, 8>& q) {
    const bool swing = cpg_.in_swing(hurdle::kRightFore);
    if (!swing && s.obstacle_distance < k_ * stride_) armed_ = true;
    if (swing && !was_swing_ && armed_) {
      cpg_.set_leg_boost(hurdle::kRightFore, g_.reflex_hip, g_.reflex_knee);
      armed_ = false;
      boosted_ = true;
    }
    if (!swing && was_swing_) {
      cpg_.set_leg_boost(hurdle::kRightFore, 0, 0);
      boosted_ = false;
    }
    was_swing_ = swing;
    cpg_.step(dt);
    Eigen::Matrix<double, 8, 1> out;
    cpg_.joint_targets(out);
    for (int k = 0; k < 8; ++k) q[k] = out(k);
  }
  double stride_phase() const { return cpg_.stride_phase(); }
  bool in_swing(int leg) const { return cpg_.in_swing(leg); }
  bool learning_signal(int) { return false; }
  double bl() const { return 0.0; }
  void set_stride_reference(double L) { stride_ = L; }
  HoldingCpg& cpg() { return cpg_; }
  /// Makes the next swing of the fore-right leg a reflex swing (clearance checks).
  void force_reflex() { armed_ = true; }
  bool reflex_active() const { return boosted_; }

 private:
  GaitSettings g_;
  double k_;
  HoldingCpg cpg_;
  double stride_ = 0.07;
  bool armed_ = false, was_swing_ = false, boosted_ = false;
};

}  // namespace quadruped
