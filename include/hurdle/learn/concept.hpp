// SPDX-License-Identifier: MIT
/// @file
/// The LearningMap concept: from detections to a stride-length change.
#pragma once

#include <type_traits>
#include <utility>

#include "hurdle/detail/traits.hpp"
#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// @concept LearningMap
/// Remembers the activation pattern of an approach and learns, from
/// learning signals, the stride-length change bl it calls for
/// (Eqs. 3.24-3.30).
///
/// Associated types
///   M::Params                 configuration, default-constructible
///   M::name                   static constexpr const char*, the policy's name
///   visit_params(params, v)   describes every field of M::Params once
///                             (hurdle/params.hpp; a Params without fields
///                             may derive from hurdle::NoParams)
/// Valid expressions (m an M, cm a const M, j in [0, n_p), o the phase's
///   n_s novelty magnitudes |o_ij| as a ConstVectorView, dt > 0 in s)
///   M(shape, params)          allocates everything; throws ConfigError
///   m.set_novelty(j, o)       noexcept -> Status; phase j's novelty output,
///                             held as the input of its activation cells
///                             until phase j is evaluated again one stride
///                             later; bad_phase / bad_size / bad_value,
///                             holding nothing, on a refusal
///   m.integrate(j, dt)        noexcept -> Status; advances activation, STM
///                             cells and bl by dt, with j the phase the
///                             stride is in now; bad_phase / bad_dt,
///                             changing nothing, on a refusal
///   m.learn(delta)            noexcept -> bool; applies a learning signal
///                             delta = +1 (lengthen) or -1 (shorten), Eq. 3.28;
///                             false if ignored (cool-down, delta not +-1)
///   cm.output()               noexcept -> Scalar, bl
///   cm.weights(), cm.activation(), cm.memory()
///                             -> const Vector&, per cell (flat cell index)
///   m.visit_state(v)          calls v("name", member) or v("name", member,
///                             rule) for every learned member, its own name
///                             only (a composition prefixes it; StateRule: what
///                             a loaded value must satisfy)
/// Optional
///   m.forget()                noexcept; clears the memory of the pattern
///                             just passed (activations, memories, held
///                             novelty), keeping the weights; needed by
///                             Controller::Params::forget_after_reflex
///   m.learn(delta, g)         noexcept -> bool; a signal of strength g
///                             (finite > 0; 1 is m.learn(delta)); needed by
///                             Controller::Params::lift_off_learning
/// Models: StmMap.
template <class M, class = void>
struct is_learning_map : std::false_type {};

template <class M>
struct is_learning_map<
    M, std::void_t<typename M::Params,
                   decltype(M(std::declval<const GridShape&>(), std::declval<const typename M::Params&>())),
                   decltype(std::declval<M&>().set_novelty(Index{}, std::declval<ConstVectorView>())),
                   decltype(std::declval<M&>().integrate(Index{}, Scalar{})),
                   decltype(std::declval<M&>().learn(int{})), decltype(std::declval<const M&>().output()),
                   decltype(std::declval<const M&>().weights()), decltype(std::declval<const M&>().activation()),
                   decltype(std::declval<const M&>().memory()),
                   decltype(std::declval<M&>().visit_state(std::declval<detail::NullStateVisitor&>())),
                   decltype(&M::set_novelty), decltype(&M::integrate), decltype(&M::learn)>>
    : std::bool_constant<detail::is_described<M>::value &&
                         detail::is_noexcept_member_v<decltype(&M::set_novelty)> &&
                         detail::is_noexcept_member_v<decltype(&M::integrate)> &&
                         detail::is_noexcept_member_v<decltype(&M::learn)> &&
                         std::is_convertible_v<decltype(std::declval<M&>().learn(int{})), bool> &&
                         std::is_convertible_v<decltype(std::declval<const M&>().output()), Scalar>> {};

template <class M>
inline constexpr bool is_learning_map_v = is_learning_map<M>::value;

#if HURDLE_HAS_CONCEPTS
template <class M>
concept LearningMap = is_learning_map_v<M>;
#endif

}  // namespace hurdle
