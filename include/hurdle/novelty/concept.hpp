// SPDX-License-Identifier: MIT
/// @file
/// The GainRule concept: the per-cell gain factor of the novelty layer.
#pragma once

#include <type_traits>
#include <utility>

#include "hurdle/detail/traits.hpp"
#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// @concept GainRule
/// Keeps each cell's gain factor g_ij, its "reputation", updated by
/// g += F g alpha_gf and kept in ]0, gf_max] (Eq. 3.22). What differs
/// between rules is F, in [-1/2, 1/2].
///
/// Associated types
///   G::Params                 configuration, default-constructible
///   G::name                   static constexpr const char*, the policy's name
///   visit_params(params, v)   describes every field of G::Params once
///                             (hurdle/params.hpp; a Params without fields
///                             may derive from hurdle::NoParams)
/// Valid expressions (g a G, cg a const G, j in [0, n_p), d the phase's
///   n_s errors and beta the phase's n_s confidences, as ConstVectorViews)
///   G(shape, params)          allocates everything; throws ConfigError
///   g.update(j, d, beta)      noexcept -> Status; one gain update for the
///                             phase's cells; checks j and the sizes of d
///                             and beta on every call (bad_phase, bad_size),
///                             changing nothing on a refusal
///   cg.gains()                -> const Vector&, g per cell (flat cell index)
///   G::needs_confidence       optional static constexpr bool: true if F
///                             reads beta, so the rate schedule must have a
///                             confidence (rate_has_confidence_v); false
///                             when absent
///   g.visit_state(v)          calls v("name", member) or v("name", member,
///                             rule) for every learned member, its own name
///                             only (a composition prefixes it; StateRule: what
///                             a loaded value must satisfy)
///   g.update_prechecked(j, d, beta)  optional (gain_has_prechecked_update_v):
///                             update() without the index and size checks,
///                             for a caller that made them against the same
///                             shape (DetectionStage); out-of-shape arguments
///                             are undefined behaviour there
///   g.gait_changed()          optional (gain_has_gait_changed_v), noexcept:
///                             the controller's gait has changed, so each
///                             cell's gain was earned by a model of the old gait
/// The thresholded output (Eq. 3.21) is the detection stage's job: it uses
/// the gains from before this update.
/// Models: GaussianGain, ConfidenceGain.
template <class G, class = void>
struct is_gain_rule : std::false_type {};

template <class G>
struct is_gain_rule<
    G, std::void_t<typename G::Params,
                   decltype(G(std::declval<const GridShape&>(), std::declval<const typename G::Params&>())),
                   decltype(std::declval<G&>().update(Index{}, std::declval<ConstVectorView>(),
                                                      std::declval<ConstVectorView>())),
                   decltype(std::declval<const G&>().gains()),
                   decltype(std::declval<G&>().visit_state(std::declval<detail::NullStateVisitor&>())),
                   decltype(&G::update)>>
    : std::bool_constant<detail::is_described<G>::value &&
                         detail::is_noexcept_member_v<decltype(&G::update)> &&
                         std::is_same_v<detail::remove_cvref_t<decltype(std::declval<const G&>().gains())>, Vector>> {
};

template <class G>
inline constexpr bool is_gain_rule_v = is_gain_rule<G>::value;

template <class G, class = void>
struct gain_has_prechecked_update : std::false_type {};
template <class G>
struct gain_has_prechecked_update<G, std::void_t<decltype(std::declval<G&>().update_prechecked(
                                         Index{}, std::declval<ConstVectorView>(), std::declval<ConstVectorView>()))>>
    : std::true_type {};
template <class G>
inline constexpr bool gain_has_prechecked_update_v = gain_has_prechecked_update<G>::value;

template <class G>
inline constexpr bool gain_has_gait_changed_v = detail::has_gait_changed<G>::value;

/// G::needs_confidence, false when G does not declare it.
template <class G, class = void>
struct gain_needs_confidence : std::false_type {};
template <class G>
struct gain_needs_confidence<G, std::void_t<decltype(G::needs_confidence)>>
    : std::bool_constant<G::needs_confidence> {};
template <class G>
inline constexpr bool gain_needs_confidence_v = gain_needs_confidence<G>::value;

#if HURDLE_HAS_CONCEPTS
template <class G>
concept GainRule = is_gain_rule_v<G>;
#endif

}  // namespace hurdle
