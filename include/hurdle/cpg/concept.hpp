// SPDX-License-Identifier: MIT
/// @file
/// The PatternGenerator concept: the CPG that walks the robot.
#pragma once

#include <type_traits>
#include <utility>

#include "hurdle/detail/traits.hpp"
#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Leg indices used throughout hurdle: left/right, fore/hind.
enum Leg : Index { kLeftFore = 0, kRightFore = 1, kLeftHind = 2, kRightHind = 3 };
inline constexpr Index kLegCount = 4;

/// @concept PatternGenerator
/// A central pattern generator for four legs with hip-swing and knee joints.
///
/// Associated types
///   C::Params                   configuration, default-constructible
///   C::name                   static constexpr const char*, the policy's name
///   visit_params(params, v)   describes every field of C::Params once
///                             (hurdle/params.hpp; a Params without fields
///                             may derive from hurdle::NoParams)
/// Valid expressions (c a C, cc a const C, leg in [0, 4), dt > 0 in s,
///   q a VectorView of size 8, a Scalar in rad)
///   C(params)                   throws ConfigError
///   c.step(dt)                  noexcept -> Status; integrates the oscillators
///                               by dt; bad_dt, doing nothing, for a dt not
///                               in (0, the model's bound] (HopfCpg: 1 s), so
///                               no double makes it hang
///   cc.stride_phase()           noexcept -> Scalar in [0, 1), the fraction of
///                               the stride elapsed (time-uniform), used by the
///                               raw layer to bin the stride into phases
///   cc.in_swing(leg)            noexcept -> bool
///   cc.joint_targets(q)         noexcept -> Status; q = [hip_0..hip_3,
///                               knee_0..knee_3]; bad_size unless q has 8
///   c.set_stride_modulation(a)  noexcept -> Status; a is added to the hip-swing
///                               amplitude of every leg (k_bl bl), without
///                               set-point jumps; bad_value if not finite
///   c.set_leg_boost(leg, hip, knee)
///                               noexcept -> Status; extra hip-swing and knee
///                               amplitude of one leg (the step-over reflex),
///                               rad; bad_phase (leg) / bad_value
///   cc.stride_phase(), cc.in_swing(leg) cannot fail for leg in [0, 4): the
///                               caller's index is its contract (HopfCpg
///                               reads an Eigen fixed-size vector)
///   c.visit_state(v)            calls v("name", member) or v("name", member,
///                               rule) for its state, its own name
///                               only (a composition prefixes it; StateRule: what
///                               a loaded value must satisfy)
/// Models: HopfCpg.

template <class C, class = void>
struct is_pattern_generator : std::false_type {};

template <class C>
struct is_pattern_generator<
    C, std::void_t<typename C::Params, decltype(C(std::declval<const typename C::Params&>())),
                   decltype(std::declval<C&>().step(Scalar{})), decltype(std::declval<const C&>().stride_phase()),
                   decltype(std::declval<const C&>().in_swing(Index{})),
                   decltype(std::declval<const C&>().joint_targets(std::declval<VectorView>())),
                   decltype(std::declval<C&>().set_stride_modulation(Scalar{})),
                   decltype(std::declval<C&>().set_leg_boost(Index{}, Scalar{}, Scalar{})),
                   decltype(std::declval<C&>().visit_state(std::declval<detail::NullStateVisitor&>())),
                   decltype(&C::step), decltype(&C::joint_targets)>>
    // noexcept is read off the members' declarations: noexcept(call) would
    // also count the copy of the Eigen::Ref argument, which is not noexcept.
    : std::bool_constant<detail::is_described<C>::value &&
                         detail::is_noexcept_member_v<decltype(&C::step)> &&
                         detail::is_noexcept_member_v<decltype(&C::joint_targets)> &&
                         std::is_convertible_v<decltype(std::declval<const C&>().stride_phase()), Scalar> &&
                         std::is_convertible_v<decltype(std::declval<const C&>().in_swing(Index{})), bool>> {};

template <class C>
inline constexpr bool is_pattern_generator_v = is_pattern_generator<C>::value;

#if HURDLE_HAS_CONCEPTS
template <class C>
concept PatternGenerator = is_pattern_generator_v<C>;
#endif

}  // namespace hurdle
