// SPDX-License-Identifier: MIT
/// @file
/// Controller: the raw layer, detection stage, learning map, reflex and CPG composed into one real-time tick.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "hurdle/cpg/concept.hpp"
#include "hurdle/cpg/hopf_cpg.hpp"
#include "hurdle/cpg/reflex.hpp"
#include "hurdle/detail/finite.hpp"
#include "hurdle/detection.hpp"
#include "hurdle/learn/concept.hpp"
#include "hurdle/learn/stm_map.hpp"
#include "hurdle/novelty/gaussian_gain.hpp"
#include "hurdle/obstacle_tracker.hpp"
#include "hurdle/params.hpp"
#include "hurdle/predict/lms.hpp"
#include "hurdle/predict/rate.hpp"
#include "hurdle/raw/stride_divider.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// What arms the step-over reflex.
enum class ReflexTrigger {
  distance,   ///< the caller's paw-obstacle distance (the dissertation's)
  detection,  ///< the distance the robot's own detections give (ObstacleTracker, beyond)
  both,       ///< the caller's distance where it is known, else the detections'

};

/// Outcome of one tick.
enum class TickStatus {
  ok,
  rejected_sample,  ///< a non-finite feature or range: not learned from, counted; the CPG still ran
  bad_dt,           ///< dt <= 0, non-finite or > Params::max_dt: nothing advanced, set-points held
  bad_size,         ///< features, ranges or set-point vector of the wrong size: nothing advanced
  /// A finite range or feature outside Params' limits (or, with limits near
  /// DBL_MAX, one whose phase sum would overflow): not learned from, counted; the CPG still ran.
  out_of_range,
  /// A phase completed and the detection stage refused it (TickResult::detection
  /// says why): not learned from, counted in refused_phases(); the CPG still ran.
  refused_phase,
};

struct TickResult {
  TickStatus status = TickStatus::ok;
  bool phase_completed = false;  ///< a stride phase ended and the detection stage took it in
  /// The phase that ended this tick, taken in or refused; -1 if none ended.
  Index completed_phase = -1;
  /// The detection stage's answer for completed_phase (ok if none ended).
  DetectionStatus detection = DetectionStatus::ok;
};

/// Per-tick input besides the sensor vectors.
struct TickInput {
  Scalar dt = 1e-3;  ///< s, in (0, Params::max_dt]
  /// Stepping paw to the obstacle's near edge, m; NaN if unknown. Arms the
  /// reflex under ReflexTrigger::distance.
  Scalar obstacle_distance = std::numeric_limits<Scalar>::quiet_NaN();
  /// The usual stride length L, m; NaN uses Params::stride_length.
  Scalar stride_length = std::numeric_limits<Scalar>::quiet_NaN();
};

/// The whole mechanism for one robot:
///
///   every tick:  validate; raw layer <- (phase bin, features, ranges);
///                on a completed phase j: detection stage on r_j, then the
///                map's activation input of phase j <- |o_j|;
///                map integrated over dt; CPG hip amplitude += k_bl bl and
///                integrated over dt; reflex; set-points written
///   on demand:   learning_signal(+1 | -1)
/// (docs/data-flow.md).
///
/// The default policies are the dissertation's best configuration: LMS with
/// the confidence rate, Gaussian gain, STM map, Hopf CPG. Every policy is
/// checked at compile time against its concept. All memory is allocated in
/// the constructor; tick() is noexcept and never allocates.
namespace detail {
template <class T, class = void>
struct has_forget : std::false_type {};
template <class T>
struct has_forget<T, std::void_t<decltype(std::declval<T&>().forget())>>
    : std::bool_constant<noexcept(std::declval<T&>().forget())> {};
}  // namespace detail
/// A LearningMap that can clear its memories, noexcept (Params::forget_after_reflex).
template <class T>
inline constexpr bool has_forget_v = detail::has_forget<T>::value;
namespace detail {
template <class T, class = void>
struct has_graded_learn : std::false_type {};
template <class T>
struct has_graded_learn<T, std::void_t<decltype(std::declval<T&>().learn(int{}, Scalar{}))>>
    : std::bool_constant<noexcept(std::declval<T&>().learn(int{}, Scalar{}))> {};
/// A PatternGenerator with Params::hip_amplitude (an Eigen vector) and
/// period() (Params::lift_off_in_effective_strides).
template <class C, class = void>
struct has_hip_amplitude_and_period : std::false_type {};
template <class C>
struct has_hip_amplitude_and_period<
    C, std::void_t<decltype(std::declval<const typename C::Params&>().hip_amplitude.mean()),
                   decltype(std::declval<const C&>().period())>> : std::true_type {};
}  // namespace detail
/// A LearningMap that takes a signal's strength, noexcept (Params::lift_off_learning).
template <class T>
inline constexpr bool has_graded_learn_v = detail::has_graded_learn<T>::value;

template <class PredictorT = Lms, class RateT = ConfidenceRate, class GainT = GaussianGain, class MapT = StmMap,
          class CpgT = HopfCpg>
class Controller {
  static_assert(is_predictor_v<PredictorT>,
                "Controller: Predictor must model hurdle::Predictor (read hurdle/predict/concept.hpp)");
  static_assert(is_rate_schedule_v<RateT>,
                "Controller: Rate must model hurdle::RateSchedule (read hurdle/predict/rate_concept.hpp)");
  static_assert(is_gain_rule_v<GainT>, "Controller: Gain must model hurdle::GainRule (read hurdle/novelty/concept.hpp)");
  static_assert(is_learning_map_v<MapT>,
                "Controller: Map must model hurdle::LearningMap (read hurdle/learn/concept.hpp)");
  static_assert(is_pattern_generator_v<CpgT>,
                "Controller: Cpg must model hurdle::PatternGenerator (read hurdle/cpg/concept.hpp)");

 public:
  using Predictor = PredictorT;
  using Rate = RateT;
  using Gain = GainT;
  using Map = MapT;
  using Cpg = CpgT;
  using Detection = DetectionStage<Predictor, Rate, Gain>;

  static constexpr Index kJointCount = 2 * kLegCount;

  struct Params {
    GridShape shape{10, 16, 8};  ///< n_s x n_p cells, n_f features (Bioloid)
    StrideDivider::Params raw{};
    typename Detection::Params detection{};
    typename Map::Params map{};
    typename Cpg::Params cpg{};
    StepOverReflex::Params reflex{};
    ReflexTrigger reflex_trigger = ReflexTrigger::distance;
    /// The detection trigger's obstacle tracker; its `reach` (empty by
    /// default) says which sensors track and how far each sees.
    ObstacleTracker::Params obstacle{};
    /// bl is bounded by the STM magnitudes of an approach (~0.05, since
    /// each phase's weights have unit norm), so k_bl must be large for bl to
    /// move the paw by a fraction of a stride: 2 rad gives ~0.1 rad on a 0.3
    /// rad hip amplitude. Robot-specific; the dissertation's 200 is in its units.
    Scalar stride_gain = 2.0;
    /// A learned map whose weights may grow (StmMap::Params::max_weight_norm
    /// > 1) can otherwise ask for a hip amplitude the robot cannot walk with.
    Scalar max_stride_modulation = std::numeric_limits<Scalar>::infinity();
    /// true: while the reflex boosts the stepping leg's hip (its swing and
    /// StepOverReflex::Params::hip_hold), that leg's hip amplitude is
    /// A + k_rs whatever the stride modulation k_bl bl is: the reflex is a
    /// fixed motion and the modulation only shapes the approach. false (the
    /// dissertation's): A + k_bl bl + k_rs. Why true helps: a shortening
    /// learned on the approach is still active, through the STM, when the
    /// reflex fires and would shorten the step over by about as much as the
    /// learning moved the paw (the ODE example: ~1.5 cm of a 7 cm stride).
    bool reflex_ignores_modulation = false;
    /// true: the map forgets its activations and memories (Map::forget) on
    /// the tick a step-over ends (the reflex swing and its hip hold are
    /// over; the stepping paw's touches on the obstacle have come), so the
    /// memory of the obstacle just passed does not modulate what follows.
    /// false: the dissertation's, memories decay only (docs/learning.md §16).
    bool forget_after_reflex = false;
    /// true: from the reflex's lift-off until the step-over ends, k_bl bl
    /// is not applied, so every leg steps over with the nominal gait and the
    /// learned change shapes the approach only. false: the dissertation's,
    /// k_bl bl on every tick (docs/learning.md §19).
    bool nominal_step_over = false;
    /// true: every step-over is a lesson, not only a touch. The reflex's
    /// lift-off distance d (the one it armed from, in strides L) is
    /// compared with lift_off_target: beyond lift_off_tolerance of it, the
    /// lift-off itself is a signal. Every signal, touches included, then
    /// takes its sign from d (+1 if too far: lengthen; -1 if too near) and
    /// the strength min(|d - target| / tolerance, max_signal_strength): a
    /// touch says that the step failed, the lift-off says which way and by
    /// how much. false: the dissertation's, touches only, each with its
    /// own sign and strength 1 (docs/learning.md §17).
    bool lift_off_learning = false;
    /// true: lift_off_learning measures the lift-off distance in strides
    /// of the gait in effect, L (A + m) / A, m the stride modulation k_bl bl
    /// averaged over the last CPG period and A the mean nominal hip
    /// amplitude, instead of in strides L of the unmodulated gait: the
    /// reflex's clean window scales with the stride the learning itself
    /// lengthens or shortens (docs/learning.md §21). The obstacle tracker's
    /// odometry then walks that stride too. Needs a CPG whose
    /// Params have hip_amplitude and which has period() (HopfCpg).
    bool lift_off_in_effective_strides = false;
    Scalar lift_off_target = 0.77;
    Scalar lift_off_tolerance = 0.18;
    Scalar max_signal_strength = 4.0;
    Scalar stride_length = 0.07;
    Scalar max_dt = 0.05;
    /// The out-of-range rule: a tick with a finite range outside [min_range,
    /// max_range] or a feature with |x| > max_feature (raw units, before the
    /// raw layer's normalisation) is treated like a non-finite one: it never
    /// reaches the raw layer (so it cannot become a running maximum or enter
    /// an average) nor any learned state, and is counted. Rejected, not
    /// clamped: a clamped glitch would still be learned. The defaults only
    /// catch glitches; set the sensors' datasheet ranges.
    Scalar min_range = 0.0;
    Scalar max_range = 1e6;
    Scalar max_feature = 1e6;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"shape.sensors", "n_s", "range sensors", "", Bounds::at_least(1)}, p.shape.sensors);
      v(ParamInfo{"shape.phases", "n_p", "stride phases", "", Bounds::at_least(1)}, p.shape.phases);
      v(ParamInfo{"shape.features", "n_f", "proprioceptive features", "", Bounds::at_least(0)}, p.shape.features);
      detail::visit_nested(p.raw, "raw", v);
      detail::visit_nested(p.detection, "detection", v);
      const PolicyName map_name{Map::name};
      v(ParamInfo{"map", "", "the learning map", "", Bounds::any()}, map_name);
      detail::visit_nested(p.map, "map", v);
      const PolicyName cpg_name{Cpg::name};
      v(ParamInfo{"cpg", "", "the pattern generator", "", Bounds::any()}, cpg_name);
      detail::visit_nested(p.cpg, "cpg", v);
      detail::visit_nested(p.reflex, "reflex", v);
      v(ParamInfo{"reflex_trigger", "", "what arms the step-over reflex", "", Bounds::in(0, 2),
                  "distance|detection|both"},
        p.reflex_trigger);
      detail::visit_nested(p.obstacle, "obstacle", v);
      v(ParamInfo{"stride_gain", "k_bl", "hip-swing amplitude per unit of bl", "rad", Bounds::at_least(0)},
        p.stride_gain);
      v(ParamInfo{"max_stride_modulation", "", "k_bl bl is clamped to +-this (infinite: no clamp)", "rad",
                  Bounds::above(0).or_infinite()},
        p.max_stride_modulation);
      v(ParamInfo{"reflex_ignores_modulation", "", "the reflex swing's hip amplitude is A + k_rs whatever k_bl bl is",
                  "", Bounds::any()},
        p.reflex_ignores_modulation);
      v(ParamInfo{"forget_after_reflex", "", "the map forgets its memories when a step-over ends (swing and hold)", "",
                  Bounds::any()},
        p.forget_after_reflex);
      v(ParamInfo{"nominal_step_over", "", "no stride modulation from the reflex's lift-off until the step-over ends",
                  "", Bounds::any()},
        p.nominal_step_over);
      v(ParamInfo{"lift_off_learning", "", "each step-over's lift-off distance is a graded learning signal", "",
                  Bounds::any()},
        p.lift_off_learning);
      v(ParamInfo{"lift_off_in_effective_strides", "",
                  "lift-off distances in strides of the modulated gait, L (A + mean k_bl bl) / A", "", Bounds::any()},
        p.lift_off_in_effective_strides);
      v(ParamInfo{"lift_off_target", "", "the lift-off distance a step-over should have (lift_off_learning)", "L",
                  Bounds::above(0)},
        p.lift_off_target);
      v(ParamInfo{"lift_off_tolerance", "", "a lift-off this far from the target is a signal of strength 1", "L",
                  Bounds::above(0)},
        p.lift_off_tolerance);
      v(ParamInfo{"max_signal_strength", "", "the largest strength of a graded signal", "", Bounds::above(0)},
        p.max_signal_strength);
      v(ParamInfo{"stride_length", "L", "the usual stride length, when a tick gives none", "m", Bounds::above(0)},
        p.stride_length);
      v(ParamInfo{"max_dt", "", "the longest accepted tick", "s", Bounds::above_up_to(0, 1)}, p.max_dt);
      v(ParamInfo{"min_range", "", "ranges below are out of range, < max_range; ranges are distances", "sensor unit",
                  Bounds::at_least(0)},
        p.min_range);
      v(ParamInfo{"max_range", "", "ranges above are out of range", "sensor unit", Bounds::any().or_infinite()},
        p.max_range);
      v(ParamInfo{"max_feature", "", "features with |x| above are out of range", "feature unit", Bounds::above(0)},
        p.max_feature);
    }
  };

  explicit Controller(const Params& params)
      : params_(checked(params)),
        raw_(params.shape, params.raw),
        detection_(params.shape, params.detection),
        map_(params.shape, params.map),
        cpg_(params.cpg),
        reflex_(params.reflex),
        tracker_(params.shape.sensors, params.obstacle),
        nominal_amplitude_(nominal_hip_amplitude(params.cpg)) {
    targets_ = Vector::Zero(kJointCount);
    (void)detail::status_of([&] { return cpg_.joint_targets(targets_); });
  }

  /// One control tick (docs/data-flow.md). @param features the n_f
  /// proprioceptive values; @param ranges the n_s raw range readings;
  /// @param joint_targets out, 8 set-points [hip LF, RF, LH, RH, knee LF,
  /// RF, LH, RH], rad.
  [[nodiscard]] TickResult tick(ConstVectorView features, ConstVectorView ranges, const TickInput& in,
                                VectorView joint_targets) noexcept {
    TickResult result;
    // Validate once: sizes and dt refuse the tick; a bad sample is counted
    // here and kept from every learned state, the CPG still runs.
    if (features.size() != params_.shape.features || ranges.size() != params_.shape.sensors ||
        joint_targets.size() != kJointCount) {
      result.status = TickStatus::bad_size;
      return result;
    }
    if (!(in.dt > 0.0) || !(in.dt <= params_.max_dt)) {
      joint_targets = targets_;
      result.status = TickStatus::bad_dt;
      ++bad_ticks_;
      return result;
    }
    ++ticks_;
    result.status = classify(features, ranges);

    // Raw layer: the tick's stride phase bin, which the map integrates too.
    const Scalar phase = cpg_.stride_phase();
    const Index bin = raw_.bin_of(phase);
    const bool published = result.status == TickStatus::ok && raw_.take(bin, phase, features, ranges);
    if (result.status == TickStatus::ok && !published && raw_.last_status() != Status::ok) {
      // Values within the limits whose phase sum would overflow (limits near DBL_MAX).
      ++out_of_range_samples_;
      result.status = TickStatus::out_of_range;
    }
    const bool sample_ok = result.status == TickStatus::ok;
    if (published) {
      // Detection of the phase just completed, then the map's input |o_j| (Eq. 3.24).
      const Index j = raw_.completed_phase();
      result.completed_phase = j;
      result.detection = detection_.update(j, raw_.inputs(), raw_.ranges());
      if (result.detection == DetectionStatus::ok) {
        const auto o = detection_.phase_detections(j);
        // Cannot fail: j is the raw layer's, o has n_s finite values.
        (void)detail::status_of([&] { return map_.set_novelty(j, o); });
        (void)tracker_.phase_completed(o);  // cannot fail: o has n_s values
        result.phase_completed = true;
      } else {
        ++refused_phases_;
        result.status = TickStatus::refused_phase;
      }
    }
    // The tracker: this tick's ranges begin the next phase; L per stride walked.
    // A refusal (a sum that would overflow) leaves it as it was.
    const Scalar stride = std::isfinite(in.stride_length) ? in.stride_length : params_.stride_length;
    if (tracker_.enabled()) {
      if (sample_ok) (void)tracker_.take_ranges(ranges);
      // Odometry in the strides the gait walks now, under lift_off_in_effective_strides.
      const Scalar walked = effective_stride(stride);
      (void)tracker_.advance(phase, std::isfinite(walked) ? walked : stride);  // an L not > 0 is refused there
    }

    // None of the calls below can fail: the bin is in [0, n_p), dt in (0,
    // max_dt] with max_dt <= HopfCpg::kMaxDt, the modulation within
    // +-kMaxAngle (clamped), a boost within +-2 kMaxAngle (the reflex's
    // <= kMaxAngle, less the modulation) and targets_ of size 8.
    (void)detail::status_of([&] { return map_.integrate(bin, in.dt); });
    // CPG: k_bl bl on every leg's hip amplitude (Eq. 3.30).
    const Scalar modulation = params_.nominal_step_over && stepping_over() ? Scalar(0) : stride_modulation();
    (void)detail::status_of([&] { return cpg_.set_stride_modulation(modulation); });
    if (params_.lift_off_in_effective_strides) average_modulation(modulation, in.dt);
    (void)detail::status_of([&] { return cpg_.step(in.dt); });
    // Reflex, from the stepping leg's swing after this step; its boost
    // takes effect from the next step. Under reflex_ignores_modulation the
    // boost is given less this tick's modulation, which the next step adds
    // back: the boosted leg's amplitude is A + k_rs plus the modulation's
    // change over one tick. (The exact A + k_rs, through a per-leg
    // modulation, changes closed-loop outcomes beyond rounding; it waits.)
    const Scalar distance = reflex_distance(in.obstacle_distance);
    const bool was_stepping_over = stepping_over();
    const bool was_active = reflex_.active();
    const ReflexBoost boost = reflex_.update(in.dt, distance, stride, cpg_.in_swing(reflex_.leg()));
    if (reflex_.active() && !was_active) lifted_off(distance / effective_stride(stride));
    if constexpr (has_forget_v<Map>) {
      if (params_.forget_after_reflex && was_stepping_over && !stepping_over()) map_.forget();
    }
    const bool fixed_reflex = params_.reflex_ignores_modulation && boost.hip > 0;
    const Scalar hip_boost = fixed_reflex ? boost.hip - modulation : boost.hip;
    (void)detail::status_of([&] { return cpg_.set_leg_boost(reflex_.leg(), hip_boost, boost.knee); });
    // Set-points.
    (void)detail::status_of([&] { return cpg_.joint_targets(targets_); });
    joint_targets = targets_;
    return result;
  }

  /// Applies a learning signal to the map: +1 lengthen the stride (the back
  /// of the paw hit the obstacle), -1 shorten it (the front hit, or the paw
  /// touched down early in the reflex swing). Returns false if the map
  /// ignored it (cool-down, or delta not +-1).
  /// Under Params::lift_off_learning the signal has the sign and strength
  /// of the last step-over's lift-off error (delta and 1 if none is known;
  /// a lift-off exactly on target gives strength 0: the signal is ignored).
  bool learning_signal(int delta) noexcept {
    if (params_.lift_off_learning && lift_off_ >= 0 && (delta == 1 || delta == -1))
      delta = lift_off_ > params_.lift_off_target ? +1 : -1;
    return signal(delta, signal_strength());
  }

  /// The last reflex lift-off's distance to the obstacle, in strides L, as
  /// the trigger saw it; -1 if unknown (none yet, or no distance then).
  Scalar lift_off_distance() const noexcept { return lift_off_; }

  /// The stride phase bin the robot is in now, in [0, n_p).
  Index current_phase() const noexcept { return raw_.bin_of(cpg_.stride_phase()); }

  const Params& params() const noexcept { return params_; }
  const GridShape& shape() const noexcept { return params_.shape; }
  const StrideDivider& raw() const noexcept { return raw_; }
  const Detection& detection() const noexcept { return detection_; }
  const Map& map() const noexcept { return map_; }
  const Cpg& cpg() const noexcept { return cpg_; }
  /// For run-time amplitude changes; a gait change goes through set_gait().
  Cpg& cpg() noexcept { return cpg_; }
  /// Changes the CPG's gait (its set_gait) and, when the target gait is a
  /// new one, tells the detection stage (DetectionStage::gait_changed):
  /// its forward models were learned on the old gait. Only for a Cpg with
  /// set_gait and target_gait (HopfCpg).
  template <class C = Cpg>
  [[nodiscard]] auto set_gait(const Gait& gait) noexcept -> decltype(std::declval<C&>().set_gait(gait)) {
    const bool changed = cpg_.target_gait() != gait;
    const Status status = cpg_.set_gait(gait);
    if (status == Status::ok && changed) detection_.gait_changed();
    return status;
  }
  const StepOverReflex& reflex() const noexcept { return reflex_; }
  /// The detection trigger's estimate of the obstacle (distance() NaN if none).
  const ObstacleTracker& obstacle_tracker() const noexcept { return tracker_; }
  /// For a calibration after construction (ObstacleTracker::set_paw_offset).
  ObstacleTracker& obstacle_tracker() noexcept { return tracker_; }
  StepOverReflex& reflex() noexcept { return reflex_; }
  /// k_bl bl clamped to +-max_stride_modulation and to +-HopfCpg::kMaxAngle
  /// (100 rad, what the CPG accepts): the hip amplitude change applied now, rad.
  Scalar stride_modulation() const noexcept {
    const Scalar limit = std::min(params_.max_stride_modulation, HopfCpg::kMaxAngle);
    return std::clamp(params_.stride_gain * map_.output(), -limit, limit);
  }

  /// The first state member outside the range its layer keeps it in (for
  /// a state written through visit_state, e.g. loaded from a file), or
  /// nullptr.
  const char* invalid_state() const noexcept {
    if constexpr (has_invalid_state_v<Cpg>) {
      if (const char* bad = cpg_.invalid_state()) return bad;
    }
    if (const char* bad = reflex_.invalid_state()) return bad;
    return tracker_.invalid_state();
  }

  Index ticks() const noexcept { return ticks_; }
  Index rejected_samples() const noexcept { return rejected_samples_; }
  Index bad_ticks() const noexcept { return bad_ticks_; }
  /// Finite ticks refused by the out-of-range rule (Params::max_range etc.).
  Index out_of_range_samples() const noexcept { return out_of_range_samples_; }
  Index learning_signals() const noexcept { return learning_signals_; }
  /// Completed phases the detection stage refused (TickStatus::refused_phase).
  Index refused_phases() const noexcept { return refused_phases_; }

  /// Calls visit(name, member, rule) for the whole state, every part's
  /// members named "part.member" (docs/state-file.md).
  template <class Visitor>
  void visit_state(Visitor& visit) {
    visit_members(*this, visit);
  }
  template <class Visitor>
  void visit_state(Visitor& visit) const {
    visit_members(*this, visit);
  }

 private:
  template <class Self, class Visitor>
  static void visit_members(Self& self, Visitor& visit) {
    detail::visit_state_of(self.raw_, "raw", visit);
    detail::visit_state_of(self.detection_, "detection", visit);
    detail::visit_state_of(self.map_, "map", visit);
    detail::visit_state_of(self.cpg_, "cpg", visit);
    detail::visit_state_of(self.reflex_, "reflex", visit);
    detail::visit_state_of(self.tracker_, "obstacle", visit);
    visit("targets", self.targets_);
    visit("ticks", self.ticks_, StateRule::count);
    visit("rejected_samples", self.rejected_samples_, StateRule::count);
    visit("bad_ticks", self.bad_ticks_, StateRule::count);
    visit("learning_signals", self.learning_signals_, StateRule::count);
    visit("out_of_range_samples", self.out_of_range_samples_, StateRule::count);
    visit("refused_phases", self.refused_phases_, StateRule::count);
    visit("lift_off", self.lift_off_);
    visit("mean_modulation", self.mean_modulation_, HopfCpg::kSignedAngleRange);
  }

  static const Params& checked(const Params& p) {
    detail::check_shape(p.shape, "Controller");
    detail::check_own_params(p, "Controller");
    detail::require(p.min_range < p.max_range, "Controller", "min_range", "< max_range", p.min_range);
    // A feature the limits accept must normalise to a finite x, or every
    // phase would reach the detection stage non-finite and none complete.
    const Vector& scale = p.raw.feature_scale;
    const Vector& offset = p.raw.feature_offset;
    for (Index k = 0; k < scale.size(); ++k) {
      // A scale that is not normal, or an offset not finite, the raw layer names itself.
      if (!(scale(k) >= std::numeric_limits<Scalar>::min()) || (k < offset.size() && !std::isfinite(offset(k))))
        continue;
      const Scalar shift = k < offset.size() ? std::abs(offset(k)) : 0.0;
      detail::require(std::isfinite((p.max_feature + shift) / scale(k)), "Controller", "raw.feature_scale[k]",
                      "large enough that (max_feature + |feature_offset[k]|) / feature_scale[k] is finite",
                      scale(k));
    }
    detail::require(!p.forget_after_reflex || has_forget_v<Map>, "Controller", "forget_after_reflex",
                    "false for a map without forget()", 1);
    detail::require(!p.lift_off_learning || has_graded_learn_v<Map>, "Controller", "lift_off_learning",
                    "false for a map without learn(delta, strength)", 1);
    detail::require(!p.lift_off_in_effective_strides || nominal_hip_amplitude(p.cpg) > 0, "Controller",
                    "lift_off_in_effective_strides",
                    "false for a CPG without a positive Params::hip_amplitude and period()", 1);
    detail::require(p.reflex_trigger == ReflexTrigger::distance || p.obstacle.reach.size() == p.shape.sensors,
                    "Controller", "obstacle.reach.size()", "n_s under the detection and both triggers",
                    p.obstacle.reach.size());
    return p;
  }

  /// In the reflex swing or its hip hold.
  bool stepping_over() const noexcept { return reflex_.active() || reflex_.holding(); }

  /// strength is 1 unless lift_off_learning, which needs a graded map.
  bool signal(int delta, Scalar strength) noexcept {
    bool applied = false;
    if constexpr (has_graded_learn_v<Map>) {
      applied = map_.learn(delta, strength);
    } else {
      applied = map_.learn(delta);
    }
    if (applied) ++learning_signals_;
    return applied;
  }

  /// The mean nominal hip amplitude A of a CPG whose Params have
  /// hip_amplitude and which has period(); 0 for any other.
  static Scalar nominal_hip_amplitude(const typename Cpg::Params& p) noexcept {
    if constexpr (detail::has_hip_amplitude_and_period<Cpg>::value) {
      return p.hip_amplitude.mean();
    } else {
      (void)p;
      return 0;
    }
  }

  /// m-bar += (m - m-bar) min(dt / T, 1), T the CPG's period: the modulation
  /// over about the last stride.
  void average_modulation(Scalar modulation, Scalar dt) noexcept {
    if constexpr (detail::has_hip_amplitude_and_period<Cpg>::value) {
      mean_modulation_ += (modulation - mean_modulation_) * std::min(dt / cpg_.period(), Scalar(1));
    }
  }

  /// L, or under lift_off_in_effective_strides L (A + m-bar) / A (NaN where
  /// that is not > 0: the lift-off is then unknown).
  Scalar effective_stride(Scalar stride) const noexcept {
    if (!params_.lift_off_in_effective_strides) return stride;
    const Scalar factor = (nominal_amplitude_ + mean_modulation_) / nominal_amplitude_;
    return factor > 0 ? stride * factor : std::numeric_limits<Scalar>::quiet_NaN();
  }

  /// The reflex lifted off with the obstacle d strides ahead (NaN: unknown);
  /// under lift_off_learning, one off its target is a signal.
  void lifted_off(Scalar d) noexcept {
    lift_off_ = std::isfinite(d) && d >= 0 ? d : Scalar(-1);
    if (!params_.lift_off_learning || lift_off_ < 0) return;
    const Scalar error = lift_off_ - params_.lift_off_target;
    if (std::abs(error) > params_.lift_off_tolerance) (void)signal(error > 0 ? +1 : -1, signal_strength());
  }

  /// min(|d - target| / tolerance, max) for the last lift-off; 1 if unknown
  /// or not lift_off_learning.
  Scalar signal_strength() const noexcept {
    if (!params_.lift_off_learning || lift_off_ < 0) return 1;
    const Scalar g = std::abs(lift_off_ - params_.lift_off_target) / params_.lift_off_tolerance;
    return std::min(g, params_.max_signal_strength);
  }

  /// The distance the trigger arms the reflex from (NaN: unknown).
  Scalar reflex_distance(Scalar given) const noexcept {
    switch (params_.reflex_trigger) {
      case ReflexTrigger::distance:
        return given;
      case ReflexTrigger::detection:
        return tracker_.distance();
      case ReflexTrigger::both:
        break;
    }
    return std::isfinite(given) ? given : tracker_.distance();
  }

  /// ok, rejected_sample (a non-finite value, counted) or out_of_range (a
  /// finite value outside the limits of Params, counted).
  TickStatus classify(const ConstVectorView& features, const ConstVectorView& ranges) noexcept {
    if (!detail::all_finite(features) || !detail::all_finite(ranges)) {
      ++rejected_samples_;
      return TickStatus::rejected_sample;
    }
    const bool within = (ranges.array() >= params_.min_range).all() && (ranges.array() <= params_.max_range).all() &&
                        (features.array().abs() <= params_.max_feature).all();
    if (within) return TickStatus::ok;
    ++out_of_range_samples_;
    return TickStatus::out_of_range;
  }

  Params params_;
  StrideDivider raw_;
  Detection detection_;
  Map map_;
  Cpg cpg_;
  StepOverReflex reflex_;
  ObstacleTracker tracker_;
  Vector targets_;     // last set-points
  Index ticks_ = 0;
  Index rejected_samples_ = 0;
  Index bad_ticks_ = 0;
  Index learning_signals_ = 0;
  Index out_of_range_samples_ = 0;
  Index refused_phases_ = 0;
  Scalar lift_off_ = -1;  // strides L; -1: unknown
  Scalar mean_modulation_ = 0;  // rad, k_bl bl over about the last CPG period (lift_off_in_effective_strides)
  Scalar nominal_amplitude_;    // A of effective_stride(), from params_.cpg: derived, not state
};

}  // namespace hurdle
