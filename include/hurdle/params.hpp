// SPDX-License-Identifier: MIT
/// @file
/// How a component describes its parameters once (name, meaning, unit, bounds), and the checks that follow from it.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "hurdle/types.hpp"

namespace hurdle {

/// The range a parameter must lie in: [lo, hi] with either end open, and,
/// unless allow_infinite, finite. A NaN is never inside.
struct Bounds {
  Scalar lo = -std::numeric_limits<Scalar>::infinity();
  Scalar hi = std::numeric_limits<Scalar>::infinity();
  bool lo_open = false;
  bool hi_open = false;
  bool finite = true;

  /// Any finite value.
  static constexpr Bounds any() noexcept { return {}; }
  /// >= lo.
  static constexpr Bounds at_least(Scalar lo) noexcept { return {lo, std::numeric_limits<Scalar>::infinity()}; }
  /// > lo.
  static constexpr Bounds above(Scalar lo) noexcept {
    return {lo, std::numeric_limits<Scalar>::infinity(), true, false};
  }
  /// [lo, hi].
  static constexpr Bounds in(Scalar lo, Scalar hi) noexcept { return {lo, hi}; }
  /// (lo, hi).
  static constexpr Bounds between(Scalar lo, Scalar hi) noexcept { return {lo, hi, true, true}; }
  /// (lo, hi].
  static constexpr Bounds above_up_to(Scalar lo, Scalar hi) noexcept { return {lo, hi, true, false}; }
  /// [lo, hi).
  static constexpr Bounds from_below(Scalar lo, Scalar hi) noexcept { return {lo, hi, false, true}; }
  /// The same range, with +-infinity allowed where it lies inside.
  constexpr Bounds or_infinite() const noexcept {
    Bounds b = *this;
    b.finite = false;
    return b;
  }

  constexpr bool contains(Scalar v) const noexcept {
    if (finite && !(v - v == 0)) return false;  // NaN or infinite
    const bool above_lo = lo_open ? v > lo : v >= lo;
    const bool below_hi = hi_open ? v < hi : v <= hi;
    return above_lo && below_hi;
  }

  /// "in [1e-6, 1]", "> 0 s and finite", ">= 0", ...: what a ConfigError says.
  std::string text(const char* unit = "") const {
    const std::string u = unit && *unit ? std::string(" ") + unit : std::string();
    const bool has_lo = std::isfinite(lo);
    const bool has_hi = std::isfinite(hi);
    std::string t;
    if (has_lo && has_hi) {
      t = std::string("in ") + (lo_open ? "(" : "[") + number(lo) + ", " + number(hi) + (hi_open ? ")" : "]") + u;
    } else if (has_lo) {
      t = std::string(lo_open ? "> " : ">= ") + number(lo) + u;
    } else if (has_hi) {
      t = std::string(hi_open ? "< " : "<= ") + number(hi) + u;
    } else {
      t = "a number";
    }
    if (finite && !(has_lo && has_hi)) t += has_lo || has_hi ? " and finite" : "";
    if (finite && !has_lo && !has_hi) t = "finite";
    return t;
  }

  /// The shortest of %g's forms, without exponent padding: 1e-6, 1e12, 0.5.
  static std::string number(Scalar v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    std::string s(buf);
    for (const char* pad : {"e+0", "e+", "e-0"}) {
      const std::size_t at = s.find(pad);
      if (at != std::string::npos) s.replace(at, std::strlen(pad), pad[1] == '-' ? "e-" : "e");
    }
    return s;
  }
};

/// One parameter as its component describes it, once: visit_params passes
/// it with the field. Validation, the state file's fingerprint, the
/// tests' sweeps of extreme values and a program's options follow from it.
struct ParamInfo {
  const char* name;     ///< the field's name, as in the code
  const char* symbol;   ///< the dissertation's symbol or "" (k_bl, alpha_gf, ...)
  const char* meaning;  ///< one line
  const char* unit;     ///< "s", "rad", "1/s", "m", ... or "" for a pure number
  Bounds bounds;        ///< each value (each element of a vector) must lie in it
  /// For an enum: its values' names in order, '|' between them
  /// ("both|nearer"); the bounds are then [0, count - 1].
  const char* choices = "";
};

/// The Params of a policy that has none: describes no field.
struct NoParams {
  template <class V>
  friend void visit_params(const NoParams&, V&&) noexcept {}
};

/// A policy's name (`P::name`), passed to a parameter visitor beside its
/// Params, so that a fingerprint tells policies apart.
struct PolicyName {
  const char* value;
};

namespace detail {

/// Enables a hidden-friend visit_params for P = Params or const Params.
template <class P, class Params>
using if_params = std::enable_if_t<std::is_same_v<std::remove_const_t<P>, Params>, int>;

/// A visitor that prepends "prefix." to every parameter's name, for a
/// component's Params nested in another's (GaussianGain's bounds, a
/// controller's policies).
template <class V>
class PrefixedParams {
 public:
  PrefixedParams(V& inner, std::string prefix) : inner_(inner), prefix_(std::move(prefix)) {}
  template <class T>
  void operator()(const ParamInfo& info, T& field) {
    const std::string name = prefix_ + "." + info.name;
    ParamInfo named = info;
    named.name = name.c_str();
    inner_(named, field);
  }

 private:
  V& inner_;
  std::string prefix_;
};

/// visit_params of a nested Params, its names under "prefix.".
template <class Nested, class V>
void visit_nested(Nested& nested, const char* prefix, V& v) {
  PrefixedParams<V> prefixed(v, prefix);
  visit_params(nested, prefixed);
}

/// The name a ConfigError uses: "name (symbol)" or "name".
inline std::string param_label(const ParamInfo& info) {
  return info.symbol && *info.symbol ? std::string(info.name) + " (" + info.symbol + ")" : std::string(info.name);
}

/// "both or nearer" from "both|nearer".
inline std::string choices_text(const char* choices) {
  std::string s(choices);
  const std::size_t last = s.rfind('|');
  if (last != std::string::npos) s.replace(last, 1, " or ");
  for (std::size_t at = s.find('|'); at != std::string::npos; at = s.find('|')) s.replace(at, 1, ", ");
  return s;
}

/// Throws ConfigError for the first field of a Params outside its bounds:
/// "<where>: <name> (<symbol>) must be <bounds> (got <value>)".
class ParamCheck {
 public:
  explicit ParamCheck(const char* where) : where_(where) {}
  template <class T>
  void operator()(const ParamInfo& info, const T& field) const {
    if constexpr (std::is_enum_v<T>) {
      const auto v = static_cast<Index>(field);
      require(info.bounds.contains(static_cast<Scalar>(v)), where_, param_label(info).c_str(),
              choices_text(info.choices).c_str(), v);
    } else if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, PolicyName>) {
      // Every value is valid.
    } else if constexpr (std::is_arithmetic_v<T>) {
      require(info.bounds.contains(static_cast<Scalar>(field)), where_, param_label(info).c_str(),
              info.bounds.text(info.unit).c_str(), field);
    } else {
      const std::string name = param_label(info) + "[i]";
      for (Index i = 0; i < field.size(); ++i) {
        const Scalar v = field.derived().coeff(i);
        require(info.bounds.contains(v), where_, name.c_str(), info.bounds.text(info.unit).c_str(), v);
      }
    }
  }

 private:
  const char* where_;
};

/// A parameter visitor that accepts any field: used to check that a
/// policy's Params describe themselves (visit_params).
struct NullParamVisitor {
  template <class T>
  void operator()(const ParamInfo&, const T&) const noexcept {}
};

/// True if P has `static constexpr const char* name` and a
/// visit_params(P::Params&, v): what every policy provides so that it can
/// be validated, fingerprinted in a state file and swept in tests.
template <class P, class = void>
struct is_described : std::false_type {};
template <class P>
struct is_described<P, std::void_t<decltype(visit_params(std::declval<typename P::Params&>(),
                                                         std::declval<NullParamVisitor&>())),
                                   decltype(visit_params(std::declval<const typename P::Params&>(),
                                                         std::declval<NullParamVisitor&>()))>>
    : std::is_convertible<decltype(P::name), const char*> {};

/// Checks every field of p against its description (visit_params); a
/// component adds the rules that tie two fields together.
template <class P>
void check_params(const P& p, const char* where) {
  ParamCheck check(where);
  visit_params(p, check);
}

/// ParamCheck of a composition's own fields only (the names without a
/// '.'): its parts check theirs when they are built.
class OwnParamCheck {
 public:
  explicit OwnParamCheck(const char* where) : check_(where) {}
  template <class T>
  void operator()(const ParamInfo& info, const T& field) const {
    if (std::strchr(info.name, '.') == nullptr) check_(info, field);
  }

 private:
  ParamCheck check_;
};

template <class P>
void check_own_params(const P& p, const char* where) {
  OwnParamCheck check(where);
  visit_params(p, check);
}

}  // namespace detail

// What a policy of one's own uses to describe and check its Params
// (examples/custom_policy.cpp): if_params for its hidden-friend
// visit_params, visit_nested for a nested Params, check_params in its
// constructor.
using detail::check_params;
using detail::if_params;
using detail::visit_nested;

}  // namespace hurdle
