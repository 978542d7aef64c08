// SPDX-License-Identifier: MIT
/// @file
/// What a state member's values must satisfy, and a check of a whole component's state against it.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <string>
#include <type_traits>

#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// What a state member's values must satisfy beyond being finite: a
/// component passes it with the member to its visit_state visitor
/// (v(name, member, rule)), and a loaded state file is refused unless every
/// value obeys it, so a loaded state is one the layer could have reached.
/// A member that holds a parameter's value passes that parameter's Bounds
/// (a StateRule converts from them), so its range is written once.
class StateRule {
 public:
  /// Values in a range; any finite value by default.
  constexpr StateRule(Bounds range = Bounds::any()) noexcept : range_(range) {}  // NOLINT: a range is a rule

  static const StateRule finite;         ///< any finite real, any integer (the default)
  static const StateRule non_negative;   ///< >= 0
  static const StateRule positive;       ///< > 0
  static const StateRule unit;           ///< in [0, 1]
  static const StateRule count;          ///< a whole number in [0, 2^53] (kept as a real or an integer)
  static const StateRule phase_or_none;  ///< an integer phase in [0, n_p), or -1

  /// True if v obeys the rule (phases: n_p, for phase_or_none).
  bool admits(double v, Index phases) const noexcept {
    switch (kind_) {
      case Kind::count:
        return v >= 0 && v <= kLargestCount && v == std::floor(v);
      case Kind::phase_or_none:
        return v == std::floor(v) && v >= -1 && v < static_cast<double>(phases);
      case Kind::range:
        break;
    }
    return range_.contains(v);
  }

  /// What the rule asks, for a message: "in [0, 1]", "a phase in [-1, n_p)".
  std::string text() const {
    switch (kind_) {
      case Kind::count:
        return "a whole number in [0, 2^53]";
      case Kind::phase_or_none:
        return "a phase in [-1, n_p)";
      case Kind::range:
        break;
    }
    return range_.text();
  }

 private:
  enum class Kind { range, count, phase_or_none };
  static constexpr double kLargestCount = 9007199254740992.0;  // 2^53: every whole number below is exact
  constexpr explicit StateRule(Kind kind) noexcept : kind_(kind) {}

  Kind kind_ = Kind::range;
  Bounds range_;
};

inline constexpr StateRule StateRule::finite{};
inline constexpr StateRule StateRule::non_negative{Bounds::at_least(0)};
inline constexpr StateRule StateRule::positive{Bounds::above(0)};
inline constexpr StateRule StateRule::unit{Bounds::in(0, 1)};
inline constexpr StateRule StateRule::count{StateRule::Kind::count};
inline constexpr StateRule StateRule::phase_or_none{StateRule::Kind::phase_or_none};

namespace detail {

/// True for an Eigen matrix or vector: a state member visited value by value.
template <class T, class = void>
struct is_eigen_dense : std::false_type {};
template <class T>
struct is_eigen_dense<T, std::enable_if_t<std::is_base_of_v<Eigen::DenseBase<T>, T>>> : std::true_type {};

/// A state visitor that keeps the first member holding a value its rule
/// refuses (non-finite reals included): what a loaded file would be refused for.
class FirstRuleBreak {
 public:
  explicit FirstRuleBreak(Index phases) : phases_(phases) {}

  template <class T>
  void operator()(const char* name, const T& member, StateRule rule = StateRule::finite) {
    if (!found_.empty()) return;
    using Plain = std::remove_cv_t<T>;
    if constexpr (is_eigen_dense<Plain>::value) {
      for (Index c = 0; c < member.cols(); ++c)
        for (Index r = 0; r < member.rows(); ++r) check(name, static_cast<double>(member(r, c)), rule);
    } else if constexpr (std::is_arithmetic_v<Plain> && !std::is_same_v<Plain, bool>) {
      check(name, static_cast<double>(member), rule);
    }
  }

  /// "name (what its rule asks)", or "" if every member obeys its rule.
  const std::string& found() const noexcept { return found_; }

 private:
  void check(const char* name, double v, StateRule rule) {
    if (found_.empty() && !(std::isfinite(v) && rule.admits(v, phases_)))
      found_ = std::string(name) + " (" + rule.text() + ")";
  }
  Index phases_;
  std::string found_;
};

template <class T, class = void>
struct has_invalid_state : std::false_type {};
template <class T>
struct has_invalid_state<T, std::void_t<decltype(std::declval<const T&>().invalid_state())>> : std::true_type {};

}  // namespace detail

/// True if T has invalid_state(): the rules that tie its state members
/// together, checked after a load (nullptr, or the member it names).
template <class T>
inline constexpr bool has_invalid_state_v = detail::has_invalid_state<T>::value;

/// The first of a component's state members that a state file could not
/// hold — a value its StateRule refuses, or what the component's own
/// invalid_state() names (the rules that tie members together) — or "".
/// For a state reached through the API this should always be "".
template <class Component>
std::string state_rule_break(const Component& component, Index phases = 0) {
  detail::FirstRuleBreak check(phases);
  component.visit_state(check);
  if (!check.found().empty()) return check.found();
  if constexpr (has_invalid_state_v<Component>) {
    if (const char* bad = component.invalid_state()) return bad;
  }
  return {};
}

}  // namespace hurdle
