// SPDX-License-Identifier: MIT
/// @file
/// A conformance suite per concept that any model, the library's or a user's, can run with any test framework.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hurdle/cpg/concept.hpp"
#include "hurdle/learn/concept.hpp"
#include "hurdle/novelty/concept.hpp"
#include "hurdle/params.hpp"
#include "hurdle/predict/concept.hpp"
#include "hurdle/predict/rate_concept.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle::testing {

/// What a check found wrong, one line each; empty if the model conforms.
using Problems = std::vector<std::string>;

/// Global allocations so far, if the caller counts them (a replaced
/// operator new); an empty function skips the no-allocation checks.
using AllocationCounter = std::function<std::uint64_t()>;

// ---- parameters ----------------------------------------------------------------

/// One described field of a Params: its full name (nested parts joined by
/// '.'), its description, and a way to set every value of it.
struct Leaf {
  std::string name;
  ParamInfo info;
  bool is_real = false;     ///< a Scalar, or an Eigen vector of them
  bool is_integer = false;  ///< an Index or another integer
  bool is_enum = false;
  Index size = 1;  ///< values in it (an Eigen vector may hold none)
};

namespace detail {

struct LeafCollector {
  std::vector<Leaf> leaves;
  template <class T>
  static Index field_size(const T& field) {
    return field.size();
  }
  template <class T>
  void operator()(const ParamInfo& info, const T& field) {
    Leaf leaf{info.name, info};
    leaf.is_enum = std::is_enum_v<T>;
    leaf.is_integer = std::is_integral_v<T> && !std::is_same_v<T, bool>;
    leaf.is_real = std::is_floating_point_v<T> || std::is_base_of_v<Eigen::EigenBase<T>, T>;
    if constexpr (std::is_base_of_v<Eigen::EigenBase<T>, T>) leaf.size = field_size(field);
    (void)field;
    leaf.info.name = nullptr;  // info.name may not outlive the visit: leaf.name is the copy
    leaves.push_back(std::move(leaf));
  }
};

/// Sets every value of the leaf called `name` to v.
struct LeafSetter {
  const std::string& name;
  double v;
  bool found = false;
  template <class T>
  void operator()(const ParamInfo& info, T& field) {
    if (name != info.name) return;
    found = true;
    if constexpr (std::is_enum_v<T>) {
      field = static_cast<T>(static_cast<std::underlying_type_t<T>>(v));
    } else if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      field = static_cast<T>(v);
    } else if constexpr (std::is_base_of_v<Eigen::EigenBase<T>, T>) {
      field.setConstant(static_cast<typename T::Scalar>(v));
    }
  }
};

inline void add(Problems& out, std::string line) { out.push_back(std::move(line)); }

}  // namespace detail

/// Every field p's visit_params describes, in order.
template <class Params>
std::vector<Leaf> leaves(const Params& p) {
  detail::LeafCollector c;
  visit_params(p, c);
  return c.leaves;
}

/// Sets every value of the leaf called `name` (a vector: each element) to v;
/// false if p has no such leaf.
template <class Params>
bool set_leaf(Params& p, const std::string& name, double v) {
  detail::LeafSetter s{name, v};
  visit_params(p, s);
  return s.found;
}

/// Values just outside a leaf's bounds, and NaN (and +inf where the bounds
/// ask for finite values): each must be refused.
inline std::vector<double> outside_values(const Leaf& leaf) {
  const Bounds& b = leaf.info.bounds;
  std::vector<double> out;
  const double inf = std::numeric_limits<double>::infinity();
  if (leaf.size == 0) return out;
  if (leaf.is_real) {
    out.push_back(std::numeric_limits<double>::quiet_NaN());
    if (std::isfinite(b.lo)) out.push_back(b.lo_open ? b.lo : std::nextafter(b.lo, -inf));
    if (std::isfinite(b.hi)) out.push_back(b.hi_open ? b.hi : std::nextafter(b.hi, inf));
    if (b.finite && !std::isfinite(b.hi)) out.push_back(inf);
    if (b.finite && !std::isfinite(b.lo)) out.push_back(-inf);
  } else if (leaf.is_integer || leaf.is_enum) {
    if (std::isfinite(b.lo)) out.push_back(b.lo_open ? b.lo : b.lo - 1);
    if (std::isfinite(b.hi)) out.push_back(b.hi_open ? b.hi : b.hi + 1);
  }
  return out;
}

/// For every leaf of `defaults` and every value outside its bounds, make(p)
/// with that one field changed must throw ConfigError naming the field
/// (its last name) and its bounds. make builds the component from p.
template <class Params, class Make>
Problems check_bounds_refused(const Params& defaults, Make&& make) {
  Problems out;
  for (const Leaf& leaf : leaves(defaults)) {
    const std::string last = leaf.name.substr(leaf.name.rfind('.') + 1);
    for (const double v : outside_values(leaf)) {
      Params p = defaults;
      set_leaf(p, leaf.name, v);
      try {
        make(p);
        detail::add(out, leaf.name + " = " + std::to_string(v) + " was accepted");
      } catch (const ConfigError& e) {
        const std::string what = e.what();
        if (what.find(last) == std::string::npos)
          detail::add(out, leaf.name + " = " + std::to_string(v) + ": the error does not name it: " + what);
      } catch (...) {
        detail::add(out, leaf.name + " = " + std::to_string(v) + ": threw something other than ConfigError");
      }
    }
  }
  return out;
}

/// The defaults must be accepted, every field named once.
template <class Params, class Make>
Problems check_descriptions(const Params& defaults, Make&& make) {
  Problems out;
  try {
    make(defaults);
  } catch (const std::exception& e) {
    detail::add(out, std::string("the default Params are refused: ") + e.what());
  }
  const std::vector<Leaf> all = leaves(defaults);
  for (std::size_t a = 0; a < all.size(); ++a) {
    if (all[a].name.empty()) detail::add(out, "a field without a name");
    for (std::size_t b = a + 1; b < all.size(); ++b)
      if (all[a].name == all[b].name) detail::add(out, "the field " + all[a].name + " is described twice");
    if (all[a].info.meaning == nullptr || *all[a].info.meaning == '\0')
      detail::add(out, "the field " + all[a].name + " says nothing of its meaning");
  }
  return out;
}

// ---- state ---------------------------------------------------------------------

/// Every visited state value, flattened to doubles, by name.
struct Snapshot {
  std::vector<std::pair<std::string, std::vector<double>>> items;
  template <class T>
  void operator()(const char* name, const T& m, StateRule = StateRule::finite) {
    std::vector<double> v;
    if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
      v.push_back(static_cast<double>(m));
    } else {
      for (Index i = 0; i < m.size(); ++i) v.push_back(static_cast<double>(m.derived().coeff(i)));
    }
    items.emplace_back(name, std::move(v));
  }
  bool operator==(const Snapshot& o) const { return items == o.items; }
  bool operator!=(const Snapshot& o) const { return !(*this == o); }
};

/// The state of a model, through visit_state on a copy (some models visit
/// only non-const).
template <class T>
Snapshot snapshot(const T& model) {
  T copy = model;
  Snapshot s;
  copy.visit_state(s);
  return s;
}

/// Names unique and non-empty, every real finite.
inline Problems check_state(const Snapshot& s, const char* when) {
  Problems out;
  for (std::size_t a = 0; a < s.items.size(); ++a) {
    if (s.items[a].first.empty()) detail::add(out, std::string(when) + ": a state member without a name");
    for (std::size_t b = a + 1; b < s.items.size(); ++b)
      if (s.items[a].first == s.items[b].first)
        detail::add(out, std::string(when) + ": two state members called " + s.items[a].first);
    for (const double v : s.items[a].second)
      if (!std::isfinite(v)) {
        detail::add(out, std::string(when) + ": " + s.items[a].first + " is not finite");
        break;
      }
  }
  return out;
}

namespace detail {

inline void append(Problems& out, const Problems& more) { out.insert(out.end(), more.begin(), more.end()); }

/// A synthetic stride signal: u = [1, cos, sin, ...] of phase j, y from it.
inline Vector input_of(const GridShape& shape, Index j, Index stride) {
  Vector u(shape.inputs());
  u(0) = 1;
  const double a = 6.283185307179586 * (static_cast<double>(j) + 0.5) / static_cast<double>(shape.phases);
  for (Index k = 1; k < u.size(); ++k) u(k) = std::cos(a * static_cast<double>(k) + 0.1 * static_cast<double>(stride % 3));
  return u;
}

template <class F>
std::uint64_t allocations_of(const AllocationCounter& count, F&& f) {
  const std::uint64_t before = count ? count() : 0;
  f();
  return count ? count() - before : 0;
}

}  // namespace detail

// ---- the concepts --------------------------------------------------------------

/// Predictor P (hurdle/predict/concept.hpp): the parameter descriptions
/// and their bounds; each call refuses a bad phase and bad sizes and then
/// changes nothing; 20 strides of a synthetic signal leave a finite state
/// whose members are named once; no call allocates (given a counter); the
/// prechecked calls, if P has them, compute exactly what the checked ones do.
template <class P>
Problems check_predictor(const GridShape& shape, const typename P::Params& params = {},
                         const AllocationCounter& allocations = {}) {
  static_assert(is_predictor_v<P>, "check_predictor: P must model hurdle::Predictor (read hurdle/predict/concept.hpp)");
  Problems out;
  const auto make = [&](const typename P::Params& p) { P model(shape, p); };
  detail::append(out, check_descriptions(params, make));
  detail::append(out, check_bounds_refused(params, make));
  P p(shape, params);
  const Index ns = shape.sensors;
  Vector u = detail::input_of(shape, 0, 0), h(ns), d = Vector::Constant(ns, 0.1), mu = Vector::Constant(ns, 0.01);
  const Vector short_u = Vector::Ones(shape.inputs() + 1);
  Vector short_h(ns + 1);
  const Snapshot before = snapshot(p);
  const auto refused = [](Status s) { return s == Status::bad_phase || s == Status::bad_size; };
  if (!refused(p.observe(-1, u)) || !refused(p.observe(shape.phases, u)) || !refused(p.observe(0, short_u)))
    detail::add(out, "observe accepted a bad phase or size");
  if (!refused(p.predict(-1, u, h)) || !refused(p.predict(0, short_u, h)) || !refused(p.predict(0, u, short_h)))
    detail::add(out, "predict accepted a bad phase or size");
  if (!refused(p.learn(shape.phases, u, d, mu)) || !refused(p.learn(0, short_u, d, mu)) ||
      !refused(p.learn(0, u, Vector::Zero(ns + 1), mu)))
    detail::add(out, "learn accepted a bad phase or size");
  if (snapshot(p) != before) detail::add(out, "a refused call changed the state");
  if (p.max_rate(-1) != 0 || p.max_rate(shape.phases) != 0) detail::add(out, "max_rate of a bad phase is not 0");
  P twin(shape, params);  // the same inputs through the prechecked calls
  Vector twin_h(ns);
  bool same = true;
  std::uint64_t allocated = 0;
  for (Index stride = 0; stride < 20; ++stride) {
    for (Index j = 0; j < shape.phases; ++j) {
      u = detail::input_of(shape, j, stride);
      Status s[3];
      allocated += detail::allocations_of(allocations, [&] {
        s[0] = hurdle::detail::status_of([&] { return p.observe(j, u); });
        s[1] = hurdle::detail::status_of([&] { return p.predict(j, u, h); });
        d = Vector::Constant(ns, 0.5) - h;
        mu.setConstant(0.5 * p.max_rate(j));
        s[2] = hurdle::detail::status_of([&] { return p.learn(j, u, d, mu); });
      });
      if constexpr (predictor_has_prechecked_calls_v<P>) {
        using hurdle::detail::status_of;
        same = same && s[0] == status_of([&] { return twin.observe_prechecked(j, u); }) &&
               s[1] == status_of([&] { return twin.predict_prechecked(j, u, twin_h); }) && twin_h == h &&
               s[2] == status_of([&] { return twin.learn_prechecked(j, u, d, mu); });
      }
    }
  }
  if (!same || (predictor_has_prechecked_calls_v<P> && snapshot(twin) != snapshot(p)))
    detail::add(out, "the prechecked calls differ from the checked ones");
  if (allocated != 0) detail::add(out, "observe, predict or learn allocated " + std::to_string(allocated) + " times");
  if (p.weights().rows() != shape.inputs() || p.weights().cols() != shape.cells())
    detail::add(out, "weights() is not (n_f + 1) x cells");
  detail::append(out, check_state(snapshot(p), "after 20 strides"));
  return out;
}

/// RateSchedule S (hurdle/predict/rate_concept.hpp), as check_predictor.
template <class S>
Problems check_rate_schedule(const GridShape& shape, const typename S::Params& params = {},
                             const AllocationCounter& allocations = {}) {
  static_assert(is_rate_schedule_v<S>,
                "check_rate_schedule: S must model hurdle::RateSchedule (read hurdle/predict/rate_concept.hpp)");
  Problems out;
  const auto make = [&](const typename S::Params& p) { S model(shape, p); };
  detail::append(out, check_descriptions(params, make));
  detail::append(out, check_bounds_refused(params, make));
  S s(shape, params);
  const Index ns = shape.sensors;
  Vector d = Vector::Constant(ns, 0.05), mu(ns), short_mu(ns + 1);
  const Snapshot before = snapshot(s);
  const auto refused = [](Status st) { return st != Status::ok; };
  if (!refused(s.update(-1, d, 0.1, mu)) || !refused(s.update(0, Vector::Zero(ns + 1), 0.1, mu)) ||
      !refused(s.update(0, d, 0.1, short_mu)) || !refused(s.update(0, d, std::numeric_limits<Scalar>::quiet_NaN(), mu)))
    detail::add(out, "update accepted a bad phase, size or eta");
  if (snapshot(s) != before) detail::add(out, "a refused update changed the state");
  S twin(shape, params);  // the same errors through update_prechecked
  Vector twin_mu(ns);
  bool same = true;
  std::uint64_t allocated = 0;
  for (Index n = 0; n < 40 * shape.phases; ++n) {
    d.setConstant(n % 17 == 3 ? 0.8 : 0.02);
    allocated += detail::allocations_of(allocations, [&] { (void)s.update(n % shape.phases, d, 0.2, mu); });
    if (!((mu.array() >= 0).all() && (mu.array() <= 0.2 * 1.5).all())) {
      detail::add(out, "a rate outside [0, 1.5 eta]");
      break;
    }
    if constexpr (rate_has_prechecked_update_v<S>) {
      const Status st =
          hurdle::detail::status_of([&] { return twin.update_prechecked(n % shape.phases, d, 0.2, twin_mu); });
      same = same && st == Status::ok && twin_mu == mu;
    }
  }
  if (!same || (rate_has_prechecked_update_v<S> && snapshot(twin) != snapshot(s)))
    detail::add(out, "update_prechecked differs from update");
  if (allocated != 0) detail::add(out, "update allocated " + std::to_string(allocated) + " times");
  const Vector& beta = s.confidence();
  if (beta.size() != shape.cells() || !((beta.array() >= 0).all() && (beta.array() <= 1).all()))
    detail::add(out, "confidence() is not one value in [0, 1] per cell");
  detail::append(out, check_state(snapshot(s), "after 40 strides"));
  return out;
}

/// GainRule G (hurdle/novelty/concept.hpp), as check_predictor: gains stay
/// positive and finite whatever the errors, a non-finite one included.
template <class G>
Problems check_gain_rule(const GridShape& shape, const typename G::Params& params = {},
                         const AllocationCounter& allocations = {}) {
  static_assert(is_gain_rule_v<G>, "check_gain_rule: G must model hurdle::GainRule (read hurdle/novelty/concept.hpp)");
  Problems out;
  const auto make = [&](const typename G::Params& p) { G model(shape, p); };
  detail::append(out, check_descriptions(params, make));
  detail::append(out, check_bounds_refused(params, make));
  G g(shape, params);
  const Index ns = shape.sensors;
  Vector d = Vector::Constant(ns, 0.05), beta = Vector::Constant(ns, 0.5);
  const Snapshot before = snapshot(g);
  if (g.update(-1, d, beta) == Status::ok || g.update(0, Vector::Zero(ns + 1), beta) == Status::ok ||
      g.update(0, d, Vector::Zero(ns + 1)) == Status::ok)
    detail::add(out, "update accepted a bad phase or size");
  if (snapshot(g) != before) detail::add(out, "a refused update changed the state");
  G twin(shape, params);  // the same errors through update_prechecked
  std::uint64_t allocated = 0;
  for (Index n = 0; n < 40 * shape.phases; ++n) {
    d.setConstant(n % 7 == 0 ? 1e300 : (n % 5 == 0 ? 0.9 : 0.01));
    if (n % 11 == 0) d(0) = std::numeric_limits<Scalar>::quiet_NaN();
    allocated += detail::allocations_of(allocations, [&] { (void)g.update(n % shape.phases, d, beta); });
    if constexpr (gain_has_prechecked_update_v<G>) (void)twin.update_prechecked(n % shape.phases, d, beta);
  }
  if (gain_has_prechecked_update_v<G> && snapshot(twin) != snapshot(g))
    detail::add(out, "update_prechecked differs from update");
  if (allocated != 0) detail::add(out, "update allocated " + std::to_string(allocated) + " times");
  if (g.gains().size() != shape.cells() || !(g.gains().array() > 0).all())
    detail::add(out, "gains() is not one positive value per cell");
  detail::append(out, check_state(snapshot(g), "after 40 strides"));
  return out;
}

/// LearningMap M (hurdle/learn/concept.hpp), as check_predictor: a pattern
/// held and integrated, learning signals of both signs, bl finite.
template <class M>
Problems check_learning_map(const GridShape& shape, const typename M::Params& params = {},
                            const AllocationCounter& allocations = {}) {
  static_assert(is_learning_map_v<M>, "check_learning_map: M must model hurdle::LearningMap (read hurdle/learn/concept.hpp)");
  Problems out;
  const auto make = [&](const typename M::Params& p) { M model(shape, p); };
  detail::append(out, check_descriptions(params, make));
  detail::append(out, check_bounds_refused(params, make));
  M m(shape, params);
  const Index ns = shape.sensors;
  Vector o = Vector::Constant(ns, 0.3);
  const Snapshot before = snapshot(m);
  if (m.set_novelty(-1, o) == Status::ok || m.set_novelty(0, Vector::Zero(ns + 1)) == Status::ok ||
      m.integrate(shape.phases, 1e-3) == Status::ok || m.integrate(0, -1.0) == Status::ok ||
      m.integrate(0, std::numeric_limits<Scalar>::quiet_NaN()) == Status::ok)
    detail::add(out, "set_novelty or integrate accepted a bad phase, size or dt");
  if (snapshot(m) != before) detail::add(out, "a refused call changed the state");
  std::uint64_t allocated = 0;
  for (Index t = 0; t < 4000; ++t) {
    const Index j = (t / 25) % shape.phases;
    allocated += detail::allocations_of(allocations, [&] {
      if (t % 25 == 0) (void)m.set_novelty(j, (t / 25) % 7 == 2 ? o : Vector::Zero(ns));
      (void)m.integrate(j, 1e-3);
      if (t % 500 == 499) (void)m.learn(t % 1000 == 499 ? 1 : -1);
    });
  }
  if (allocated != 0) detail::add(out, "set_novelty, integrate or learn allocated " + std::to_string(allocated) + " times");
  if (!std::isfinite(m.output())) detail::add(out, "output() is not finite");
  detail::append(out, check_state(snapshot(m), "after 4 s"));
  return out;
}

/// PatternGenerator C (hurdle/cpg/concept.hpp), as check_predictor:
/// bad dt, leg and values refused; 5 s of 1 ms ticks keep the set-points
/// finite and the stride phase in [0, 1).
template <class C>
Problems check_pattern_generator(const typename C::Params& params = {}, const AllocationCounter& allocations = {}) {
  static_assert(is_pattern_generator_v<C>,
                "check_pattern_generator: C must model hurdle::PatternGenerator (read hurdle/cpg/concept.hpp)");
  Problems out;
  const auto make = [&](const typename C::Params& p) { C model(p); };
  detail::append(out, check_descriptions(params, make));
  detail::append(out, check_bounds_refused(params, make));
  C c(params);
  Vector q(2 * kLegCount), short_q(2 * kLegCount - 1);
  const Snapshot before = snapshot(c);
  const auto refused = [](auto s) { return static_cast<Status>(s) != Status::ok; };
  if (!refused(c.step(0.0)) || !refused(c.step(-1e-3)) || !refused(c.step(std::numeric_limits<Scalar>::quiet_NaN())) ||
      !refused(c.joint_targets(short_q)) || !refused(c.set_leg_boost(kLegCount, 0.1, 0.1)) ||
      !refused(c.set_stride_modulation(std::numeric_limits<Scalar>::infinity())))
    detail::add(out, "a bad dt, size, leg or value was accepted");
  if (snapshot(c) != before) detail::add(out, "a refused call changed the state");
  std::uint64_t allocated = 0;
  for (Index t = 0; t < 5000; ++t) {
    allocated += detail::allocations_of(allocations, [&] {
      (void)c.set_stride_modulation(0.02 * std::sin(0.001 * static_cast<double>(t)));
      (void)c.step(1e-3);
      (void)c.set_leg_boost(kRightFore, t % 1000 < 200 ? 0.1 : 0.0, 0.0);
      (void)c.joint_targets(q);
    });
    const Scalar phase = c.stride_phase();
    if (!q.allFinite() || !(phase >= 0 && phase < 1)) {
      detail::add(out, "a set-point not finite or a stride phase outside [0, 1)");
      break;
    }
  }
  if (allocated != 0) detail::add(out, "the tick's calls allocated " + std::to_string(allocated) + " times");
  detail::append(out, check_state(snapshot(c), "after 5 s"));
  return out;
}

}  // namespace hurdle::testing
