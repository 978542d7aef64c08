// SPDX-License-Identifier: MIT
/// @file
/// HopfCpg: the oscillator network's state, its RK4 sub-steps, the parameter filters and setters, the joint set-points (docs/cpg.md).
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "hurdle/cpg/concept.hpp"
#include "hurdle/cpg/detail/rk4.hpp"
#include "hurdle/cpg/gait.hpp"
#include "hurdle/cpg/hopf_network.hpp"
#include "hurdle/params.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Central pattern generator of four normalised Hopf oscillators, one per leg
/// (LF = 0, RF = 1, LH = 2, RH = 3); models hurdle::PatternGenerator.
///
/// Per leg i with state q_i = (x_i, z_i), r_i² = x_i² + z_i² (docs/cpg.md,
/// the CPG of the dissertation's reference [22]):
///
///     ẋ_i = α (μ − r_i²) x_i − ω_i z_i + k Σ_{j≠i} [cos θ_ij x_j − sin θ_ij z_j]
///     ż_i = α (μ − r_i²) z_i + ω_i x_i + k Σ_{j≠i} [sin θ_ij x_j + cos θ_ij z_j]
///     ω_i = ω_st σ(b z_i) + ω_sw σ(−b z_i),   σ(u) = 1 / (1 + e^{−u})
///     ω_sw = π / ((1 − β_d) T),   ω_st = π / (β_d T)
///
/// - **z_i > 0 is stance, z_i < 0 is swing.** The oscillator turns
///   counter-clockwise in (x, z): touchdown is at angle 0 (x = 1), stance
///   sweeps x from +1 to −1 and swing brings it back.
/// - Leg design phases: ψ_LF = 0, ψ_RF = 0.5, ψ_LH = φ, ψ_RH = φ + 0.5
///   (mod 1). With WalkSequence::kLateral leg i touches down ψ_i T after the
///   left fore (θ_ij = −2π(ψ_i − ψ_j)); with kDiagonal ψ_i T before it
///   (θ_ij = +2π(ψ_i − ψ_j)). The default CouplingForm::kPhaseConsistent
///   applies these lags in stride time rather than in angle, so that the
///   coupling vanishes on the designed pattern (see CouplingForm); with
///   kConstantAngle (the equations above) the walk and the trot still lock
///   to the exact lags, because their networks are symmetric under a shift
///   of a quarter (half) stride, but the stride timing is distorted.
/// - Defaults and what they give (measured by tests/test_cpg.cpp, T = 1 s):
///   stance share = β_d and period = T within 0.05 %, lags within 0.001 of a
///   stride, for walk, slow walk, trot and a (0.6, 0.3) gait; a scrambled
///   start locks within about 15 s (k = 0.2; larger k locks faster).
/// - Joint set-points (rad), A and O filtered as below:
///       q_hip,i  = O_hip,i  + s_i A_hip,i  x_i           (s_i = hip_sign, ±1)
///       q_knee,i = O_knee,i + A_knee,i f(−z_i)
///   f is max(0, ·) with a quadratic blend of width knee_smoothing near 0
///   (C¹, exactly 0 in stance, f(1) = 1), so the knee flexes only in swing.
///   With s_i = +1 and positive hip angles forward, stance sweeps the leg
///   backwards (from O + A to O − A).
/// - Integration: classical RK4, with dt split into ⌈dt / max_substep⌉ equal
///   sub-steps, so the trajectory (and the period) is the same for any
///   controller rate; 0.5, 1, 5 and 32 ms give the same period to 0.05 %.
/// - No set-point jumps. The state is integrated, so gait and amplitude
///   changes never move it; what they change is filtered by first-order
///   low-passes (exact discretisation, factor a = 1 − e^{−dt/τ} per tick):
///   amplitudes and offsets with τ_a = amplitude_time_constant, period, duty
///   factor and phase relation with τ_g = gait_time_constant (φ along the
///   shorter arc of the circle). Hence, per tick of length dt, every set-point
///   moves by at most
///       |Δq| ≤ dt · ( A · v_max + (|A* − A| r_max + |O* − O|) / τ_a )
///   where A* and O* are the targets, r_max ≈ 1 the largest radius and
///   v_max ≤ r_max (ω_sw + (N − 1) k) + α |μ − r²| r the oscillator speed
///   (≈ ω_sw + 3k on the limit cycle, ω_sw of the faster gait during a switch).
/// - Nothing in step() or joint_targets() allocates: all state is fixed-size.
class HopfCpg {
 public:
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;

  static constexpr const char* name = "HopfCpg";
  /// Largest |amplitude|, |offset| and |modulation| (rad) a parameter or
  /// setter may give, and twice it for a boost: no joint swings through 16
  /// turns, and with |x|, |z| <= 10 every set-point stays finite
  /// (|q| <= 100 + 400 * 10), so finite inputs never give a non-finite q.
  static constexpr Scalar kMaxAngle = 100.0;
  /// Largest |x| and |z| a loaded state may hold: the limit cycle has radius
  /// sqrt(mu) <= 1, and far outside it the radial term x (mu - r^2) makes
  /// the RK4 sub-step diverge.
  static constexpr Scalar kMaxLoadedRadius = 10.0;
  /// The ranges, written once for the parameters, the setters and the rules
  /// a loaded state is checked against (visit_state).
  static constexpr Bounds kPeriodRange = Bounds::above(0);
  static constexpr Bounds kAmplitudeRange = Bounds::in(0, kMaxAngle);           ///< a base amplitude
  static constexpr Bounds kSignedAngleRange = Bounds::in(-kMaxAngle, kMaxAngle);  ///< an offset, the modulation
  static constexpr Bounds kBoostRange = Bounds::in(-2 * kMaxAngle, 2 * kMaxAngle);
  /// An amplitude in effect filters towards base + boost + modulation.
  static constexpr Bounds kAmplitudeInEffectRange = Bounds::in(0, 4 * kMaxAngle);
  static constexpr Bounds kLoadedRadiusRange = Bounds::in(-kMaxLoadedRadius, kMaxLoadedRadius);

  /// Configuration (visit_params says what each field is).
  struct Params {
    Scalar period = 1.0;
    Gait gait = Gait::walk();
    WalkSequence sequence = WalkSequence::kLateral;
    Scalar alpha = 5.0;
    /// With kPhaseConsistent the coupling vanishes on the designed pattern,
    /// so a larger k costs little: k = 1 re-locks after a walk/trot switch
    /// in 2–3 s instead of 5–7 s, with the walk's stance share 0.7492
    /// instead of 0.7499.
    Scalar coupling = 0.2;
    Scalar logistic_slope = 50.0;
    RadiusCompensation radius_compensation = RadiusCompensation::kTangentialCoupling;
    FrequencySwitch frequency_switch = FrequencySwitch::kTimeExact;
    CouplingForm coupling_form = CouplingForm::kPhaseConsistent;
    Scalar max_substep = 1e-3;
    Scalar amplitude_time_constant = 0.05;
    Scalar gait_time_constant = 0.5;
    Scalar knee_smoothing = 0.05;
    Index reference_leg = kRightFore;
    Vector4 hip_amplitude = Vector4::Constant(0.3);
    Vector4 hip_offset = Vector4::Zero();
    Vector4 knee_amplitude = Vector4::Constant(0.5);
    Vector4 knee_offset = Vector4::Zero();
    Vector4 hip_sign = Vector4::Ones();

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"period", "T", "the stride period", "s", kPeriodRange}, p.period);
      detail::visit_nested(p.gait, "gait", v);
      v(ParamInfo{"sequence", "", "the order in which the paws touch down", "", Bounds::in(0, 1), "lateral|diagonal"},
        p.sequence);
      v(ParamInfo{"alpha", "alpha", "radial convergence rate", "1/s", Bounds::above(0)}, p.alpha);
      v(ParamInfo{"coupling", "k", "coupling strength, < alpha / 3", "1/s", Bounds::at_least(0)}, p.coupling);
      v(ParamInfo{"logistic_slope", "b", "sharpness of the frequency switch (50-100 usual)", "", Bounds::in(1, 1000)},
        p.logistic_slope);
      v(ParamInfo{"radius_compensation", "", "how the radius inflation of phase locking is removed", "",
                  Bounds::in(0, 2), "none|shifted_limit|tangential_coupling"},
        p.radius_compensation);
      v(ParamInfo{"frequency_switch", "", "how omega moves between stance and swing", "", Bounds::in(0, 1),
                  "arithmetic|time_exact"},
        p.frequency_switch);
      v(ParamInfo{"coupling_form", "", "what the coupling pulls each oscillator toward", "", Bounds::in(0, 1),
                  "constant_angle|phase_consistent"},
        p.coupling_form);
      v(ParamInfo{"max_substep", "", "the longest RK4 sub-step, <= period / 20", "s", Bounds::at_least(1e-6)},
        p.max_substep);
      v(ParamInfo{"amplitude_time_constant", "tau_a", "low-pass of amplitudes and offsets", "s", Bounds::above(0)},
        p.amplitude_time_constant);
      v(ParamInfo{"gait_time_constant", "tau_g", "low-pass of the period, duty factor and phase relation", "s",
                  Bounds::above(0)},
        p.gait_time_constant);
      v(ParamInfo{"knee_smoothing", "", "width of the knee's blend near touchdown and lift-off", "z",
                  Bounds::in(0, 0.5)},
        p.knee_smoothing);
      v(ParamInfo{"reference_leg", "", "the leg whose stride stride_phase() reports", "", Bounds::from_below(0, 4)},
        p.reference_leg);
      v(ParamInfo{"hip_amplitude", "A_hip", "hip-swing amplitude per leg", "rad", kAmplitudeRange},
        p.hip_amplitude);
      v(ParamInfo{"hip_offset", "O_hip", "hip offset per leg", "rad", kSignedAngleRange},
        p.hip_offset);
      v(ParamInfo{"knee_amplitude", "A_knee", "knee amplitude per leg", "rad", kAmplitudeRange},
        p.knee_amplitude);
      v(ParamInfo{"knee_offset", "O_knee", "knee offset per leg", "rad", kSignedAngleRange},
        p.knee_offset);
      v(ParamInfo{"hip_sign", "s", "+1 or -1 per leg, so that stance sweeps backwards", "", Bounds::in(-1, 1)},
        p.hip_sign);
    }
  };

  /// Throws ConfigError naming the parameter and its bound.
  explicit HopfCpg(const Params& params) : p_(params), network_(options(params)) {
    const char* where = name;
    detail::check_params(p_, where);
    detail::require(p_.coupling * (kLegCount - 1) < p_.alpha, where, "coupling (k)", "in [0, alpha/3)", p_.coupling);
    // The floor bounds the sub-steps of a tick: ceil(dt / max_substep) <= 10^6 for dt <= 1 s.
    detail::require(p_.max_substep <= p_.period / 20, where, "max_substep", "in [1e-6, period/20] s", p_.max_substep);
    // Near the limit cycle the radial dynamics decay at rate 2 alpha; explicit
    // RK4 diverges for a step beyond ~2.8 / (2 alpha). 0.5 keeps a wide margin.
    detail::require(p_.alpha * p_.max_substep <= 0.5, where, "alpha * max_substep", "<= 0.5 (RK4 stability)",
                    p_.alpha * p_.max_substep);
    for (Index i = 0; i < kLegCount; ++i) {
      detail::require(p_.hip_sign(i) == 1 || p_.hip_sign(i) == -1, where, "hip_sign[i]", "+1 or -1", p_.hip_sign(i));
    }
    detail::require(resolvable(p_.gait.duty_factor, p_.period), where, "gait.duty_factor",
                    "far enough from 0 and 1 that both rates are positive and max_substep resolves the faster "
                    "(<= 1 rad per sub-step)",
                    p_.gait.duty_factor);
    reset();
  }

  /// Puts the oscillators on the designed phase pattern (left fore at
  /// touchdown), clears modulation and boosts and sets every filter to its target.
  void reset() noexcept {
    period_ = p_.period;
    duty_ = p_.gait.duty_factor;
    phase_relation_ = p_.gait.phase_relation;
    period_target_ = period_;
    gait_target_ = p_.gait;
    hip_base_ = p_.hip_amplitude;
    knee_base_ = p_.knee_amplitude;
    hip_offset_target_ = p_.hip_offset;
    knee_offset_target_ = p_.knee_offset;
    modulation_ = 0;
    hip_boost_.setZero();
    knee_boost_.setZero();
    hip_amp_ = hip_base_;
    knee_amp_ = knee_base_;
    hip_off_ = hip_offset_target_;
    knee_off_ = knee_offset_target_;
    network_.set_phase_relation(phase_relation_);
    (void)network_.set_timing(duty_, period_);
    for (Index i = 0; i < kLegCount; ++i) {
      const Scalar angle = HopfNetwork::angle_of_phase(HopfNetwork::wrap01(-network_.lag()(i)), duty_);
      x_(i) = std::cos(angle);
      z_(i) = std::sin(angle);
    }
    time_ = 0;
  }

  /// Longest dt step() takes, s: with max_substep >= 1e-6 a tick is at most
  /// 10^6 sub-steps, so no dt can make step() hang or overflow the count.
  static constexpr Scalar kMaxDt = 1.0;

  /// Integrates the network by dt (s) with RK4 sub-steps of at most
  /// max_substep, after advancing the parameter filters by dt. dt is a
  /// controller tick: the cost is ⌈dt / max_substep⌉ sub-steps.
  /// @return bad_dt, doing nothing, unless 0 < dt <= kMaxDt; else ok.
  [[nodiscard]] Status step(Scalar dt) noexcept {
    if (!(dt > 0) || !(dt <= kMaxDt)) return Status::bad_dt;
    advance_filters(dt);
    (void)network_.set_timing(duty_, period_);  // the filters keep the rates positive
    HopfNetwork::State q;
    q << x_, z_;
    for (long m = 0; m < substeps_; ++m) detail::rk4_step(network_, q, substep_);
    x_ = q.col(0);
    z_ = q.col(1);
    time_ += dt;
    return Status::ok;
  }

  /// Time-uniform fraction of the reference leg's stride (Params::reference_leg,
  /// right fore by default) in [0, 1); 0 at its touchdown, β_d at its lift-off.
  /// The oscillator angle is mapped piecewise linearly, stance half-turn onto
  /// [0, β_d) and swing half-turn onto [β_d, 1), which is exact in time when
  /// the logistic switch is sharp (b → ∞) and the leg is locked; with the
  /// defaults (b = 50) it departs from elapsed time / T by at most 0.002
  /// (kConstantAngle coupling: 0.023 in the walk).
  Scalar stride_phase() const noexcept { return leg_phase(p_.reference_leg); }

  /// The same time-uniform stride fraction for any leg, in [0, 1); NaN for
  /// a leg outside [0, 4).
  Scalar leg_phase(Index leg) const noexcept {
    if (leg < 0 || leg >= kLegCount) return std::numeric_limits<Scalar>::quiet_NaN();
    return HopfNetwork::phase_of(x_(leg), z_(leg), duty_);
  }

  /// True while the leg is in swing (z < 0); false for a leg outside [0, 4).
  bool in_swing(Index leg) const noexcept { return leg >= 0 && leg < kLegCount && z_(leg) < 0; }

  /// q = [hip_LF, hip_RF, hip_LH, hip_RH, knee_LF, ..., knee_RH], rad.
  /// @return bad_size, writing nothing, unless q.size() == 8; else ok.
  [[nodiscard]] Status joint_targets(VectorView q) const noexcept {
    if (q.size() != 2 * kLegCount) return Status::bad_size;
    for (Index i = 0; i < kLegCount; ++i) {
      q(i) = hip_off_(i) + p_.hip_sign(i) * hip_amp_(i) * x_(i);
      q(kLegCount + i) = knee_off_(i) + knee_amp_(i) * knee_shape(-z_(i));
    }
    return Status::ok;
  }

  /// Adds a (rad) to the hip-swing amplitude of every leg (k_bl · bl); filtered with τ_a.
  /// @return bad_value, keeping the previous one, unless |a| <= kMaxAngle.
  [[nodiscard]] Status set_stride_modulation(Scalar a) noexcept {
    if (!kSignedAngleRange.contains(a)) return Status::bad_value;
    modulation_ = a;
    return Status::ok;
  }

  /// Extra hip-swing and knee amplitude (rad) of one leg (the step-over
  /// reflex); replaces the previous boost of that leg; filtered with τ_a.
  /// @return bad_phase for a leg outside [0, 4), bad_value for an amplitude
  ///         not within +-2 kMaxAngle, changing nothing; else ok.
  [[nodiscard]] Status set_leg_boost(Index leg, Scalar hip, Scalar knee) noexcept {
    if (leg < 0 || leg >= kLegCount) return Status::bad_phase;
    if (!kBoostRange.contains(hip) || !kBoostRange.contains(knee)) return Status::bad_value;
    hip_boost_(leg) = hip;
    knee_boost_(leg) = knee;
    return Status::ok;
  }

  /// Base hip and knee amplitudes of one leg (rad, in [0, kMaxAngle]);
  /// bad_phase for a leg outside [0, 4), bad_value for an amplitude outside,
  /// and no change.
  [[nodiscard]] Status set_amplitudes(Index leg, Scalar hip, Scalar knee) noexcept {
    if (leg < 0 || leg >= kLegCount) return Status::bad_phase;
    if (!kAmplitudeRange.contains(hip) || !kAmplitudeRange.contains(knee)) return Status::bad_value;
    hip_base_(leg) = hip;
    knee_base_(leg) = knee;
    return Status::ok;
  }

  /// Hip and knee offsets of one leg (rad, within +-kMaxAngle); bad_phase
  /// for a leg outside [0, 4), bad_value for an offset outside, and no change.
  [[nodiscard]] Status set_offsets(Index leg, Scalar hip, Scalar knee) noexcept {
    if (leg < 0 || leg >= kLegCount) return Status::bad_phase;
    if (!kSignedAngleRange.contains(hip) || !kSignedAngleRange.contains(knee)) return Status::bad_value;
    hip_offset_target_(leg) = hip;
    knee_offset_target_(leg) = knee;
    return Status::ok;
  }

  /// Switches gait at run time; β_d and φ move to it with τ_g. bad_value
  /// (and no change) if the gait is invalid.
  [[nodiscard]] Status set_gait(const Gait& gait) noexcept {
    if (!gait.valid() || !resolvable(gait.duty_factor, period_target_)) return Status::bad_value;
    gait_target_ = gait;
    return Status::ok;
  }

  /// Changes the stride period T (s, > 0) at run time, filtered with τ_g.
  /// bad_value (and no change) if invalid, if it would make max_substep
  /// exceed T/20, or if the target gait's rates would not be positive at T
  /// (a duty factor at the edge set_gait allows, where rounding decides the
  /// sign) or too fast for the sub-step (resolvable()).
  [[nodiscard]] Status set_period(Scalar period) noexcept {
    if (!(period > 0) || !std::isfinite(period) || p_.max_substep > period / 20 ||
        !resolvable(gait_target_.duty_factor, period))
      return Status::bad_value;
    period_target_ = period;
    return Status::ok;
  }

  /// The first state member that breaks a rule tying it to others (as the
  /// controller's visit_state names it), or nullptr. Each member's own range
  /// is its visit_state rule, which a loaded file is checked against first;
  /// hurdle::state_rule_break checks both.
  const char* invalid_state() const noexcept {
    if (!(p_.max_substep <= period_ / 20)) return "cpg.period (>= 20 max_substep)";
    if (!(p_.max_substep <= period_target_ / 20)) return "cpg.period_target (>= 20 max_substep)";
    if (!resolvable(duty_, period_)) return "cpg.duty_factor (rates > 0, resolved by the sub-step, at the period)";
    if (!resolvable(gait_target_.duty_factor, period_target_))
      return "cpg.duty_factor_target (rates > 0, resolved by the sub-step, at the target period)";
    return nullptr;
  }

  /// Largest angle (rad) an oscillator may turn in one RK4 sub-step. RK4
  /// keeps a rotation bounded up to 2 sqrt 2 ~ 2.83 rad per step; stepping
  /// 10 s of every (duty factor, period) on a grid from 0.01 to 0.99 and
  /// 0.02 to 2 s stayed finite up to 2.9 rad and went NaN from 3.7. 1 rad
  /// leaves a margin of 2.8 and still resolves the faster half-cycle in
  /// >= pi sub-steps; the walk at T = 20 max_substep turns 0.64 rad.
  static constexpr Scalar kMaxTurnPerSubstep = 1.0;

  /// True if duty factor and period give finite positive rates whose
  /// fastest speed the sub-step resolves (kMaxTurnPerSubstep).
  bool resolvable(Scalar duty, Scalar period) const noexcept {
    Scalar st = 0;
    Scalar sw = 0;
    return network_.rates(duty, period, st, sw) &&
           network_.fastest_speed(st, sw) * p_.max_substep <= kMaxTurnPerSubstep;
  }

  /// Calls v(name, member) for the oscillator state and every filtered parameter.
  template <class V>
  void visit_state(V&& v) {
    visit_impl(*this, v);
    network_.set_phase_relation(phase_relation_);  // the coupling follows phi, which a visitor may load
  }
  template <class V>
  void visit_state(V&& v) const {
    visit_impl(*this, v);
  }

  const Params& params() const noexcept { return p_; }
  /// Gait currently in effect (filtered), and the one it is moving to.
  Gait gait() const noexcept { return {duty_, phase_relation_}; }
  const Gait& target_gait() const noexcept { return gait_target_; }
  Scalar period() const noexcept { return period_; }
  /// Oscillator states x_i and z_i (z > 0 stance).
  const Vector4& x() const noexcept { return x_; }
  const Vector4& z() const noexcept { return z_; }
  /// Filtered amplitudes in effect (base + modulation + boost, clamped at 0), rad.
  const Vector4& hip_amplitude() const noexcept { return hip_amp_; }
  const Vector4& knee_amplitude() const noexcept { return knee_amp_; }
  /// Designed touchdown delay of each leg behind the left fore, fraction of a
  /// stride in [0, 1), for the gait currently in effect.
  const Vector4& touchdown_lag() const noexcept { return network_.lag(); }
  /// The right-hand side for the gait in effect.
  const HopfNetwork& network() const noexcept { return network_; }
  /// Time integrated since construction or reset(), s.
  Scalar time() const noexcept { return time_; }

 private:
  static HopfNetwork::Options options(const Params& p) noexcept {
    HopfNetwork::Options o;
    o.alpha = p.alpha;
    o.coupling = p.coupling;
    o.logistic_slope = p.logistic_slope;
    o.sequence = p.sequence;
    o.radius_compensation = p.radius_compensation;
    o.frequency_switch = p.frequency_switch;
    o.coupling_form = p.coupling_form;
    return o;
  }

  template <class Self, class V>
  static void visit_impl(Self& self, V& v) {
    v("x", self.x_, kLoadedRadiusRange);
    v("z", self.z_, kLoadedRadiusRange);
    v("time", self.time_, StateRule::non_negative);
    v("period", self.period_, kPeriodRange);
    v("duty_factor", self.duty_, Gait::kDutyFactorRange);
    v("phase_relation", self.phase_relation_, Gait::kPhaseRelationRange);
    v("hip_amplitude", self.hip_amp_, kAmplitudeInEffectRange);
    v("knee_amplitude", self.knee_amp_, kAmplitudeInEffectRange);
    v("hip_offset", self.hip_off_, kSignedAngleRange);
    v("knee_offset", self.knee_off_, kSignedAngleRange);
    // Targets and inputs, so that a saved and reloaded CPG continues exactly
    // as the original would (hurdle/io); the coupling is derived from phi.
    v("period_target", self.period_target_, kPeriodRange);
    v("duty_factor_target", self.gait_target_.duty_factor, Gait::kDutyFactorRange);
    v("phase_relation_target", self.gait_target_.phase_relation, Gait::kPhaseRelationRange);
    v("hip_base", self.hip_base_, kAmplitudeRange);
    v("knee_base", self.knee_base_, kAmplitudeRange);
    v("hip_offset_target", self.hip_offset_target_, kSignedAngleRange);
    v("knee_offset_target", self.knee_offset_target_, kSignedAngleRange);
    v("modulation", self.modulation_, kSignedAngleRange);
    v("hip_boost", self.hip_boost_, kBoostRange);
    v("knee_boost", self.knee_boost_, kBoostRange);
  }

  /// f(u): 0 for u <= 0, u²/(2w) up to w, then u − w/2, scaled so f(1) = 1.
  Scalar knee_shape(Scalar u) const noexcept {
    const Scalar w = p_.knee_smoothing;
    if (u <= 0) return 0;
    if (w == 0) return u;
    const Scalar f = u < w ? u * u / (2 * w) : u - w / 2;
    return f / (1 - w / 2);
  }

  /// The filter factors and the sub-step split of a tick of dt, computed
  /// again only when dt changes (a fixed-rate controller: once).
  void cache_tick(Scalar dt) noexcept {
    cached_dt_ = dt;
    amplitude_factor_ = 1 - std::exp(-dt / p_.amplitude_time_constant);
    gait_factor_ = 1 - std::exp(-dt / p_.gait_time_constant);
    substeps_ = static_cast<long>(std::ceil(dt / p_.max_substep));
    substep_ = dt / static_cast<Scalar>(substeps_);
  }

  void advance_filters(Scalar dt) noexcept {
    if (dt != cached_dt_) cache_tick(dt);
    const Scalar aa = amplitude_factor_;
    const Scalar ag = gait_factor_;
    const Vector4 hip_target = (hip_base_ + hip_boost_).array() + modulation_;
    hip_amp_ += aa * (hip_target.cwiseMax(0) - hip_amp_);
    knee_amp_ += aa * ((knee_base_ + knee_boost_).cwiseMax(0) - knee_amp_);
    hip_off_ += aa * (hip_offset_target_ - hip_off_);
    knee_off_ += aa * (knee_offset_target_ - knee_off_);
    period_ += ag * (period_target_ - period_);
    duty_ += ag * (gait_target_.duty_factor - duty_);
    if (phase_relation_ != gait_target_.phase_relation) {
      Scalar d = gait_target_.phase_relation - phase_relation_;
      d -= std::floor(d + 0.5);  // shorter arc, in [-0.5, 0.5)
      // Snap once the remainder is below rounding so θ_ij stops being recomputed.
      phase_relation_ =
          std::abs(d) < 1e-12 ? gait_target_.phase_relation : HopfNetwork::wrap01(phase_relation_ + ag * d);
      network_.set_phase_relation(phase_relation_);
    }
  }

  Params p_;
  // Oscillator state (docs/cpg.md): z > 0 stance.
  Vector4 x_ = Vector4::Zero();
  Vector4 z_ = Vector4::Zero();
  Scalar time_ = 0;
  // Parameters in effect (filtered) and their targets.
  Scalar period_ = 1;
  Scalar duty_ = 0.75;
  Scalar phase_relation_ = 0.75;
  Scalar period_target_ = 1;
  Gait gait_target_{};
  Vector4 hip_base_ = Vector4::Zero();
  Vector4 knee_base_ = Vector4::Zero();
  Vector4 hip_offset_target_ = Vector4::Zero();
  Vector4 knee_offset_target_ = Vector4::Zero();
  Scalar modulation_ = 0;
  Vector4 hip_boost_ = Vector4::Zero();
  Vector4 knee_boost_ = Vector4::Zero();
  Vector4 hip_amp_ = Vector4::Zero();
  Vector4 knee_amp_ = Vector4::Zero();
  Vector4 hip_off_ = Vector4::Zero();
  Vector4 knee_off_ = Vector4::Zero();
  HopfNetwork network_;  // the right-hand side for the gait in effect
  // Workspace derived from the last dt (cache_tick), not state: not visited.
  Scalar cached_dt_ = 0;
  Scalar amplitude_factor_ = 0;
  Scalar gait_factor_ = 0;
  long substeps_ = 1;
  Scalar substep_ = 0;
};

static_assert(is_pattern_generator_v<HopfCpg>, "HopfCpg must model PatternGenerator: see hurdle/cpg/concept.hpp");

}  // namespace hurdle
