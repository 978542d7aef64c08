// SPDX-License-Identifier: MIT
/// @file
/// Detection-idiom helpers for the C++17 policy traits.
#pragma once

#include <string>
#include <type_traits>
#include <utility>

#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle::detail {

/// A visitor that accepts any named member: used to check that a policy
/// exposes its learned state through visit_state().
struct NullStateVisitor {
  template <class T>
  void operator()(const char*, T&, StateRule = StateRule::finite) const noexcept {}
};

/// A state visitor that names every member "prefix.name": how a composition
/// gives its parts' members one naming scheme ("detection.predictor.weights").
template <class V>
class PrefixedState {
 public:
  PrefixedState(V& inner, const char* prefix) : inner_(inner), prefix_(prefix) {}
  template <class T>
  void operator()(const char* name, T& member, StateRule rule = StateRule::finite) {
    const std::string full = prefix_ + "." + name;
    inner_(full.c_str(), member, rule);
  }

 private:
  V& inner_;
  std::string prefix_;
};

/// part.visit_state(v) with the part's members named "prefix.member".
template <class Part, class V>
void visit_state_of(Part& part, const char* prefix, V& v) {
  PrefixedState<V> prefixed(v, prefix);
  part.visit_state(prefixed);
}

template <class T>
using remove_cvref_t = std::remove_cv_t<std::remove_reference_t<T>>;

}  // namespace hurdle::detail

namespace hurdle::detail {

/// True for a pointer to a noexcept member function. The policy traits test
/// the member's declared noexcept this way rather than with noexcept(call),
/// because the call would also count the (potentially throwing) construction
/// of its Eigen::Ref parameters.
template <class T>
struct is_noexcept_member : std::false_type {};
template <class R, class C, class... A>
struct is_noexcept_member<R (C::*)(A...) noexcept> : std::true_type {};
template <class R, class C, class... A>
struct is_noexcept_member<R (C::*)(A...) const noexcept> : std::true_type {};

template <class T>
inline constexpr bool is_noexcept_member_v = is_noexcept_member<T>::value;

/// T has a noexcept gait_changed() (the optional hook of the RateSchedule
/// and GainRule concepts).
template <class T, class = void>
struct has_gait_changed : std::false_type {};
template <class T>
struct has_gait_changed<T, std::void_t<decltype(std::declval<T&>().gait_changed())>>
    : std::bool_constant<noexcept(std::declval<T&>().gait_changed())> {};

/// The Status a policy call returns; ok for a user's policy whose call
/// returns void (one that cannot fail, or checks nothing).
template <class F>
Status status_of(F&& call) noexcept {
  if constexpr (std::is_void_v<decltype(call())>) {
    call();
    return Status::ok;
  } else {
    return static_cast<Status>(call());
  }
}

}  // namespace hurdle::detail
