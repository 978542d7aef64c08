// SPDX-License-Identifier: MIT
/// @file
/// The robot's walk (CPG settings) and a brain that only walks: HopfCpg plus the library's StepOverReflex.
#pragma once

#include <hurdle/cpg/hopf_cpg.hpp>
#include <hurdle/cpg/reflex.hpp>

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
  double reflex_hip = 0.5;
  double reflex_knee = 1.0;
  /// s the reflex hip boost outlasts the CPG's touchdown
  /// (hurdle::StepOverReflex::Params::hip_hold): the servos lag the CPG by
  /// 30-60 ms, so the paw is still in the air at the far end of its swing
  /// when the CPG touches down; released there, it is pulled back ~3 cm onto
  /// the obstacle's far edge. 0 releases it at the CPG's touchdown.
  double reflex_hip_hold = 0.3;
  /// h of hurdle::StepOverReflex::Params::arming_hysteresis, stride lengths;
  /// 0 is the dissertation's fixed arming bound k L. 0.2 keeps an approach
  /// that lifted off too close on that side while learning moves it out
  /// (docs/learning.md §23).
  double reflex_hysteresis = 0.2;
  /// The reflex swing's hip amplitude is A + k_rs, whatever the stride
  /// modulation k_bl bl (hurdle::Controller::Params::reflex_ignores_modulation).
  bool reflex_ignores_modulation = true;
};

/// CPG parameters for a GaitSettings.
inline hurdle::HopfCpg::Params cpg_params(const GaitSettings& g) {
  hurdle::HopfCpg::Params p;
  p.period = g.period;
  p.gait = hurdle::Gait::make(g.duty_factor, g.phase_relation);
  p.reference_leg = hurdle::kRightFore;
  p.hip_amplitude.setConstant(g.hip_amplitude);
  p.knee_amplitude.setConstant(g.knee_amplitude);
  p.knee_offset.setConstant(g.knee_offset);
  for (int leg = 0; leg < kLegs; ++leg) p.hip_offset(leg) = is_fore(leg) ? g.fore_hip_offset : g.hind_hip_offset;
  return p;
}

/// The step-over reflex of the fore-right leg for a GaitSettings.
inline hurdle::StepOverReflex::Params reflex_params(const GaitSettings& g, double reflex_k, double cooldown) {
  hurdle::StepOverReflex::Params p;
  p.leg = hurdle::kRightFore;
  p.distance_factor = reflex_k;
  p.hip_boost = g.reflex_hip;
  p.knee_boost = g.reflex_knee;
  p.cooldown = cooldown;
  p.hip_hold = g.reflex_hip_hold;
  p.arming_hysteresis = g.reflex_hysteresis;
  return p;
}

/// A brain that walks with the CPG and fires the library's step-over reflex
/// from the true distance, but learns nothing: for the walking checks and as
/// the baseline of the learning runs.
class CpgBrain {
 public:
  CpgBrain(const GaitSettings& gait, double reflex_k)
      : cpg_(cpg_params(gait)), reflex_(reflex_params(gait, reflex_k, 2.0)) {}

  void tick(const SensorFrame& s, double dt, std::array<double, 8>& q) {
    (void)cpg_.step(dt);  // dt is the simulation step, inside HopfCpg::kMaxDt
    const double distance =
        std::isfinite(s.obstacle_distance) ? s.obstacle_distance : std::numeric_limits<double>::quiet_NaN();
    const hurdle::ReflexBoost b = reflex_.update(dt, distance, stride_, cpg_.in_swing(reflex_.leg()));
    (void)cpg_.set_leg_boost(reflex_.leg(), b.hip, b.knee);  // a valid leg, finite boosts
    Eigen::Matrix<double, 8, 1> out;
    (void)cpg_.joint_targets(out);  // out has the 8 set-points
    for (int k = 0; k < 8; ++k) q[k] = out(k);
  }
  double stride_phase() const { return cpg_.stride_phase(); }
  bool in_swing(int leg) const { return cpg_.in_swing(leg); }
  bool learning_signal(int) { return false; }
  long signals_applied() const { return 0; }
  double bl() const { return 0.0; }
  void set_stride_reference(double L) { stride_ = L; }
  void set_paw_offset(double) {}
  void set_stride_profile(const std::array<double, 16>&) {}
  double obstacle_estimate() const { return std::numeric_limits<double>::quiet_NaN(); }
  hurdle::HopfCpg& cpg() { return cpg_; }
  /// Makes the next full swing of the fore-right leg a reflex swing (clearance checks).
  void force_reflex() { (void)reflex_.arm_from_detection(); }
  bool reflex_active() const { return reflex_.active(); }

 private:
  hurdle::HopfCpg cpg_;
  hurdle::StepOverReflex reflex_;
  double stride_ = 0.07;
};

}  // namespace quadruped
