// SPDX-License-Identifier: MIT
/// @file
/// The right-hand side of the CPG's network of four Hopf oscillators (docs/cpg.md), a system for detail::rk4_step.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>

#include "hurdle/cpg/concept.hpp"
#include "hurdle/cpg/detail/small_angle.hpp"
#include "hurdle/detail/finite.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Order in which the four paws touch down in a walk; the sign of the
/// coupling angles θ_ij picks it (docs/cpg.md).
enum class WalkSequence {
  /// Leg i touches down ψ_i of a stride after the left fore: with the walk's
  /// φ = 0.75 the order is LF, RH, RF, LH (a hind leg is followed by its
  /// ipsilateral fore leg), the sequence of most walking mammals. The hind
  /// leg lags its fore leg by exactly φ, the usual meaning of "phase relation".
  kLateral,
  /// Leg i touches down ψ_i of a stride before the left fore: with φ = 0.75
  /// the order is LF, LH, RF, RH (a hind leg is followed by the opposite fore leg).
  kDiagonal,
};

/// How the radius inflation caused by phase locking is removed.
///
/// With k·Σ_j R(θ_ij) q_j locked in phase, each oscillator receives (N − 1) k
/// of extra radial growth and its radius settles near √(1 + (N − 1) k / α)
/// (docs/cpg.md), which would scale every hip amplitude by that factor.
enum class RadiusCompensation {
  kNone,                ///< the equations as written; radius ≈ √(1 + 3k/α)
  kShiftedLimit,        ///< α(μ − r²) with μ = 1 − (N − 1) k / α: exact only when perfectly locked
  kTangentialCoupling,  ///< coupling projected onto the tangent of q_i: r = 1 on the cycle, always
};

/// How ω_i moves between ω_st and ω_sw across z = 0.
enum class FrequencySwitch {
  /// ω = ω_st σ(b z) + ω_sw σ(−b z), the equation as written (docs/cpg.md).
  /// The blend straddles touchdown and lift-off, so stance and stride run
  /// short: uncoupled, b = 50, the walk's stance share is 0.7464 and its
  /// period 0.993 T, the slow walk's 0.7961 and 0.989 T (∫ dθ/ω).
  kArithmetic,
  /// 1/ω = σ(b z)/ω̃_st + σ(−b z)/ω̃_sw: the time per radian is blended
  /// instead of the speed, and ω̃_st, ω̃_sw are solved so that on the unit
  /// circle the stance half-turn takes exactly β_d T and the swing half-turn
  /// (1 − β_d) T for the given b (see rates()).
  kTimeExact,
};

/// What the coupling pulls each oscillator toward.
enum class CouplingForm {
  /// k Σ R(θ_ij) q_j with the constant θ_ij = ∓2π(ψ_i − ψ_j) of docs/cpg.md.
  /// Exact for β_d = 0.5; for other duty factors ω_i is not uniform along
  /// the cycle, so on the designed pattern the angle differences vary and
  /// the coupling keeps pushing: stride timing is distorted by ≈ 2 % (walk)
  /// and stance and period run ≈ 0.2 % short.
  kConstantAngle,
  /// **beyond**: leg j's stride phase p_j is read off its angle (the same
  /// piecewise map as stride_phase()), shifted by the designed lag and mapped
  /// back to an angle A_ij; the coupling is k Σ r_j (cos A_ij, sin A_ij). On
  /// the designed pattern this points exactly at q_i, so the coupling
  /// vanishes there and only corrects deviations: exact lags for any φ, no
  /// timing distortion. For β_d = 0.5 it equals kConstantAngle. Costs one
  /// atan2 per leg and RK4 sub-step (the stages' angles are the start's plus
  /// a small-angle series), and 12 sines per stage, taken from their series
  /// while the phase errors are below 0.5 rad (locked or nearly so) and from
  /// libm otherwise: about half of a tick when locked (bench
  /// part/HopfCpg_step).
  kPhaseConsistent,
};

/// dq/dt = f(q) of the four oscillators of docs/cpg.md, q = [x z] (column
/// 0 the x_i, column 1 the z_i; z_i > 0 is stance), for the gait in effect:
///
///     ẋ_i = α (μ − r_i²) x_i − ω_i z_i + k c_x,i
///     ż_i = α (μ − r_i²) z_i + ω_i x_i + k c_z,i
///     ω_i = ω_st σ(b z_i) + ω_sw σ(−b z_i)       (or its time-exact form)
///
/// with the coupling (c_x, c_z) of the CouplingForm and RadiusCompensation
/// chosen. HopfCpg sets the duty factor, period and phase relation its
/// filters hold (set_timing, set_phase_relation); evaluating f never
/// allocates. The phase-consistent coupling reads each leg's oscillator
/// angle: an evaluation takes them from an Anchor, the angles of the RK4
/// sub-step's start state, plus the small angle to the stage's state, so a
/// sub-step takes 4 atan2 and not 16.
class HopfNetwork {
 public:
  using Vector4 = Eigen::Matrix<Scalar, 4, 1>;
  using State = Eigen::Matrix<Scalar, 4, 2>;

  /// The options of the equations, fixed for the network's life.
  struct Options {
    Scalar alpha = 5.0;             ///< α, radial convergence rate, 1/s
    Scalar coupling = 0.2;          ///< k, coupling strength, 1/s
    Scalar logistic_slope = 50.0;   ///< b, sharpness of the ω switch
    WalkSequence sequence = WalkSequence::kLateral;
    RadiusCompensation radius_compensation = RadiusCompensation::kTangentialCoupling;
    FrequencySwitch frequency_switch = FrequencySwitch::kTimeExact;
    CouplingForm coupling_form = CouplingForm::kPhaseConsistent;
  };

  /// The start of an RK4 sub-step: its state and its oscillator angles.
  struct Anchor {
    State q = State::Zero();
    Vector4 angle = Vector4::Zero();
  };

  HopfNetwork() : HopfNetwork(Options{}) {}
  explicit HopfNetwork(const Options& options) : o_(options), leak_(switch_leak(options.logistic_slope)) {
    mu_ = o_.radius_compensation == RadiusCompensation::kShiftedLimit
              ? 1 - static_cast<Scalar>(kLegCount - 1) * o_.coupling / o_.alpha
              : 1;
    consistent_ = o_.coupling_form == CouplingForm::kPhaseConsistent && o_.coupling > 0;
    tangential_ = o_.radius_compensation == RadiusCompensation::kTangentialCoupling;
  }

  /// Duty factor β_d in (0, 1) and period T > 0 in effect: the two rates the
  /// frequency switch blends. False, changing nothing, if a rate would not
  /// be positive (rates()).
  bool set_timing(Scalar duty, Scalar period) noexcept {
    Scalar st = 0;
    Scalar sw = 0;
    if (!rates(duty, period, st, sw)) return false;
    duty_ = duty;
    omega_st_ = st;
    omega_sw_ = sw;
    stance_phase_per_rad_ = duty / kPi;
    swing_phase_per_rad_ = (1 - duty) / kPi;
    stance_rad_per_phase_ = kPi / duty;
    swing_rad_per_phase_ = kPi / (1 - duty);
    return true;
  }

  /// Phase relation φ in [0, 1) in effect: the design phases ψ_LF = 0,
  /// ψ_RF = 0.5, ψ_LH = φ, ψ_RH = φ + 0.5, the touchdown lags and θ_ij.
  void set_phase_relation(Scalar phi) noexcept {
    const Scalar psi[kLegCount] = {0, 0.5, phi, phi + 0.5};
    const Scalar sign = o_.sequence == WalkSequence::kLateral ? 1 : -1;
    for (Index i = 0; i < kLegCount; ++i) lag_(i) = wrap01(sign * psi[i]);
    for (Index i = 0; i < kLegCount; ++i) {
      for (Index j = 0; j < kLegCount; ++j) {
        // Pulls angle_i toward angle_j + θ_ij: a leg that touches down later lags in angle.
        const Scalar theta = -2 * kPi * (lag_(i) - lag_(j));
        cos_(i, j) = std::cos(theta);
        sin_(i, j) = std::sin(theta);
      }
    }
  }

  /// The anchor of an RK4 sub-step that starts at q.
  Anchor anchor(const State& q) const noexcept {
    Anchor a;
    a.q = q;
    if (consistent_) {
      for (Index j = 0; j < kLegCount; ++j) a.angle(j) = angle_of(q(j, 0), q(j, 1));
    }
    return a;
  }

  /// dq = f(q) for a state q of the sub-step anchored at `a`.
  void operator()(const State& q, const Anchor& a, State& dq) const noexcept {
    derivative(q.col(0), q.col(1), stage_angles(q.col(0), q.col(1), a), dq);
  }

  /// Touchdown delay of each leg behind the left fore, fraction of a stride in [0, 1).
  const Vector4& lag() const noexcept { return lag_; }
  /// μ, the limit cycle's squared radius (1 but under kShiftedLimit).
  Scalar mu() const noexcept { return mu_; }
  const Options& options() const noexcept { return o_; }

  /// The two rates the derivative blends for duty factor β_d and period T.
  /// kArithmetic: (ω_st, ω_sw) = (π/(β_d T), π/((1 − β_d) T)).
  /// kTimeExact: seconds per radian (1/ω̃_st, 1/ω̃_sw) = (a + c, a), from
  ///   stance β_d T = π a + c (π − ε) and swing (1 − β_d) T = π a + c ε,
  ///   i.e. c = (2β_d − 1) T / (π − 2ε), a = ((1 − β_d) T − c ε) / π,
  ///   ε = switch_leak(b).
  /// Returns false if a rate would not be a finite positive number (β_d
  /// too close to 0 or 1 for b, or a T so long that a overflows: at
  /// T = DBL_MAX every β_d would pass as inf > 0).
  bool rates(Scalar duty, Scalar period, Scalar& st, Scalar& sw) const noexcept {
    if (o_.frequency_switch == FrequencySwitch::kArithmetic) {
      st = kPi / (duty * period);
      sw = kPi / ((1 - duty) * period);
    } else {
      const Scalar c = (2 * duty - 1) * period / (kPi - 2 * leak_);
      const Scalar a = ((1 - duty) * period - c * leak_) / kPi;
      st = a + c;
      sw = a;
    }
    constexpr Scalar kLargest = std::numeric_limits<Scalar>::max();
    return st > 0 && sw > 0 && st <= kLargest && sw <= kLargest;
  }

  /// The fastest angular speed (rad/s) the derivative blends to with the
  /// rates of rates(): max(ω_st, ω_sw), or 1 / min of the seconds per radian.
  Scalar fastest_speed(Scalar st, Scalar sw) const noexcept {
    return o_.frequency_switch == FrequencySwitch::kArithmetic ? std::max(st, sw) : 1 / std::min(st, sw);
  }

  static constexpr Scalar kPi = 3.14159265358979323846;

  static Scalar wrap01(Scalar u) noexcept {
    u -= std::floor(u);
    return u < 1 ? u : 0;
  }

  /// Oscillator angle in [0, 2π), 0 at touchdown.
  static Scalar angle_of(Scalar x, Scalar z) noexcept {
    const Scalar angle = std::atan2(z, x);
    return angle < 0 ? angle + 2 * kPi : angle;
  }

  /// Oscillator angle in [0, 2π) -> time-uniform stride fraction in [0, 1), stance on [0, β_d).
  static Scalar phase_of_angle(Scalar angle, Scalar duty) noexcept {
    const Scalar phase = angle < kPi ? duty * angle / kPi : duty + (1 - duty) * (angle - kPi) / kPi;
    return phase < 1 ? phase : 0;
  }

  static Scalar phase_of(Scalar x, Scalar z, Scalar duty) noexcept { return phase_of_angle(angle_of(x, z), duty); }

  /// Inverse of phase_of_angle: time-uniform stride fraction -> oscillator angle.
  static Scalar angle_of_phase(Scalar phase, Scalar duty) noexcept {
    return phase < duty ? kPi * phase / duty : kPi + kPi * (phase - duty) / (1 - duty);
  }

  /// σ(u) = 1 / (1 + e^{−u}) without overflow: the exponent is never positive.
  static Scalar logistic(Scalar u) noexcept {
    if (u >= 0) return 1 / (1 + std::exp(-u));
    const Scalar e = std::exp(u);
    return e / (1 + e);
  }

  /// ε = ∫_0^π σ(−b sin θ) dθ, the part of the stance half-turn that the
  /// logistic still counts as swing (≈ 2 ln 2 / b); composite Simpson on
  /// [0, π/2] and symmetry, fine enough for b up to 1000.
  static Scalar switch_leak(Scalar b) noexcept {
    constexpr int n = 16384;
    const Scalar h = (kPi / 2) / n;
    Scalar sum = logistic(0) + logistic(-b);
    for (int m = 1; m < n; ++m) sum += (m % 2 ? 4 : 2) * logistic(-b * std::sin(m * h));
    return 2 * sum * h / 3;
  }

 private:
  /// angle_of(x_j, z_j) of an RK4 stage's state (x, z), from the sub-step's
  /// anchor (start state and its angles a0): a0_j plus the angle between the
  /// two points, atan(cross / dot), by its series while that is below
  /// detail::kAtanSmallBound (a stage is within ω h of the start: ~0.013 rad
  /// at 1 ms), else atan2. Equal to atan2's angle up to rounding (~1e-15 rad).
  template <class X, class Z>
  Vector4 stage_angles(const X& x, const Z& z, const Anchor& anchor) const noexcept {
    Vector4 angle = Vector4::Zero();
    if (!consistent_) return angle;
    const auto x0 = anchor.q.col(0);
    const auto z0 = anchor.q.col(1);
    const Vector4& a0 = anchor.angle;
    for (Index j = 0; j < kLegCount; ++j) {
      const Scalar cross = x0(j) * z(j) - z0(j) * x(j);
      const Scalar dot = x0(j) * x(j) + z0(j) * z(j);
      if (dot > 0 && std::abs(cross) <= detail::kAtanSmallBound * dot) {
        Scalar a = a0(j) + detail::atan_small(cross / dot);
        if (a < 0) {
          a += 2 * kPi;
        } else if (a >= 2 * kPi) {
          a -= 2 * kPi;
        }
        angle(j) = a;
      } else {
        angle(j) = angle_of(x(j), z(j));
      }
    }
    return angle;
  }

  /// sin(target − angle) of the phase-consistent coupling, both in [0, 2π):
  /// by its series once the difference is wrapped into [−π, π] and small (on
  /// and near the designed pattern, where the coupling nearly vanishes),
  /// else libm's sin.
  static Scalar sin_of_difference(Scalar target, Scalar angle) noexcept {
    const Scalar delta = target - angle;
    Scalar wrapped = delta;
    if (wrapped > kPi) {
      wrapped -= 2 * kPi;
    } else if (wrapped < -kPi) {
      wrapped += 2 * kPi;
    }
    return std::abs(wrapped) <= detail::kSinSmallBound ? detail::sin_small(wrapped) : std::sin(delta);
  }

  /// wrap01(u) for u in (−1, 2), the range of phase_j − (lag_i − lag_j):
  /// the same subtraction as u − floor(u), without the floor call.
  static Scalar wrap_shifted(Scalar u) noexcept {
    if (u < 0) {
      u += 1;
    } else if (u >= 1) {
      u -= 1;
    }
    return u < 1 ? u : 0;
  }

  /// ω_i of the four legs for u_i = b z_i, σ as logistic() but exactly 1
  /// for u >= 40 (1 + e^{−40} rounds to 1) and 0 for u <= −40 (σ < 4.3e-18).
  /// In between σ comes from E = e^{−|u|}: σ = 1 / (1 + E) for u >= 0,
  /// E / (1 + E) below. kTimeExact's 1 / (ω_sw + (ω_st − ω_sw) σ) is then
  /// taken with σ's denominator multiplied out, one division instead of
  /// two: (1 + E) / (ω_sw (1 + E) + (ω_st − ω_sw) E') with E' = 1 (u >= 0)
  /// or E (u < 0). Equal to the two-division form to rounding.
  Vector4 switch_rates(const Vector4& u) const noexcept {
    const Eigen::Array<Scalar, kLegCount, 1> e = detail::exp_of(-u.array().abs().min(Scalar(40)));
    const Scalar sw = omega_sw_;
    const Scalar gap = omega_st_ - omega_sw_;
    const bool arithmetic = o_.frequency_switch == FrequencySwitch::kArithmetic;
    Vector4 omega;
    for (Index i = 0; i < kLegCount; ++i) {
      if (u(i) >= 40 || u(i) <= -40) {
        const Scalar st = u(i) >= 40 ? 1 : 0;
        omega(i) = arithmetic ? sw + gap * st : 1 / (sw + gap * st);
      } else if (arithmetic) {
        omega(i) = sw + gap * (u(i) >= 0 ? 1 / (1 + e[i]) : e[i] / (1 + e[i]));
      } else {
        const Scalar one_e = 1 + e[i];
        omega(i) = one_e / (sw * one_e + gap * (u(i) >= 0 ? Scalar(1) : e[i]));
      }
    }
    return omega;
  }

  /// The right-hand side for state (x, z) whose oscillator angles are
  /// `angle` (angle_of(x_j, z_j); read only with the phase-consistent coupling).
  template <class X, class Z>
  void derivative(const X& x, const Z& z, const Vector4& angle, State& dq) const noexcept {
    const Scalar k = o_.coupling;
    const bool consistent = consistent_;
    const bool tangential = tangential_;
    Vector4 phase = Vector4::Zero();
    Vector4 radius = Vector4::Zero();
    if (consistent) {
      // phase_of_angle(angle(j), duty_), with the slopes precomputed.
      for (Index j = 0; j < kLegCount; ++j) {
        const Scalar a = angle(j);
        const Scalar p = a < kPi ? a * stance_phase_per_rad_ : duty_ + (a - kPi) * swing_phase_per_rad_;
        phase(j) = p < 1 ? p : 0;
        radius(j) = std::sqrt(x(j) * x(j) + z(j) * z(j));
      }
    }
    const Vector4 rate = switch_rates(o_.logistic_slope * z);
    for (Index i = 0; i < kLegCount; ++i) {
      const Scalar r2 = x(i) * x(i) + z(i) * z(i);
      // Coupling as a vector (cx, cz) added to q_i', and as an extra angular
      // speed (spin) when only its tangential part is kept.
      Scalar cx = 0;
      Scalar cz = 0;
      Scalar spin = 0;
      for (Index j = 0; j < kLegCount; ++j) {
        if (j == i) continue;
        if (consistent) {
          // Where leg i would be on the designed pattern, given leg j: its
          // stride phase lagging j's by lag_i − lag_j, mapped to an angle.
          const Scalar u = wrap_shifted(phase(j) - (lag_(i) - lag_(j)));
          const Scalar target = u < duty_ ? u * stance_rad_per_phase_ : kPi + (u - duty_) * swing_rad_per_phase_;
          if (tangential) {
            // Tangential component of r_j (cos A, sin A) on q_i: one sine, not a cosine and a sine.
            spin += radius(j) * sin_of_difference(target, angle(i));
          } else {
            cx += radius(j) * std::cos(target);
            cz += radius(j) * std::sin(target);
          }
        } else {
          cx += cos_(i, j) * x(j) - sin_(i, j) * z(j);
          cz += sin_(i, j) * x(j) + cos_(i, j) * z(j);
        }
      }
      if (consistent && tangential) {
        spin = radius(i) > 1e-6 ? k * spin / radius(i) : 0;
      } else if (tangential && r2 > 1e-12) {
        // Only the tangential part of the coupling moves the phase; its
        // radial part is what inflates the radius, so drop it.
        const Scalar radial = (cx * x(i) + cz * z(i)) / r2;
        cx -= radial * x(i);
        cz -= radial * z(i);
      }
      const Scalar omega = rate(i);
      const Scalar grow = o_.alpha * (mu_ - r2);
      dq(i, 0) = grow * x(i) - (omega + spin) * z(i) + k * cx;
      dq(i, 1) = grow * z(i) + (omega + spin) * x(i) + k * cz;
    }
  }

  Options o_;
  Scalar leak_ = 0;  // ε of switch_leak(b)
  Scalar mu_ = 1;
  bool consistent_ = false;  // CouplingForm::kPhaseConsistent with k > 0
  bool tangential_ = false;  // RadiusCompensation::kTangentialCoupling
  // Timing in effect (set_timing): β_d, the two blended rates, and the
  // slopes of phase_of_angle() and angle_of_phase(), so that the 16 maps of
  // an evaluation multiply instead of divide.
  Scalar duty_ = 0.75;
  Scalar omega_st_ = 0;
  Scalar omega_sw_ = 0;
  Scalar stance_phase_per_rad_ = 0;  // β_d / π
  Scalar swing_phase_per_rad_ = 0;   // (1 − β_d) / π
  Scalar stance_rad_per_phase_ = 0;  // π / β_d
  Scalar swing_rad_per_phase_ = 0;   // π / (1 − β_d)
  // Coupling of the phase relation in effect (set_phase_relation).
  Vector4 lag_ = Vector4::Zero();
  Eigen::Matrix<Scalar, 4, 4> cos_ = Eigen::Matrix<Scalar, 4, 4>::Zero();
  Eigen::Matrix<Scalar, 4, 4> sin_ = Eigen::Matrix<Scalar, 4, 4>::Zero();
};

}  // namespace hurdle
