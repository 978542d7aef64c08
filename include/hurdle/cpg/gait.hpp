// SPDX-License-Identifier: MIT
/// @file
/// Gait descriptions (duty factor, phase relation) and the dissertation's preset gaits.
#pragma once

#include <cmath>

#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// A quadruped gait as the Hopf CPG's two shape parameters (docs/cpg.md).
///
/// - duty_factor β_d in (0, 1): the fraction of a stride each leg spends in
///   stance; it sets ω_st = ((1 − β_d) / β_d) ω_sw.
/// - phase_relation φ in [0, 1): how far, as a fraction of the stride, the
///   ipsilateral hind leg lags its fore leg (ψ_LH = φ, ψ_RH = φ + 0.5).
///
/// The presets are the gaits the dissertation evaluates on AIBO and Bioloid
/// (sections 4.1 and 4.2): walk (0.75, 0.75), slow walk (0.8, 0.75) and
/// trot (0.5, 0.5). Build any other gait with Gait::make(), which validates.
struct Gait {
  Scalar duty_factor = 0.75;
  Scalar phase_relation = 0.75;

  static constexpr Bounds kDutyFactorRange = Bounds::between(0, 1);
  static constexpr Bounds kPhaseRelationRange = Bounds::from_below(0, 1);

  template <class P, class V, detail::if_params<P, Gait> = 0>
  friend void visit_params(P& p, V&& v) {
    v(ParamInfo{"duty_factor", "beta_d", "the stance share of the stride", "", kDutyFactorRange}, p.duty_factor);
    v(ParamInfo{"phase_relation", "phi", "how far the hind leg lags its fore leg", "stride", kPhaseRelationRange},
      p.phase_relation);
  }

  /// Walk: four-beat, one leg in swing at a time (β_d = φ = 0.75).
  static constexpr Gait walk() noexcept { return {0.75, 0.75}; }
  /// Slow walk: longer stance, more stable and slower (β_d = 0.8, φ = 0.75).
  static constexpr Gait slow_walk() noexcept { return {0.8, 0.75}; }
  /// Trot: diagonal pairs in phase, half the stride in stance (β_d = φ = 0.5).
  static constexpr Gait trot() noexcept { return {0.5, 0.5}; }

  /// True when β_d is in (0, 1) and φ in [0, 1) (NaN fails both).
  constexpr bool valid() const noexcept {
    return kDutyFactorRange.contains(duty_factor) && kPhaseRelationRange.contains(phase_relation);
  }

  /// A user-defined gait; throws ConfigError naming the parameter and bound.
  static Gait make(Scalar duty_factor, Scalar phase_relation) {
    Gait g{duty_factor, phase_relation};
    g.validate("hurdle::Gait");
    return g;
  }

  /// Throws ConfigError("<where>: duty_factor must be in (0, 1) ...") etc.
  void validate(const char* where) const {
    const detail::ParamCheck check(where);
    detail::visit_nested(*this, "gait", check);
  }

  friend constexpr bool operator==(const Gait& a, const Gait& b) noexcept {
    return a.duty_factor == b.duty_factor && a.phase_relation == b.phase_relation;
  }
  friend constexpr bool operator!=(const Gait& a, const Gait& b) noexcept { return !(a == b); }
};

}  // namespace hurdle
