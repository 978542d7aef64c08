// SPDX-License-Identifier: MIT
/// @file
/// Misuse of every public update call: wrong sizes, phase -1 and n_p, bad dt
/// and extreme values. Each must return the status naming the fault and
/// leave the learned state bit for bit as it was (a snapshot through
/// visit_state before and after). Run with and without -DNDEBUG under the
/// sanitizers (.ci/sanitizers): the checks must not depend on assertions.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <hurdle/hurdle.hpp>
#include <hurdle/io/state_file.hpp>

#include <unistd.h>

#include "support/catch.hpp"
#include "support/status.hpp"

using namespace hurdle;
using hurdle_test::ok;

namespace {

constexpr Scalar kNaN = std::numeric_limits<Scalar>::quiet_NaN();
constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();

/// Every visited member flattened to doubles, by name.
struct Snapshot {
  std::vector<std::pair<std::string, std::vector<double>>> items;
  template <class T>
  void operator()(const char* name, const T& m, hurdle::StateRule = hurdle::StateRule::finite) {
    std::vector<double> v;
    if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
      v.push_back(static_cast<double>(m));
    } else {
      for (Index i = 0; i < m.size(); ++i) v.push_back(m.data()[i]);
    }
    items.emplace_back(name, std::move(v));
  }
  bool operator==(const Snapshot& o) const { return items == o.items; }
};

/// A copy is visited: some visit_state overloads are non-const only.
template <class T>
Snapshot snapshot(T copy) {
  Snapshot s;
  copy.visit_state(s);
  return s;
}

template <class T>
bool all_finite(const T& obj) {
  for (const auto& item : snapshot(obj).items)
    for (double v : item.second)
      if (!std::isfinite(v)) return false;
  return true;
}

Vector filled(Index n, Scalar v) { return Vector::Constant(n, v); }

Vector input(Index features, Scalar x) {
  Vector u = Vector::Constant(features + 1, x);
  u(0) = 1.0;
  return u;
}

const GridShape kShape{3, 4, 2};  // n_s = 3, n_p = 4, n_f = 2: u has 3 values

template <class P>
P primed_predictor() {
  P p(kShape, typename P::Params{});
  Vector h(3), mu = filled(3, 0.3 * p.max_rate(0));
  for (int n = 0; n < 6; ++n) {
    const Index j = n % 4;
    const Vector u = input(2, 0.1 * n);
    REQUIRE(ok(p.observe(j, u)));
    REQUIRE(ok(p.predict(j, u, h)));
    const Vector d = filled(3, 0.5) - h;
    REQUIRE(ok(p.learn(j, u, d, mu)));
  }
  return p;
}

}  // namespace

namespace {

/// A snapshot without one member (a counter a refusal is meant to move).
Snapshot without(Snapshot s, const std::string& name) {
  s.items.erase(std::remove_if(s.items.begin(), s.items.end(), [&](const auto& item) { return item.first == name; }),
                s.items.end());
  return s;
}

Vector values(std::initializer_list<Scalar> v) {
  Vector out(static_cast<Index>(v.size()));
  Index k = 0;
  for (Scalar x : v) out(k++) = x;
  return out;
}

}  // namespace

TEST_CASE("the raw layer refuses bad bins - sizes and values - and changes nothing but the count", "[misuse][raw]") {
  StrideDivider raw(kShape, StrideDivider::Params{});  // n_s 3, n_p 4, n_f 2; running maximum
  REQUIRE_FALSE(raw.add(0.10, values({1, 2}), values({0.2, 0.4, 0.6})));  // bin 0, entered part-way
  REQUIRE_FALSE(raw.add(0.30, values({2, 4}), values({0.4, 0.4, 0.4})));  // bin 1, entered normally
  REQUIRE_FALSE(raw.add(0.35, values({4, 8}), values({0.8, 0.4, 0.2})));
  const Snapshot before = without(snapshot(raw), "rejected_samples");
  const Vector f = values({1, 1}), r = values({5, 5, 5});  // a running maximum of 5 would show in the record
  Index refused = 0;
  auto refuses = [&](bool published, Status why) {
    ++refused;
    CHECK_FALSE(published);
    CHECK(raw.last_status() == why);
    CHECK(raw.rejected_samples() == refused);
  };
  // take(): a bin outside [0, n_p), a bin that is not the phase's, a phase outside [0, 1).
  for (Index bin : {Index{-1}, Index{4}, Index{0}, Index{2}, std::numeric_limits<Index>::max()})
    refuses(raw.take(bin, 0.35, f, r), Status::bad_phase);
  for (Scalar phase : {-0.1, 1.0, 1.35, kNaN, kInf}) refuses(raw.take(1, phase, f, r), Status::bad_phase);
  // Sizes: the features without one, with one more, empty; ranges likewise.
  for (Index n : {Index{0}, Index{1}, Index{3}}) {
    refuses(raw.add(0.35, Vector::Ones(n), r), Status::bad_size);
    refuses(raw.take(1, 0.35, Vector::Ones(n), r), Status::bad_size);
  }
  for (Index n : {Index{0}, Index{2}, Index{4}}) {
    refuses(raw.add(0.35, f, Vector::Ones(n)), Status::bad_size);
    refuses(raw.take(1, 0.35, f, Vector::Ones(n)), Status::bad_size);
  }
  // Values: a non-finite stride phase, feature or range, a negative range.
  refuses(raw.add(kNaN, f, r), Status::bad_value);
  refuses(raw.add(-kInf, f, r), Status::bad_value);
  refuses(raw.add(0.35, values({kNaN, 1}), r), Status::bad_value);
  refuses(raw.add(0.35, f, values({5, kInf, 5})), Status::bad_value);
  refuses(raw.take(1, 0.35, f, values({5, 5, -1e-9})), Status::bad_value);
  CHECK(without(snapshot(raw), "rejected_samples") == before);

  // Bin 2 publishes bin 1 from its two accepted ticks only: features
  // (2 + 4) / 2, (4 + 8) / 2; ranges (0.6, 0.4, 0.3) over the running
  // maxima of the accepted ticks, (0.8, 0.4, 0.6).
  REQUIRE(raw.add(0.55, values({0, 0}), values({0.1, 0.1, 0.1})));
  CHECK(raw.last_status() == Status::ok);
  CHECK(raw.completed_phase() == 1);
  CHECK(raw.features() == values({3, 6}));
  CHECK(raw.ranges()(0) == Approx(0.6 / 0.8));
  CHECK(raw.ranges()(1) == Approx(1.0));
  CHECK(raw.ranges()(2) == Approx(0.3 / 0.6));
  CHECK(raw.rejected_samples() == refused);
}

TEST_CASE("the raw layer refuses a tick whose phase sum would overflow", "[misuse][raw]") {
  constexpr Scalar kMax = std::numeric_limits<Scalar>::max();
  for (int which = 0; which < 2; ++which) {
    StrideDivider raw(kShape, StrideDivider::Params{});
    const Vector f = which == 0 ? filled(2, kMax) : filled(2, 1.0);
    const Vector r = which == 1 ? filled(3, kMax) : filled(3, 1.0);
    REQUIRE_FALSE(raw.add(0.1, f, r));  // one value near DBL_MAX fits
    CHECK(raw.last_status() == Status::ok);
    const Snapshot before = without(snapshot(raw), "rejected_samples");
    CHECK_FALSE(raw.add(0.1, f, r));  // two do not: refused, not summed to inf
    CHECK(raw.last_status() == Status::non_finite);
    CHECK(raw.rejected_samples() == 1);
    CHECK(without(snapshot(raw), "rejected_samples") == before);
    // A new bin starts its sums afresh, so the same values fit there.
    CHECK_FALSE(raw.add(0.3, f, r));
    CHECK(raw.last_status() == Status::ok);
    CHECK(all_finite(raw));
  }
}

TEST_CASE("the controller counts a tick the raw layer cannot sum as out of range", "[misuse][controller][raw]") {
  // Limits that admit values near DBL_MAX: the second such tick of a phase
  // would make its sum inf, so the raw layer refuses it and the tick says so.
  Controller<>::Params p;
  p.shape = GridShape{2, 4, 2};
  p.max_feature = std::numeric_limits<Scalar>::max();
  Controller<> c(p);
  Vector q(8);
  const Vector features = filled(2, 0.9 * std::numeric_limits<Scalar>::max()), ranges = filled(2, 0.5);
  CHECK(c.tick(features, ranges, TickInput{}, q).status == TickStatus::ok);
  const TickResult second = c.tick(features, ranges, TickInput{}, q);
  CHECK(second.status == TickStatus::out_of_range);
  CHECK(c.out_of_range_samples() == 1);
  CHECK(c.raw().rejected_samples() == 1);
  CHECK(all_finite(c));
  CHECK(q.allFinite());
}

TEST_CASE("index accessors give an empty or NaN answer for an index outside their range", "[misuse]") {
  HopfCpg cpg(HopfCpg::Params{});
  for (Index leg : {Index{-1}, Index{kLegCount}, std::numeric_limits<Index>::max()}) {
    CHECK_FALSE(cpg.in_swing(leg));
    CHECK(std::isnan(cpg.leg_phase(leg)));
  }
  CHECK(cpg.leg_phase(kRightFore) == cpg.stride_phase());
  StmMap map(kShape, StmMap::Params{});
  for (Index j : {Index{-1}, Index{4}}) CHECK(std::isnan(map.synapse(j)));
  CHECK(map.synapse(3) == 0.0);
  DetectionStage<Lms, ConfidenceRate, GaussianGain> stage(kShape, {});
  for (Index j : {Index{-1}, Index{4}, std::numeric_limits<Index>::min()}) CHECK(stage.phase_detections(j).size() == 0);
  CHECK(stage.phase_detections(3).size() == 3);
}

TEMPLATE_TEST_CASE("a predictor refuses bad phases and sizes and changes nothing", "[misuse][predict]", Lms, Nlms,
                   Newton, Rls) {
  TestType p = primed_predictor<TestType>();
  const Snapshot before = snapshot(p);
  const Vector u = input(2, 0.2), d = filled(3, 0.1), mu = filled(3, 0.2);
  Vector h = filled(3, 7.0);
  for (Index j : {Index{-1}, Index{4}, std::numeric_limits<Index>::min(), std::numeric_limits<Index>::max()}) {
    CHECK(p.observe(j, u) == Status::bad_phase);
    CHECK(p.predict(j, u, h) == Status::bad_phase);
    CHECK(p.learn(j, u, d, mu) == Status::bad_phase);
    CHECK(p.max_rate(j) == 0.0);
  }
  // u without its bias (n_f values), one too many, empty; short and long d, mu, h.
  for (Index n : {Index{0}, Index{2}, Index{4}}) {
    const Vector bad = Vector::Ones(n);
    CHECK(p.observe(0, bad) == Status::bad_size);
    CHECK(p.predict(0, bad, h) == Status::bad_size);
    CHECK(p.learn(0, bad, d, mu) == Status::bad_size);
  }
  for (Index n : {Index{0}, Index{2}, Index{4}}) {
    const Vector bad = Vector::Ones(n);
    Vector out = filled(n, 7.0);
    CHECK(p.predict(0, u, out) == Status::bad_size);
    CHECK(out == filled(n, 7.0));
    CHECK(p.learn(0, u, bad, mu) == Status::bad_size);
    CHECK(p.learn(0, u, d, bad) == Status::bad_size);
  }
  CHECK(h == filled(3, 7.0));
  CHECK(snapshot(p) == before);
}

TEMPLATE_TEST_CASE("a predictor fed extreme inputs refuses or stays finite", "[misuse][predict]", Lms, Nlms, Newton,
                   Rls) {
  // 50 iterations at |x| = 1e20, 1e100, 1e200 and DBL_MAX: every call is ok
  // or refused, and a refusal changes nothing; the state stays finite.
  for (Scalar x : {1e20, 1e100, 1e200, std::numeric_limits<Scalar>::max()}) {
    TestType p = primed_predictor<TestType>();
    Vector h(3);
    for (int n = 0; n < 50; ++n) {
      const Index j = n % 4;
      const Vector u = input(2, n % 2 == 0 ? x : -0.5 * x);
      const Snapshot before = snapshot(p);
      const Status o = p.observe(j, u);
      CHECK((o == Status::ok || o == Status::non_finite));
      if (o != Status::ok) {
        CHECK(snapshot(p) == before);
        continue;
      }
      if (!ok(p.predict(j, u, h))) continue;
      if (!h.allFinite()) continue;  // the stage refuses a non-finite error itself
      const Vector d = filled(3, 0.5) - h;
      const Snapshot observed = snapshot(p);
      const Status l = p.learn(j, u, d, filled(3, 0.5 * p.max_rate(j)));
      CHECK((l == Status::ok || l == Status::non_finite));
      if (l != Status::ok) CHECK(snapshot(p) == observed);
    }
    CHECK(all_finite(p));
  }
}

TEMPLATE_TEST_CASE("an inverse Hessian update whose entries would overflow is refused before it writes", "[misuse][predict]",
                   Newton, Rls) {
  // Found by fuzzing: after one ordinary input, u = [1, -1e100, -1e100]
  // repeated. Each rank-1 term alone fits, but their cancellation leaves
  // P_j with entries ~1e158 on the second update, and the third took them
  // past DBL_MAX (-inf, status ok). Refused or finite, never both written.
  TestType p(kShape, typename TestType::Params{});
  const Vector d = filled(3, 0.5), mu = filled(3, 1.0);
  Vector u(3);
  u << 1, -1.9607537956816967, 0.47220569161516757;
  REQUIRE(ok(p.observe(0, u)));
  REQUIRE(ok(p.learn(0, u, d, mu)));
  u << 1, -1e100, -1e100;
  for (int n = 0; n < 6; ++n) {
    const Snapshot before = snapshot(p);
    const Status o = p.observe(0, u);
    CHECK((o == Status::ok || o == Status::non_finite));
    if (o != Status::ok) {
      CHECK(snapshot(p) == before);
      continue;
    }
    const Snapshot observed = snapshot(p);
    const Status l = p.learn(0, u, d, mu);
    CHECK((l == Status::ok || l == Status::non_finite));
    if (l != Status::ok) CHECK(snapshot(p) == observed);
    CHECK(p.inverse_hessian(0).allFinite());
  }
  CHECK(all_finite(p));
}

TEST_CASE("Newton refuses learn without observe - the step it would take diverges", "[misuse][predict][newton]") {
  // Without the Hessian update the step is P u d with P = p0 I = 1e3 I: at
  // u = [1, 1, 1] it moves h by 3e3 d, overshooting by a factor ~3e3.
  Newton p(kShape, Newton::Params{});
  const Vector u = input(2, 1.0), d = filled(3, 0.5), mu = filled(3, 1.0);
  const Snapshot fresh = snapshot(p);
  CHECK(p.learn(0, u, d, mu) == Status::bad_order);
  CHECK(snapshot(p) == fresh);
  REQUIRE(ok(p.observe(0, u)));
  CHECK(p.learn(1, u, d, mu) == Status::bad_order);  // observed phase 0, not 1
  REQUIRE(ok(p.learn(0, u, d, mu)));
  CHECK(p.learn(0, u, d, mu) == Status::bad_order);  // one learn per observe
}

TEMPLATE_TEST_CASE("a rate schedule refuses bad phases - sizes and values", "[misuse][rate]", ConstantRate,
                   ConfidenceRate) {
  TestType s(kShape, typename TestType::Params{});
  Vector mu = filled(3, 7.0);
  REQUIRE(ok(s.update(1, filled(3, 0.1), 0.5, mu)));
  const Snapshot before = snapshot(s);
  mu = filled(3, 7.0);
  CHECK(s.update(-1, filled(3, 0.1), 0.5, mu) == Status::bad_phase);
  CHECK(s.update(4, filled(3, 0.1), 0.5, mu) == Status::bad_phase);
  CHECK(s.update(0, filled(2, 0.1), 0.5, mu) == Status::bad_size);
  CHECK(s.update(0, filled(4, 0.1), 0.5, mu) == Status::bad_size);
  Vector short_mu = filled(2, 7.0);
  CHECK(s.update(0, filled(3, 0.1), 0.5, short_mu) == Status::bad_size);
  for (Scalar eta : {kNaN, kInf, -1.0}) CHECK(s.update(0, filled(3, 0.1), eta, mu) == Status::bad_value);
  CHECK(mu == filled(3, 7.0));
  CHECK(short_mu == filled(2, 7.0));
  CHECK(snapshot(s) == before);
}

TEST_CASE("the confidence schedule takes a non-finite error as the largest - and stays finite", "[misuse][rate]") {
  // e is clamped to 1 (Eq. 3.19), so a NaN or inf error counts as e = 1:
  // beta <- alpha1 (1 - 1)^2 beta + alpha2 eps = alpha2 eps(1), and mu =
  // eta (1 - beta_before) = eta on the first iteration.
  ConfidenceRate s(kShape, ConfidenceRate::Params{});
  Vector mu = filled(3, 7.0);
  REQUIRE(ok(s.update(0, (Vector(3) << kNaN, kInf, -kInf).finished(), 0.5, mu)));
  CHECK(mu == filled(3, 0.5));
  CHECK(s.mean_error().segment(0, 3) == filled(3, 1.0));
  const Scalar beta = 0.2 * experience(1.0);
  CHECK(s.confidence()(0) == Approx(beta).epsilon(1e-15));
  CHECK(all_finite(s));
  // Four finite iterations later the window (N = 5) still holds the DBL_MAX: e = 1.
  for (int n = 0; n < 4; ++n) REQUIRE(ok(s.update(0, filled(3, 0.0), 0.5, mu)));
  CHECK(s.mean_error().segment(0, 3) == filled(3, 1.0));
  REQUIRE(ok(s.update(0, filled(3, 0.0), 0.5, mu)));  // the fifth pushes it out
  CHECK(s.mean_error().segment(0, 3) == filled(3, 0.0));
}

TEMPLATE_TEST_CASE("a gain rule refuses bad phases - sizes and values", "[misuse][novelty]", GaussianGain,
                   ConfidenceGain) {
  TestType g(kShape, typename TestType::Params{});
  REQUIRE(ok(g.update(2, filled(3, 0.3), filled(3, 0.9))));
  const Vector gains = g.gains();
  CHECK(g.update(-1, filled(3, 0.3), filled(3, 0.9)) == Status::bad_phase);
  CHECK(g.update(4, filled(3, 0.3), filled(3, 0.9)) == Status::bad_phase);
  CHECK(g.update(0, filled(2, 0.3), filled(3, 0.9)) == Status::bad_size);
  CHECK(g.update(0, filled(3, 0.3), filled(2, 0.9)) == Status::bad_size);  // short beta: was a heap read
  CHECK(g.update(0, filled(3, 0.3), Vector()) == Status::bad_size);
  if constexpr (std::is_same_v<TestType, ConfidenceGain>) {
    CHECK(g.update(0, filled(3, 0.3), filled(3, kNaN)) == Status::bad_value);
  }
  CHECK(g.gains() == gains);
  if constexpr (std::is_same_v<TestType, GaussianGain>) {
    // A NaN or infinite error is the largest surprise: F = -1/2, so
    // g <- g - g alpha_gf / 2 (Eq. 3.22), as for a huge finite error.
    REQUIRE(ok(g.update(0, (Vector(3) << kNaN, kInf, 1e300).finished(), filled(3, 0.9))));
    const auto& b = g.params().bounds;
    const Scalar expected = std::clamp(gains(0) * (1.0 - 0.5 * b.rate), b.min_gain, b.max_gain);
    CHECK(g.gains()(0) == Approx(expected).epsilon(1e-15));
    CHECK(g.gains()(1) == g.gains()(0));
    CHECK(g.gains()(2) == g.gains()(0));
  }
}

TEST_CASE("the map refuses bad phases - sizes - values and dt", "[misuse][learn]") {
  StmMap m(kShape, StmMap::Params{});
  REQUIRE(ok(m.set_novelty(1, filled(3, 0.4))));
  REQUIRE(ok(m.integrate(1, 1e-3)));
  const Snapshot before = snapshot(m);
  for (Index j : {Index{-1}, Index{4}}) {
    CHECK(m.set_novelty(j, filled(3, 0.4)) == Status::bad_phase);
    CHECK(m.integrate(j, 1e-3) == Status::bad_phase);
  }
  CHECK(m.set_novelty(0, filled(2, 0.4)) == Status::bad_size);
  CHECK(m.set_novelty(0, filled(4, 0.4)) == Status::bad_size);
  CHECK(m.set_novelty(0, filled(3, kInf)) == Status::bad_value);
  for (Scalar dt : {0.0, -1e-3, kNaN, kInf, -kInf}) CHECK(m.integrate(0, dt) == Status::bad_dt);
  CHECK(snapshot(m) == before);
  // Any finite dt is one closed-form step: 1e300 s decays everything and stays finite.
  CHECK(ok(m.integrate(0, 1e300)));
  CHECK(all_finite(m));
}

TEST_CASE("the CPG refuses any dt outside 0 < dt <= 1 s at once - no hang - no overflow", "[misuse][cpg]") {
  HopfCpg cpg(HopfCpg::Params{});
  REQUIRE(ok(cpg.step(1e-3)));
  const Snapshot before = snapshot(cpg);
  for (Scalar dt : {1e6, 1e300, std::numeric_limits<Scalar>::max(), kInf, kNaN, -1.0, 0.0, -0.0,
                    std::nextafter(HopfCpg::kMaxDt, 2.0)}) {
    CHECK(cpg.step(dt) == Status::bad_dt);
  }
  CHECK(snapshot(cpg) == before);
  Vector q7 = filled(7, 7.0), q9 = filled(9, 7.0);
  CHECK(cpg.joint_targets(q7) == Status::bad_size);
  CHECK(cpg.joint_targets(q9) == Status::bad_size);
  CHECK(q7 == filled(7, 7.0));
  CHECK(q9 == filled(9, 7.0));
  CHECK(cpg.set_leg_boost(-1, 0.1, 0.1) == Status::bad_phase);
  CHECK(cpg.set_leg_boost(kLegCount, 0.1, 0.1) == Status::bad_phase);
  CHECK(cpg.set_leg_boost(0, kNaN, 0.1) == Status::bad_value);
  CHECK(cpg.set_stride_modulation(kInf) == Status::bad_value);
  CHECK(snapshot(cpg) == before);
  // The bound itself is a step: ceil(1 s / 1 ms) = 1000 sub-steps.
  CHECK(ok(cpg.step(HopfCpg::kMaxDt)));
  CHECK(all_finite(cpg));
}

TEST_CASE("the CPG's setters refuse an angle beyond its bound - so every set-point stays finite", "[misuse][cpg]") {
  HopfCpg cpg(HopfCpg::Params{});
  const Snapshot before = snapshot(cpg);
  const Scalar huge = 0.6 * std::numeric_limits<Scalar>::max();  // two of them overflow
  const Scalar a = HopfCpg::kMaxAngle;
  CHECK(cpg.set_amplitudes(0, huge, 0.1) == Status::bad_value);
  CHECK(cpg.set_amplitudes(0, 0.1, std::nextafter(a, 2 * a)) == Status::bad_value);
  CHECK(cpg.set_offsets(0, -huge, 0.0) == Status::bad_value);
  CHECK(cpg.set_offsets(-1, 0.0, 0.0) == Status::bad_phase);
  CHECK(cpg.set_leg_boost(0, huge, 0.0) == Status::bad_value);
  CHECK(cpg.set_leg_boost(0, 0.0, -std::nextafter(2 * a, 4 * a)) == Status::bad_value);
  CHECK(cpg.set_stride_modulation(huge) == Status::bad_value);
  CHECK(cpg.set_stride_modulation(std::nextafter(-a, -2 * a)) == Status::bad_value);
  CHECK(snapshot(cpg) == before);
  // Everything at its bound: |q| <= |offset| + (base + boost + modulation) r
  // with r <= 10, i.e. <= 100 + 400 * 10 rad, for every tick.
  for (Index leg = 0; leg < kLegCount; ++leg) {
    REQUIRE(cpg.set_amplitudes(leg, a, a) == Status::ok);
    REQUIRE(cpg.set_offsets(leg, a, -a) == Status::ok);
    REQUIRE(ok(cpg.set_leg_boost(leg, 2 * a, 2 * a)));
  }
  REQUIRE(ok(cpg.set_stride_modulation(a)));
  Vector q(8);
  for (int t = 0; t < 2000; ++t) {
    REQUIRE(ok(cpg.step(1e-3)));
    REQUIRE(ok(cpg.joint_targets(q)));
    REQUIRE(q.allFinite());
    REQUIRE(q.cwiseAbs().maxCoeff() <= 100 + 400 * 10);
  }
  CHECK(state_rule_break(cpg).empty());  // a state the setters reach is one a file may hold
}

namespace {
/// Writes value into the first element of the state member named member.
struct SetFirstValue {
  const char* member;
  Scalar value;
  template <class T>
  void operator()(const char* name, T& m, StateRule = StateRule::finite) {
    if (std::string(name) != member) return;
    if constexpr (std::is_same_v<T, Scalar>) m = value;
    if constexpr (std::is_same_v<T, HopfCpg::Vector4>) m(0) = value;
  }
};
}  // namespace

TEST_CASE("a CPG state member that holds a parameter is checked against that parameter's bounds", "[misuse][cpg][io]") {
  // hip_base holds the hip_amplitude parameter, duty_factor the gait's: the
  // value a constructor refuses is the value a loaded state is refused for,
  // and the rule names the same range.
  HopfCpg::Params p;
  p.hip_amplitude(0) = 150;  // past kMaxAngle = 100 rad
  CHECK_THROWS_AS(HopfCpg(p), ConfigError);
  p.hip_amplitude(0) = 0.3;
  p.gait.duty_factor = 1.0;
  CHECK_THROWS_AS(HopfCpg(p), ConfigError);

  const auto after = [](const char* member, Scalar value) {
    HopfCpg cpg{HopfCpg::Params{}};
    SetFirstValue set{member, value};
    cpg.visit_state(set);
    return state_rule_break(cpg);
  };
  CHECK(after("hip_base", 0.3).empty());
  CHECK(after("hip_base", 150) == "hip_base (in [0, 100])");
  CHECK(after("duty_factor", 1.0) == "duty_factor (in (0, 1))");
  CHECK(after("x", 10.5) == "x (in [-10, 10])");
  CHECK(after("time", -1) == "time (>= 0 and finite)");
  // A rule tying two members together: a period shorter than 20 sub-steps.
  CHECK(after("period", 0.01) == "cpg.period (>= 20 max_substep)");
}

TEST_CASE("a gait whose faster half-cycle the sub-step cannot resolve is refused - every accepted one stays finite",
          "[misuse][cpg]") {
  // Found by fuzzing: duty factor 0.012 at T = 0.2 s was accepted (both rates
  // positive) and the CPG went NaN within a second. Its stance lasts
  // 0.0024 s, under 3 sub-steps of 1 ms: explicit RK4 cannot follow it.
  HopfCpg::Params p;
  p.period = 0.2;
  p.gait = Gait{0.01, 0.75};
  CHECK_THROWS_AS(HopfCpg(p), ConfigError);
  p.gait = Gait::walk();
  HopfCpg cpg(p);
  CHECK(cpg.set_gait(Gait{0.01, 0.75}) == Status::bad_value);
  CHECK(cpg.set_gait(Gait{0.99, 0.75}) == Status::bad_value);
  // Duty factor 0.05 at 0.2 s: the time-exact stance rate, by hand from
  // beta T = pi a + c (pi - eps), (1 - beta) T = pi a + c eps, eps ~ 2 ln 2 / b
  // = 0.0277: c = -0.0583, a = 0.0610, 1 / (a + c) ~ 376 rad/s, 0.38 rad per
  // 1 ms sub-step: accepted.
  p.gait = Gait{0.05, 0.75};
  CHECK_NOTHROW(HopfCpg(p));
  // Whatever a grid of duty factors and periods the CPG accepts, 10 s of it stay finite.
  int accepted = 0;
  for (Scalar period : {0.02, 0.05, 0.2, 1.0}) {
    for (Scalar duty : {0.01, 0.02, 0.05, 0.1, 0.5, 0.9, 0.95, 0.98, 0.99}) {
      HopfCpg::Params q;
      q.period = period;
      q.gait = Gait{duty, 0.75};
      bool constructed = true;
      try {
        HopfCpg c(q);
        Vector targets(8);
        for (int t = 0; t < 20; ++t) {
          REQUIRE(ok(c.step(0.5)));
          REQUIRE(ok(c.joint_targets(targets)));
          REQUIRE(targets.allFinite());
        }
      } catch (const ConfigError&) {
        constructed = false;
      }
      accepted += constructed ? 1 : 0;
    }
  }
  CHECK(accepted >= 12);  // the walk-like middle of the grid is accepted at every period
}

TEST_CASE("the reflex refuses a bad dt and changes nothing", "[misuse][cpg][reflex]") {
  StepOverReflex r(StepOverReflex::Params{});
  REQUIRE(r.arm_from_detection());
  const Snapshot before = snapshot(r);
  for (Scalar dt : {kNaN, -1e-3, 0.0, kInf}) {
    const ReflexBoost b = r.update(dt, 0.01, 0.07, true);  // a lift-off that would fire it
    CHECK(b.status == Status::bad_dt);
    CHECK(b.hip == 0.0);
    CHECK(b.knee == 0.0);
  }
  CHECK(snapshot(r) == before);
  // The same lift-off with a valid dt fires it.
  CHECK(r.update(1e-3, kNaN, 0.07, false).status == Status::ok);
  CHECK(r.update(1e-3, kNaN, 0.07, true).status == Status::ok);
  CHECK(r.fired_count() == 1);
}

TEMPLATE_TEST_CASE("the detection stage refuses bad phases and sizes and changes nothing", "[misuse][detection]",
                   Lms, Nlms, Newton, Rls) {
  using Stage = DetectionStage<TestType, ConfidenceRate, GaussianGain>;
  Stage stage(kShape, typename Stage::Params{});
  for (int n = 0; n < 8; ++n) REQUIRE(ok(stage.update(n % 4, input(2, 0.1 * n), filled(3, 0.4))));
  const Snapshot before = snapshot(stage);
  const Vector u = input(2, 0.3), y = filled(3, 0.4);
  CHECK(stage.update(-1, u, y) == DetectionStatus::bad_phase);
  CHECK(stage.update(4, u, y) == DetectionStatus::bad_phase);
  // The bias forgotten (n_f values), one too many, empty; y short, long, empty.
  for (Index n : {Index{2}, Index{4}, Index{0}}) CHECK(stage.update(0, Vector::Ones(n), y) == DetectionStatus::bad_size);
  for (Index n : {Index{2}, Index{4}, Index{0}}) CHECK(stage.update(0, u, filled(n, 0.4)) == DetectionStatus::bad_size);
  CHECK(stage.update(0, input(2, kNaN), y) == DetectionStatus::rejected_sample);
  CHECK(stage.update(0, u, filled(3, -kInf)) == DetectionStatus::rejected_sample);
  // Ranges are normalised to [0, 1]: raw centimetres (40 for 0.4) or a
  // reading below 0 is refused, not learned from without a detection.
  CHECK(stage.update(0, u, filled(3, 40.0)) == DetectionStatus::rejected_sample);
  CHECK(stage.update(0, u, filled(3, std::nextafter(1.0, 2.0))) == DetectionStatus::rejected_sample);
  CHECK(stage.update(0, u, filled(3, -1e-300)) == DetectionStatus::rejected_sample);
  CHECK(snapshot(stage) == before);
  // Both ends of [0, 1] are ranges.
  CHECK(stage.update(0, u, filled(3, 0.0)) == DetectionStatus::ok);
  CHECK(stage.update(1, u, filled(3, 1.0)) == DetectionStatus::ok);
}

TEMPLATE_TEST_CASE("the detection stage refuses what would make it non-finite", "[misuse][detection]", Lms, Nlms,
                   Newton, Rls) {
  // |u| = 1e20 (Newton) and 1e100 (RLS) used to turn the weights NaN with
  // status ok; DBL_MAX overflows every predictor's products.
  using Stage = DetectionStage<TestType, ConfidenceRate, GaussianGain>;
  for (Scalar x : {1e20, 1e100, 1e200, std::numeric_limits<Scalar>::max()}) {
    Stage stage(kShape, typename Stage::Params{});
    int refused = 0;
    for (int n = 0; n < 64; ++n) {
      const Snapshot before = snapshot(stage);
      const DetectionStatus s = stage.update(n % 4, input(2, n % 3 == 0 ? x : -x), filled(3, 0.2 + 0.01 * n));
      REQUIRE((s == DetectionStatus::ok || s == DetectionStatus::refused));
      if (s == DetectionStatus::refused) {
        ++refused;
        // Weights, gains and the per-cell records are never touched by a refusal.
        const Snapshot after = snapshot(stage);
        for (std::size_t k = 0; k < after.items.size(); ++k) {
          const std::string& name = after.items[k].first;
          // The stage's own records are named without a part's prefix.
          if (name.find("weights") != std::string::npos || name.find("gain.") == 0 ||
              name.find('.') == std::string::npos) {
            CHECK(after.items[k] == before.items[k]);
          }
        }
      }
    }
    CHECK(all_finite(stage));
    // u u^T overflows LMS's calibration and Newton's and RLS's P u; NLMS
    // divides by ||u||^2 = inf and steps by 0, which is finite.
    if (x == std::numeric_limits<Scalar>::max() && !std::is_same_v<TestType, Nlms>) CHECK(refused > 0);
  }
}

TEST_CASE("the controller reports refused phases in TickResult and a counter", "[misuse][controller]") {
  // feature_scale 1e-300 with max_feature 1e6 is accepted (1e306 is finite),
  // but features of 1e5 normalise to 1e305, whose u u^T overflows LMS's
  // calibration: every completed phase is refused, none silently dropped.
  Controller<>::Params p;
  p.shape = GridShape{2, 4, 2};
  p.raw.feature_scale = filled(2, 1e-300);
  Controller<> c(p);
  Vector q(8);
  const Vector features = filled(2, 1e5), ranges = filled(2, 0.5);
  Index completed = 0, refused = 0;
  for (int t = 0; t < 4000; ++t) {
    const TickResult r = c.tick(features, ranges, TickInput{}, q);
    if (r.completed_phase >= 0) {
      ++completed;
      CHECK(r.status == TickStatus::refused_phase);
      CHECK(r.detection == DetectionStatus::refused);
      CHECK_FALSE(r.phase_completed);
      refused += r.status == TickStatus::refused_phase ? 1 : 0;
    } else {
      CHECK(r.status == TickStatus::ok);
    }
  }
  // 4 s at a 1 s stride: 4 strides of 4 phases, less the first, partial one.
  CHECK(completed >= 12);
  CHECK(c.refused_phases() == refused);
  CHECK(c.refused_phases() == completed);
  CHECK(c.detection().iterations().isZero(0));
  CHECK(q.allFinite());
}

TEST_CASE("a configuration under which no phase can complete is a ConfigError", "[misuse][controller]") {
  auto message = [](auto set) {
    Controller<>::Params p;
    p.shape = GridShape{2, 4, 2};
    set(p);
    try {
      Controller<> c(p);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CHECK(message([](auto& p) { p.max_feature = kInf; }).find("max_feature") != std::string::npos);
  CHECK(message([](auto& p) { p.raw.feature_scale = filled(2, 1e-320); }).find("feature_scale") !=
        std::string::npos);
  CHECK(message([](auto& p) { p.raw.feature_scale = filled(2, 1e-303); }).find("raw.feature_scale") !=
        std::string::npos);
  CHECK(message([](auto& p) { p.raw.feature_scale = filled(2, 1e-300); }).empty());
  // Ranges are distances: a negative lower limit would let negative ranges into the raw layer.
  CHECK(message([](auto& p) { p.min_range = -1.0; }).find("min_range") != std::string::npos);
}

TEST_CASE("current_phase is the bin of the CPG's stride phase - and the map integrates that phase",
          "[misuse][controller]") {
  // current_phase() = floor(stride_phase * n_p) by its definition; and a
  // shadow StmMap given the same novelty, integrated at floor(stride_phase
  // * n_p) of the stride phase before each tick's CPG step, must give the
  // controller's bl exactly. A phase off by one fails both.
  Controller<>::Params p;
  p.shape = GridShape{2, 8, 2};
  p.detection.threshold = 0.0;  // every error is a detection: the map gets non-zero input
  Controller<> c(p);
  StmMap shadow(p.shape, p.map);
  Vector q(8);
  int nonzero = 0;
  for (int t = 0; t < 6000; ++t) {
    const Scalar s = c.cpg().stride_phase();
    const auto bin = static_cast<Index>(std::floor(s * 8.0));
    CHECK(c.current_phase() == bin);
    const Scalar phase = 6.283185307179586 * s;
    const Vector features = (Vector(2) << std::sin(phase), std::cos(phase)).finished();
    const Vector ranges = (Vector(2) << 0.5 + 0.2 * std::sin(3 * phase) + (t % 997 == 0 ? 0.3 : 0.0), 0.6).finished();
    const TickResult r = c.tick(features, ranges, TickInput{}, q);
    REQUIRE(r.status == TickStatus::ok);
    if (r.phase_completed) {
      const auto o = c.detection().phase_detections(r.completed_phase);
      REQUIRE(ok(shadow.set_novelty(r.completed_phase, o)));
    }
    REQUIRE(ok(shadow.integrate(bin, TickInput{}.dt)));
    if (t == 3000) {
      REQUIRE(c.learning_signal(1));
      REQUIRE(shadow.learn(1));
    }
    REQUIRE(shadow.output() == c.map().output());
    nonzero += shadow.output() != 0.0 ? 1 : 0;
  }
  CHECK(nonzero > 1000);  // bl moved: a wrong phase would have shown
}

namespace {

/// Offset of the first value of the state-file member `name` (io::kStateMagic's layout), or npos.
std::size_t member_value_offset(const std::string& bytes, const std::string& name) {
  std::size_t at = io::kStateHeaderSize;
  const auto u64 = [&](std::size_t p) {
    std::uint64_t v = 0;
    for (int k = 7; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(bytes[p + static_cast<std::size_t>(k)]);
    return v;
  };
  while (at + 2 < bytes.size() - 4) {
    const std::size_t len = static_cast<unsigned char>(bytes[at]) | (static_cast<unsigned char>(bytes[at + 1]) << 8);
    const std::string here = bytes.substr(at + 2, len);
    const auto type = static_cast<io::MemberType>(bytes[at + 2 + len]);
    const std::size_t values = at + 2 + len + 2 + 16;
    const std::uint64_t count = u64(at + 2 + len + 2) * u64(at + 2 + len + 10);
    if (here == name) return values;
    at = values + count * (type == io::MemberType::boolean ? 1 : 8);
  }
  return std::string::npos;
}

/// Writes v at offset and re-seals the CRC, as an editor that knows the format would.
std::string resealed(std::string bytes, std::size_t offset, double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  for (int k = 0; k < 8; ++k) bytes[offset + static_cast<std::size_t>(k)] = static_cast<char>((b >> (8 * k)) & 0xff);
  const std::uint32_t crc =
      io::crc32(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size() - 4);
  for (int k = 0; k < 4; ++k) bytes[bytes.size() - 4 + static_cast<std::size_t>(k)] = static_cast<char>((crc >> (8 * k)) & 0xff);
  return bytes;
}

Controller<> small_controller() {
  Controller<>::Params p;
  p.shape = GridShape{2, 4, 2};
  return Controller<>(p);
}

}  // namespace

TEST_CASE("a re-sealed state file with a value no constructor accepts is refused - naming it", "[misuse][io]") {
  Controller<> c = small_controller();
  Vector q(8);
  for (int t = 0; t < 500; ++t) REQUIRE(c.tick(filled(2, 0.1), filled(2, 0.5), TickInput{}, q).status == TickStatus::ok);
  const std::string good = state_bytes(c);
  Controller<> target = small_controller();
  REQUIRE(load_state_bytes(target, good).ok());
  struct Edit {
    const char* member;
    double value;
    const char* named;
  };
  for (const Edit& e : {Edit{"cpg.duty_factor", 0.0, "cpg.duty_factor"}, Edit{"cpg.duty_factor", 1.0, "cpg.duty_factor"},
                        Edit{"cpg.period", 0.0, "cpg.period"}, Edit{"cpg.period", -1.0, "cpg.period"}, Edit{"cpg.x", 1e300, "cpg.x"},
                        Edit{"cpg.z", -11.0, "cpg.z"}, Edit{"cpg.duty_factor_target", 0.0, "cpg.duty_factor_target"},
                        Edit{"cpg.phase_relation", 1.0, "cpg.phase_relation"}, Edit{"cpg.hip_amplitude", -0.1, "cpg.hip_amplitude"},
                        Edit{"detection.rate.confidence", 1.5, "detection.rate.confidence"}, Edit{"detection.gain.gains", 0.0, "detection.gain.gains"},
                        Edit{"reflex.cooldown_left", -1.0, "reflex.cooldown_left"},
                        // Finite but beyond any joint: q = offset + amplitude x would overflow.
                        Edit{"cpg.hip_offset", 1e308, "cpg.hip_offset"}, Edit{"cpg.hip_base", 1e308, "cpg.hip_base"},
                        Edit{"cpg.modulation", -1e308, "cpg.modulation"}, Edit{"cpg.knee_boost", 1e308, "cpg.knee_boost"}}) {
    const std::size_t at = member_value_offset(good, e.member);
    REQUIRE(at != std::string::npos);
    const std::string before = state_bytes(target);
    const StateResult r = load_state_bytes(target, resealed(good, at, e.value));
    CHECK(r.status == StateStatus::invalid_value);
    CHECK(r.message.find(e.named) != std::string::npos);
    CHECK(state_bytes(target) == before);
  }
  // The same edit with an in-range value loads: the check is a range, not a mismatch.
  CHECK(load_state_bytes(target, resealed(good, member_value_offset(good, "cpg.x"), 0.5)).ok());
}

TEST_CASE("a 5 GiB state file is refused from its header, without reading it", "[misuse][io]") {
  // Not a speed check (these machines are shared): reading or allocating
  // 5 GiB takes seconds at best, a refusal from the header microseconds,
  // so a 2 s bound tells the two apart even under load (24 ms seen at a
  // load of 7 on 2 cores).
  Controller<> c = small_controller();
  const std::string good = state_bytes(c);
  const std::string path = "hurdle_misuse_huge.state";
  for (const bool declare_huge : {false, true}) {
    std::string head = good.substr(0, io::kStateHeaderSize);
    if (declare_huge) {
      const std::uint64_t payload = (std::uint64_t{5} << 30) - io::kStateHeaderSize - 4;
      for (int k = 0; k < 8; ++k) head[52 + static_cast<std::size_t>(k)] = static_cast<char>((payload >> (8 * k)) & 0xff);
    }
    {
      std::ofstream out(path, std::ios::binary | std::ios::trunc);
      out.write(head.data(), static_cast<std::streamsize>(head.size()));
    }
    REQUIRE(::truncate(path.c_str(), static_cast<off_t>(std::uint64_t{5} << 30)) == 0);  // sparse: no disk used
    const auto t0 = std::chrono::steady_clock::now();
    const StateResult r = load_state_file(c, path);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    CHECK_FALSE(r.ok());
    CHECK(r.status == (declare_huge ? StateStatus::layout_mismatch : StateStatus::corrupt));
    CHECK(ms < 2000.0);
    std::remove(path.c_str());
  }
}

TEST_CASE("save_state_file neither follows nor overwrites a symlink next to the target", "[misuse][io]") {
  Controller<> c = small_controller();
  const std::string path = "hurdle_misuse_save.state", victim = "hurdle_misuse_victim.txt";
  std::remove(path.c_str());
  std::remove(victim.c_str());
  std::remove((path + ".tmp").c_str());
  {
    std::ofstream v(victim);
    v << "victim";
  }
  REQUIRE(::symlink(victim.c_str(), (path + ".tmp").c_str()) == 0);  // the old fixed temporary name
  REQUIRE(save_state_file(c, path).ok());
  std::ifstream v(victim);
  std::string text;
  std::getline(v, text);
  CHECK(text == "victim");
  Controller<> d = small_controller();
  CHECK(load_state_file(d, path).ok());
  std::remove(path.c_str());
  std::remove(victim.c_str());
  std::remove((path + ".tmp").c_str());
}
