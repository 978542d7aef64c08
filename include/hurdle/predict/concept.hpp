// SPDX-License-Identifier: MIT
/// @file
/// The Predictor concept: the forward internal model of one n_s x n_p grid.
#pragma once

#include <type_traits>
#include <utility>

#include "hurdle/detail/traits.hpp"
#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// @concept Predictor
/// An affine predictor per (sensor i, phase j) cell, h_ij = w_ij . [1, x_j]
/// (Eq. 3.3), learned one iteration per stride (Eqs. 3.10, 3.16).
///
/// Associated types
///   P::Params              configuration, default-constructible
///   P::name                   static constexpr const char*, the policy's name
///   visit_params(params, v)   describes every field of P::Params once
///                             (hurdle/params.hpp; a Params without fields
///                             may derive from hurdle::NoParams)
/// Valid expressions (p a P, cp a const P, j an Index in [0, n_p),
///   u a ConstVectorView of size n_f + 1 holding [1, x_j], d, mu
///   ConstVectorViews of size n_s, h a VectorView of size n_s)
///   P(shape, params)        allocates everything; throws ConfigError
///   p.observe(j, u)         noexcept -> Status; takes in the input statistics
///                           of phase j before the step (LMS: rate
///                           calibration; Newton, RLS: the shared inverse
///                           Hessian of the phase)
///   cp.predict(j, u, h)     noexcept -> Status; h = W_j^T u, the n_s expectations
///   p.learn(j, u, d, mu)    noexcept -> Status; one iteration for the phase's
///                           cells with errors d = y - h and per-cell rates mu
/// The three calls check j and every size against the shape on every call
/// (not only under assertions) and return Status::bad_phase / bad_size,
/// changing nothing; an update that would make the learned state
/// non-finite returns Status::non_finite, changing nothing. A model may
/// refuse a call order it cannot step from (Newton: learn(j) with no
/// observe(j) since phase j's last learn, Status::bad_order).
///   cp.max_rate(j)          noexcept -> Scalar; eta_j, the largest rate the
///                           schedule may use (LMS: Eq. 5.1; Newton: 1);
///                           j outside [0, n_p) gives 0, a rate that steps nothing
///   cp.weights()            -> const Matrix&, (n_f + 1) x (n_s n_p), column
///                           GridShape::cell(i, j) holds w_ij
///   p.visit_state(v)        calls v("name", member) or v("name", member,
///                           rule) for every learned member, its own name
///                           only (a composition prefixes it; StateRule: what
///                           a loaded value must satisfy)
/// Optional (predictor_has_prechecked_calls_v): p.observe_prechecked(j, u),
///   cp.predict_prechecked(j, u, h), p.learn_prechecked(j, u, d, mu), the
///   three calls without the index and size checks, for a caller that made
///   them against the same shape (DetectionStage then calls these); every
///   other check and status is the same. Out-of-shape arguments are
///   undefined behaviour there: the caller vouches, as with std::adopt_lock.
/// Call order per completed phase: observe, predict, (rate schedule), learn.
/// Models: Lms, Nlms, Newton, Rls.
template <class P, class = void>
struct is_predictor : std::false_type {};

template <class P>
struct is_predictor<
    P, std::void_t<typename P::Params,
                   decltype(P(std::declval<const GridShape&>(), std::declval<const typename P::Params&>())),
                   decltype(std::declval<P&>().observe(Index{}, std::declval<ConstVectorView>())),
                   decltype(std::declval<const P&>().predict(Index{}, std::declval<ConstVectorView>(),
                                                             std::declval<VectorView>())),
                   decltype(std::declval<P&>().learn(Index{}, std::declval<ConstVectorView>(),
                                                     std::declval<ConstVectorView>(), std::declval<ConstVectorView>())),
                   decltype(std::declval<const P&>().max_rate(Index{})),
                   decltype(std::declval<const P&>().weights()),
                   decltype(std::declval<P&>().visit_state(std::declval<detail::NullStateVisitor&>())),
                   decltype(&P::observe), decltype(&P::predict), decltype(&P::learn)>>
    : std::bool_constant<detail::is_described<P>::value &&
                         
          detail::is_noexcept_member_v<decltype(&P::observe)> && detail::is_noexcept_member_v<decltype(&P::predict)> &&
          detail::is_noexcept_member_v<decltype(&P::learn)> &&
          std::is_convertible_v<decltype(std::declval<const P&>().max_rate(Index{})), Scalar> &&
          std::is_same_v<detail::remove_cvref_t<decltype(std::declval<const P&>().weights())>, Matrix>> {};

template <class P>
inline constexpr bool is_predictor_v = is_predictor<P>::value;

template <class P, class = void>
struct predictor_has_prechecked_calls : std::false_type {};
template <class P>
struct predictor_has_prechecked_calls<
    P, std::void_t<decltype(std::declval<P&>().observe_prechecked(Index{}, std::declval<ConstVectorView>())),
                   decltype(std::declval<const P&>().predict_prechecked(Index{}, std::declval<ConstVectorView>(),
                                                                        std::declval<VectorView>())),
                   decltype(std::declval<P&>().learn_prechecked(Index{}, std::declval<ConstVectorView>(),
                                                                std::declval<ConstVectorView>(),
                                                                std::declval<ConstVectorView>()))>>
    : std::true_type {};
template <class P>
inline constexpr bool predictor_has_prechecked_calls_v = predictor_has_prechecked_calls<P>::value;

#if HURDLE_HAS_CONCEPTS
template <class P>
concept Predictor = is_predictor_v<P>;
#endif

}  // namespace hurdle
