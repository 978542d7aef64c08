// SPDX-License-Identifier: MIT
/// @file
/// The adapter between the corridor and hurdle::Controller.
#pragma once

#include <hurdle/controller.hpp>
#include <hurdle/novelty/confidence_gain.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/nlms.hpp>
#include <hurdle/predict/rls.hpp>

#include <array>
#include <cmath>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "quadruped/gait.hpp"
#include "quadruped/sensors.hpp"
#include "quadruped/trial.hpp"

namespace quadruped {

/// Settings of the learner that the example chooses (the rest are the
/// library's defaults).
struct LearnerSettings {
  int phases = 16;                ///< n_p (Bioloid: 16)
  int features = 8;               ///< n_f, the robot file's feature list
  double stride_gain = 0.6;       ///< k_bl, rad of hip amplitude per unit of bl
  /// Range normalisation: the running maximum of each sensor (the
  /// dissertation's choice, range_max <= 0) or a fixed maximum (range_max > 0,
  /// e.g. 900, Table 4.2's last row, which makes a 3 cm obstacle a 0.03-0.08
  /// error, below the threshold).
  double range_max = 0.0;
  double threshold = 0.1;         ///< detection threshold th (Eq. 3.21), normalised units
  int warmup_iterations = 30;     ///< phase iterations before detections count
  bool nearer_only = true;        ///< only nearer-than-expected errors are detections
  /// Share of the confidence beta kept when the gait changes (the library's
  /// default; 1: the dissertation, docs/departures.md).
  double kept_at_gait_change = hurdle::ConfidenceRate::Params{}.kept_at_gait_change;
  /// F of the Gaussian gain's step when the gait changes (the library's
  /// default; 0: none, the dissertation).
  double factor_at_gait_change = hurdle::GaussianGain::Params{}.factor_at_gait_change;
  double reflex_cooldown = 2.0;   ///< s
  /// alpha_stm of (3.28): with the free norm below, the first signal's w is
  /// g alpha_stm c x_stm, and each later one scales it by about 1 +- g alpha_stm x_stm
  double alpha_stm = 10.0;
  double stm_c = 0.1;             ///< c of (3.28): the step a zero weight takes (the library's default)
  /// floor and cap on a nonzero ||w_j|| (1 and 1: the dissertation's unit
  /// norm). Free (1e-3 to 4) so that the size of the learned change follows
  /// the graded signals of lift_off_learning (docs/learning.md §17).
  double min_weight_norm = 1e-3;
  double max_weight_norm = 4.0;
  double tau_bl = 0.2;            ///< tau_bl of (3.30), s (the library's default)
  double stm_time_scale = 1.0;    ///< T_s of (3.26), s (the library's default)
  double stm_tau_rise = 1.0;      ///< r of (3.26): tau_stm / T_s while the activation exceeds the memory
  /// Bound on k_bl bl, rad (infinite: none; hurdle::Controller::Params::max_stride_modulation):
  /// about a third of the Bioloid's 0.16 rad hip amplitude, which a free norm would otherwise exceed.
  double max_stride_modulation = 0.06;
  /// What arms the step-over reflex: "distance" (the simulator's true
  /// distance, the dissertation's), "detection" (the controller's own
  /// detections; the simulator passes no distance) or "both".
  std::string reflex_trigger = "distance";
  /// What bl follows: "phase" (Eq. 3.29) or "stride" (hurdle::Readout).
  std::string readout = "phase";
  /// hurdle::Controller::Params::forget_after_reflex: each approach is
  /// judged on its own, not on the previous trial's memory (docs/learning.md §17).
  bool forget_after_reflex = true;
  /// hurdle::Controller::Params::nominal_step_over.
  bool nominal_step_over = false;
  /// The sign a learning signal applies with: "touch" (Eq. 3.28) or "response" (hurdle::SignalSign).
  std::string signal_sign = "touch";
  /// How a signal changes the weights: "dissertation" (Eq. 3.28) or
  /// "projection" (hurdle::WeightUpdate), its step per unit of strength
  /// (bl) and its floor; its bound on a response is the one at which
  /// max_stride_modulation saturates, max_stride_modulation / k_bl. The
  /// step is the middle one of the screen (0.003, 0.006, 0.012; docs/learning.md §26).
  std::string weight_update = "dissertation";
  double response_step = 0.006;
  double projection_floor = 0.05;
  /// hurdle::Controller::Params::lift_off_learning, its target and
  /// tolerance (strides of the gait in effect: 0.66-0.90, where the clean
  /// windows of both robots under every modulation overlap, docs/learning.md
  /// §21, §25) and its largest strength, 2, which keeps
  /// 1 - g alpha_stm x_stm >= 0 for memories up to 0.05 (docs/learning.md §17).
  bool lift_off_learning = true;
  double lift_off_target = 0.78;
  double lift_off_tolerance = 0.12;
  /// hurdle::Controller::Params::lift_off_in_effective_strides: the one
  /// target serves both robots, whose clean windows move with the learned
  /// modulation in strides of the unmodulated gait (docs/learning.md §21).
  bool lift_off_in_effective_strides = true;
  double max_signal_strength = 2.0;
};

/// The enum value named `name` among `choices` (in the enum's order), or
/// std::invalid_argument naming the option and the valid names.
template <class Enum>
Enum choice_of(const std::string& name, const char* option, std::initializer_list<const char*> choices) {
  int k = 0;
  std::string valid;
  for (const char* c : choices) {
    if (name == c) return static_cast<Enum>(k);
    valid += (k++ ? ", " : "") + std::string(c);
  }
  throw std::invalid_argument("unknown " + std::string(option) + " '" + name + "' (" + valid + ")");
}

/// The example's response to a gait change, in the detection layers that have one.
template <class StageParams>
void set_gait_change(StageParams& p, const LearnerSettings& ls) {
  if constexpr (std::is_same_v<decltype(p.rate), hurdle::ConfidenceRate::Params>)
    p.rate.kept_at_gait_change = ls.kept_at_gait_change;
  if constexpr (std::is_same_v<decltype(p.gain), hurdle::GaussianGain::Params>)
    p.gain.factor_at_gait_change = ls.factor_at_gait_change;
}

/// Controller parameters for this robot.
template <class Ctrl>
typename Ctrl::Params controller_params(const GaitSettings& gait, const LearnerSettings& ls,
                                        const RangeParams& range, double reflex_k) {
  typename Ctrl::Params p;
  const int sensors = range.count;
  p.shape = hurdle::GridShape{sensors, ls.phases, ls.features};
  if (ls.range_max > 0) {
    p.raw.range_scaling = hurdle::StrideDivider::RangeScaling::configured_max;
    p.raw.range_max = hurdle::Vector::Constant(sensors, ls.range_max);
  } else {
    p.raw.range_scaling = hurdle::StrideDivider::RangeScaling::running_max;
  }
  p.detection.threshold = ls.threshold;
  p.detection.warmup_iterations = ls.warmup_iterations;
  p.detection.polarity = ls.nearer_only ? hurdle::Polarity::nearer : hurdle::Polarity::both;
  set_gait_change(p.detection, ls);
  p.cpg = cpg_params(gait);
  p.reflex = reflex_params(gait, reflex_k, ls.reflex_cooldown);
  p.reflex_ignores_modulation = gait.reflex_ignores_modulation;
  p.reflex_trigger = choice_of<hurdle::ReflexTrigger>(ls.reflex_trigger, "reflex trigger", {"distance", "detection", "both"});
  // The tracker's reach: ray i, at first_angle + i step from the vertical,
  // sees sin(angle) m ahead per m of range; the table's last row gives m per unit.
  const auto& t = range.lookup;
  const double metres_per_unit = (t.distance[3] - t.distance[2]) / (t.value[3] - t.value[2]);
  p.obstacle.reach.resize(sensors);
  for (int i = 0; i < sensors; ++i) {
    p.obstacle.reach(i) = std::sin((range.first_angle_deg + i * range.step_deg) * M_PI / 180) * metres_per_unit;
  }
  p.stride_gain = ls.stride_gain;
  p.map.alpha_stm = ls.alpha_stm;
  p.map.c = ls.stm_c;
  p.map.min_weight_norm = ls.min_weight_norm;
  p.map.max_weight_norm = ls.max_weight_norm;
  p.map.tau_bl = ls.tau_bl;
  p.map.stm_time_scale = ls.stm_time_scale;
  p.map.stm_tau_rise = ls.stm_tau_rise;
  p.map.readout = choice_of<hurdle::Readout>(ls.readout, "readout", {"phase", "stride"});
  p.forget_after_reflex = ls.forget_after_reflex;
  p.nominal_step_over = ls.nominal_step_over;
  p.map.signal_sign = choice_of<hurdle::SignalSign>(ls.signal_sign, "signal sign", {"touch", "response"});
  p.max_stride_modulation = ls.max_stride_modulation;
  p.map.weight_update = choice_of<hurdle::WeightUpdate>(ls.weight_update, "weight update", {"dissertation", "projection"});
  p.map.response_step = ls.response_step;
  p.map.projection_floor = ls.projection_floor;
  p.map.max_response = ls.stride_gain > 0 ? ls.max_stride_modulation / ls.stride_gain
                                          : std::numeric_limits<double>::infinity();
  p.lift_off_learning = ls.lift_off_learning;
  p.lift_off_target = ls.lift_off_target;
  p.lift_off_in_effective_strides = ls.lift_off_in_effective_strides;
  p.lift_off_tolerance = ls.lift_off_tolerance;
  p.max_signal_strength = ls.max_signal_strength;
  return p;
}

/// Drives hurdle::Controller from the corridor's sensor frames.
template <class Ctrl>
class ControllerBrain {
 public:
  explicit ControllerBrain(const typename Ctrl::Params& p)
      : c_(p),
        features_(hurdle::Vector::Zero(p.shape.features)),
        ranges_(hurdle::Vector::Zero(p.shape.sensors)),
        q_(hurdle::Vector::Zero(8)) {}

  void tick(const SensorFrame& s, double dt, std::array<double, 8>& q) {
    for (hurdle::Index k = 0; k < features_.size(); ++k) features_(k) = s.features[k];
    for (hurdle::Index k = 0; k < ranges_.size(); ++k) ranges_(k) = s.ranges[k];
    hurdle::TickInput in;
    in.dt = dt;
    // Under the detection trigger the robot is not told where the obstacle is.
    in.obstacle_distance = std::isfinite(s.obstacle_distance) && c_.params().reflex_trigger != hurdle::ReflexTrigger::detection
                               ? s.obstacle_distance
                               : std::numeric_limits<double>::quiet_NaN();
    in.stride_length = stride_;
    last_ = c_.tick(features_, ranges_, in, q_);
    if (last_.status != hurdle::TickStatus::ok) ++bad_status_;
    for (int k = 0; k < 8; ++k) q[k] = q_(k);
  }
  double stride_phase() const { return c_.cpg().stride_phase(); }
  bool in_swing(int leg) const { return c_.cpg().in_swing(leg); }
  bool learning_signal(int delta) { return c_.learning_signal(delta); }
  long signals_applied() const { return c_.learning_signals(); }
  double bl() const { return c_.map().output(); }
  bool reflex_active() const { return c_.reflex().active(); }
  void set_stride_reference(double L) { stride_ = L; }
  void set_paw_offset(double b) { (void)c_.obstacle_tracker().set_paw_offset(b); }
  void set_stride_profile(const std::array<double, 16>& f) {
    (void)c_.obstacle_tracker().set_stride_profile(Eigen::Map<const hurdle::Vector>(f.data(), 16));
  }
  double obstacle_estimate() const { return c_.obstacle_tracker().distance(); }

  const Ctrl& controller() const { return c_; }
  Ctrl& controller() { return c_; }
  const hurdle::TickResult& last_tick() const { return last_; }
  long bad_status() const { return bad_status_; }

 private:
  Ctrl c_;
  hurdle::Vector features_, ranges_, q_;
  hurdle::TickResult last_{};
  double stride_ = 0.07;
  long bad_status_ = 0;
};

}  // namespace quadruped
