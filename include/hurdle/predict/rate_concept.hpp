// SPDX-License-Identifier: MIT
/// @file
/// The RateSchedule concept: the per-cell learning rate of the predictor.
#pragma once

#include <type_traits>
#include <utility>

#include "hurdle/detail/traits.hpp"
#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// @concept RateSchedule
/// Chooses each cell's learning rate mu_ij from its largest rate eta_j and
/// its history (Eqs. 3.17-3.20).
///
/// Associated types
///   S::Params                 configuration, default-constructible
///   S::name                   static constexpr const char*, the policy's name
///   visit_params(params, v)   describes every field of S::Params once
///                             (hurdle/params.hpp; a Params without fields
///                             may derive from hurdle::NoParams)
/// Valid expressions (s an S, cs a const S, j in [0, n_p), d a
///   ConstVectorView of the phase's n_s errors, eta a Scalar > 0, mu a
///   VectorView of size n_s)
///   S(shape, params)          allocates everything; throws ConfigError
///   s.update(j, d, eta, mu)   noexcept -> Status; takes in this iteration's
///                             errors, updates the confidence, writes mu;
///                             checks j, the sizes of d and mu and the
///                             values on every call (bad_phase, bad_size,
///                             bad_value), changing nothing on a refusal
///   cs.confidence()           -> const Vector&, beta per cell (flat cell
///                             index), in [0, 1]; 0 for schedules without one
///   S::has_confidence         optional static constexpr bool: false for a
///                             schedule whose confidence() is always 0 (a
///                             gain rule that reads beta cannot work with
///                             it); true when absent
///   s.visit_state(v)          calls v("name", member) or v("name", member,
///                             rule) for every learned member, its own name
///                             only (a composition prefixes it; StateRule: what
///                             a loaded value must satisfy)
///   s.update_prechecked(j, d, eta, mu)  optional (rate_has_prechecked_update_v):
///                             update() without the index and size checks,
///                             for a caller that made them against the same
///                             shape (DetectionStage); out-of-shape arguments
///                             are undefined behaviour there
///   s.gait_changed()          optional (rate_has_gait_changed_v), noexcept:
///                             the controller's gait has changed, so the
///                             history the schedule keeps describes a model
///                             of the old gait
/// Models: ConstantRate, ConfidenceRate.
template <class S, class = void>
struct is_rate_schedule : std::false_type {};

template <class S>
struct is_rate_schedule<
    S, std::void_t<typename S::Params,
                   decltype(S(std::declval<const GridShape&>(), std::declval<const typename S::Params&>())),
                   decltype(std::declval<S&>().update(Index{}, std::declval<ConstVectorView>(), Scalar{},
                                                      std::declval<VectorView>())),
                   decltype(std::declval<const S&>().confidence()),
                   decltype(std::declval<S&>().visit_state(std::declval<detail::NullStateVisitor&>())),
                   decltype(&S::update)>>
    : std::bool_constant<detail::is_described<S>::value &&
                         detail::is_noexcept_member_v<decltype(&S::update)> &&
                         std::is_same_v<detail::remove_cvref_t<decltype(std::declval<const S&>().confidence())>,
                                        Vector>> {};

template <class S>
inline constexpr bool is_rate_schedule_v = is_rate_schedule<S>::value;

template <class S, class = void>
struct rate_has_prechecked_update : std::false_type {};
template <class S>
struct rate_has_prechecked_update<S, std::void_t<decltype(std::declval<S&>().update_prechecked(
                                         Index{}, std::declval<ConstVectorView>(), Scalar{},
                                         std::declval<VectorView>()))>> : std::true_type {};
template <class S>
inline constexpr bool rate_has_prechecked_update_v = rate_has_prechecked_update<S>::value;

template <class S>
inline constexpr bool rate_has_gait_changed_v = detail::has_gait_changed<S>::value;

/// S::has_confidence, true when S does not declare it.
template <class S, class = void>
struct rate_has_confidence : std::true_type {};
template <class S>
struct rate_has_confidence<S, std::void_t<decltype(S::has_confidence)>> : std::bool_constant<S::has_confidence> {};
template <class S>
inline constexpr bool rate_has_confidence_v = rate_has_confidence<S>::value;

#if HURDLE_HAS_CONCEPTS
template <class S>
concept RateSchedule = is_rate_schedule_v<S>;
#endif

}  // namespace hurdle
