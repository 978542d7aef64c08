// SPDX-License-Identifier: MIT
/// @file
/// libFuzzer harness: fuzzed calls straight into the layers a user may compose: the detection stage, each predictor, the map, the raw layer and the CPG.
//
// The first byte picks the target: a DetectionStage over Lms, Nlms, Newton or
// Rls (with ConfidenceRate/GaussianGain or ConfidenceRate/ConfidenceGain), one
// of the four predictors called directly (observe, predict, learn in any
// order), the StmMap (set_novelty, integrate, learn), the StrideDivider
// (add, take) or the HopfCpg (step, joint_targets, setters). Then a stream of
// calls whose phase index (-1, n_p, in range), vector sizes (short, long,
// empty, right) and values (finite, huge, NaN, +-Inf) come from the input.
// Checks: a call answers ok or a refusal; a refusal leaves every visit_state
// member bit for bit as it was; the learned state is always finite.
// A failed check calls __builtin_trap(), which libFuzzer reports as a crash.
#include <hurdle/hurdle.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

namespace {

using namespace hurdle;

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "hurdle layer fuzz check failed: %s\n", what);
  __builtin_trap();
}

class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size) {}
  bool empty() const { return p_ >= end_; }
  std::uint8_t u8() { return empty() ? 0 : *p_++; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  Scalar value() {
    static constexpr Scalar kSpecial[] = {0.0,
                                          -0.0,
                                          1.0,
                                          -1.0,
                                          1e-300,
                                          4.9e-324,
                                          1e20,
                                          -1e100,
                                          1e300,
                                          std::numeric_limits<Scalar>::max(),
                                          std::numeric_limits<Scalar>::quiet_NaN(),
                                          std::numeric_limits<Scalar>::infinity(),
                                          -std::numeric_limits<Scalar>::infinity()};
    const std::uint8_t k = u8();
    if (k < 200) return -2.0 + 4.0 * static_cast<Scalar>(u16()) / 65535.0;
    return kSpecial[k % (sizeof kSpecial / sizeof kSpecial[0])];
  }
  /// Mostly in [0, n), sometimes -1, n or far outside.
  Index phase(Index n) {
    const std::uint8_t k = u8();
    if (k < 230) return static_cast<Index>(k) % n;
    if (k < 240) return -1;
    if (k < 250) return n;
    return k % 2 == 0 ? std::numeric_limits<Index>::min() : std::numeric_limits<Index>::max();
  }
  /// Mostly n, sometimes n - 1, n + 1 or 0.
  Index size(Index n) {
    const std::uint8_t k = u8();
    if (k < 230) return n;
    if (k < 240) return n > 0 ? n - 1 : 0;
    if (k < 250) return n + 1;
    return 0;
  }
  Vector vector(Index n, bool bias) {
    Vector v(n);
    for (Index i = 0; i < n; ++i) v(i) = value();
    if (bias && n > 0) v(0) = 1.0;
    return v;
  }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

struct Snapshot {
  std::vector<double> values;
  const char* skip = nullptr;  // a member a refusal is meant to change (a counter)
  template <class T>
  void operator()(const char* name, const T& m, hurdle::StateRule = hurdle::StateRule::finite) {
    if (skip && std::strcmp(name, skip) == 0) return;
    if constexpr (std::is_arithmetic_v<T> || std::is_enum_v<T>) {
      values.push_back(static_cast<double>(m));
    } else {
      for (Index i = 0; i < m.size(); ++i) values.push_back(m.data()[i]);
    }
  }
  bool same(const Snapshot& o) const {
    return values.size() == o.values.size() &&
           std::memcmp(values.data(), o.values.data(), values.size() * sizeof(double)) == 0;
  }
  bool finite() const {
    for (double v : values)
      if (!std::isfinite(v)) return false;
    return true;
  }
};

template <class T, class = void>
struct const_visitable : std::false_type {};
template <class T>
struct const_visitable<T, std::void_t<decltype(std::declval<const T&>().visit_state(std::declval<Snapshot&>()))>>
    : std::true_type {};

/// Visits a const object where it can; StmMap's visit_state is non-const only (a copy is visited).
template <class T>
Snapshot snapshot(const T& obj, const char* skip = nullptr) {
  Snapshot s;
  s.skip = skip;
  s.values.reserve(512);
  if constexpr (const_visitable<T>::value) {
    obj.visit_state(s);
  } else {
    T copy = obj;
    copy.visit_state(s);
  }
  return s;
}

/// Prints the members holding a non-finite value (for the report of a failed check).
struct NonFinite {
  template <class T>
  void operator()(const char* name, const T& m, hurdle::StateRule = hurdle::StateRule::finite) {
    if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(m)) std::fprintf(stderr, "  non-finite: %s\n", name);
    } else if constexpr (!std::is_arithmetic_v<T> && !std::is_enum_v<T>) {
      for (Index i = 0; i < m.size(); ++i)
        if (!std::isfinite(static_cast<double>(m.data()[i]))) {
          std::fprintf(stderr, "  non-finite: %s[%ld] = %g\n", name, static_cast<long>(i),
                       static_cast<double>(m.data()[i]));
          break;
        }
    }
  }
};

/// After a call: a refusal changed nothing; the state is finite either way.
template <class T>
void check(const T& obj, const Snapshot& before, bool refused, const char* what) {
  const Snapshot after = snapshot(obj);
  if (refused && !after.same(before)) fail(what);
  if (!after.finite()) {
    T copy = obj;
    NonFinite report;
    copy.visit_state(report);
    fail("non-finite state");
  }
}

GridShape shape_from(Bytes& in) {
  return GridShape{1 + in.u8() % 4, 1 + in.u8() % 6, in.u8() % 4};
}

template <class Stage>
void fuzz_stage(Bytes& in) {
  const GridShape shape = shape_from(in);
  Stage stage(shape, typename Stage::Params{});
  for (int calls = 0; calls < 64 && !in.empty(); ++calls) {
    const Index j = in.phase(shape.phases);
    const Vector u = in.vector(in.size(shape.inputs()), true);
    const Vector y = in.vector(in.size(shape.sensors), false);
    const Snapshot before = snapshot(stage);
    const Matrix weights = stage.predictor().weights();
    const Vector gains = stage.gains();
    const DetectionStatus s = stage.update(j, u, y);
    const bool in_shape = j >= 0 && j < shape.phases && u.size() == shape.inputs() && y.size() == shape.sensors;
    if (!in_shape && s != DetectionStatus::bad_phase && s != DetectionStatus::bad_size) fail("bad call not refused");
    // A layer's refusal may leave input statistics taken in, never weights or gains.
    if (s == DetectionStatus::refused && (stage.predictor().weights() != weights || stage.gains() != gains))
      fail("refused phase changed weights or gains");
    check(stage, before, s != DetectionStatus::ok && s != DetectionStatus::refused, "stage refusal changed state");
  }
}

template <class P>
void fuzz_predictor(Bytes& in) {
  const GridShape shape = shape_from(in);
  P p(shape, typename P::Params{});
  Vector h(shape.sensors);
  for (int calls = 0; calls < 64 && !in.empty(); ++calls) {
    const std::uint8_t op = in.u8() % 3;
    const Index j = in.phase(shape.phases);
    const Vector u = in.vector(in.size(shape.inputs()), true);
    const Snapshot before = snapshot(p);
    Status s = Status::ok;
    if (op == 0) {
      s = p.observe(j, u);
    } else if (op == 1) {
      Vector out(in.size(shape.sensors));
      s = p.predict(j, u, out);
    } else {
      const Vector d = in.vector(in.size(shape.sensors), false);
      const Vector mu = in.vector(in.size(shape.sensors), false).cwiseAbs();
      s = p.learn(j, u, d, mu);
    }
    const bool in_shape = j >= 0 && j < shape.phases && u.size() == shape.inputs();
    if (!in_shape && s != Status::bad_phase && s != Status::bad_size) fail("bad call not refused");
    // A finite state can still take a step of finite huge values; the
    // check is that a refusal changed nothing and nothing is non-finite
    // after an accepted call whose inputs were finite.
    const Snapshot after = snapshot(p);
    if (s != Status::ok && !after.same(before)) fail("predictor refusal changed state");
    if (!after.finite()) fail("non-finite predictor state");
  }
}

void fuzz_map(Bytes& in) {
  const GridShape shape = shape_from(in);
  StmMap m(shape, StmMap::Params{});
  for (int calls = 0; calls < 128 && !in.empty(); ++calls) {
    const std::uint8_t op = in.u8() % 3;
    const Snapshot before = snapshot(m);
    bool refused = false;
    if (op == 0) {
      refused = m.set_novelty(in.phase(shape.phases), in.vector(in.size(shape.sensors), false)) != Status::ok;
    } else if (op == 1) {
      const Scalar dt = in.u8() < 200 ? 1e-3 * (1 + in.u8()) : in.value();
      refused = m.integrate(in.phase(shape.phases), dt) != Status::ok;
    } else {
      refused = !m.learn(static_cast<int>(in.u8() % 3) - 1);
    }
    check(m, before, refused, "map refusal changed state");
  }
}

/// The raw layer: a refused tick changes nothing but rejected_samples (+1).
void fuzz_raw(Bytes& in) {
  const GridShape shape = shape_from(in);
  StrideDivider::Params params;
  if (in.u8() % 2 == 1) {
    params.range_scaling = StrideDivider::RangeScaling::configured_max;
    params.range_max = Vector::Constant(shape.sensors, 0.5 + in.u8());
  }
  StrideDivider raw(shape, params);
  for (int calls = 0; calls < 256 && !in.empty(); ++calls) {
    const std::uint8_t op = in.u8();
    // Mostly a stride walked forward, sometimes a fuzzed phase.
    const Scalar phase = op < 128 ? static_cast<Scalar>(calls % 64) / 64.0 : in.value();
    const Vector f = in.vector(in.size(shape.features), false);
    const Vector r = in.vector(in.size(shape.sensors), false).cwiseAbs();
    const Snapshot before = snapshot(raw, "rejected_samples");
    const Index rejected = raw.rejected_samples();
    const Index published = raw.emitted_records();
    const bool took = op % 2 == 0 ? raw.add(phase, f, r) : raw.take(in.phase(shape.phases), phase, f, r);
    const bool refused = raw.last_status() != Status::ok;
    if (refused && (took || raw.rejected_samples() != rejected + 1)) fail("raw refusal not counted");
    if (!refused && raw.rejected_samples() != rejected) fail("raw tick counted as refused");
    if (took != (raw.emitted_records() == published + 1)) fail("raw publish not counted");
    if (took && !((raw.ranges().array() >= 0).all() && (raw.ranges().array() <= 1).all()))
      fail("raw record ranges outside [0, 1]");
    check(raw, before, false, "");
    if (refused && !snapshot(raw, "rejected_samples").same(before)) fail("raw refusal changed state");
  }
}

/// The CPG: refused setters and steps change nothing; set-points stay finite.
void fuzz_cpg(Bytes& in) {
  HopfCpg cpg(HopfCpg::Params{});
  for (int calls = 0; calls < 64 && !in.empty(); ++calls) {
    const std::uint8_t op = in.u8() % 7;
    const Snapshot before = snapshot(cpg);
    const Index leg = in.phase(kLegCount);
    bool refused = false;
    switch (op) {
      // Mostly ticks of 1-20 ms; a fuzzed dt of up to 1 s is 1000 sub-steps, so rarer.
      case 0: refused = cpg.step(in.u8() < 240 ? 1e-3 * (1 + in.u8() % 20) : in.value()) != Status::ok; break;
      case 1: refused = cpg.set_stride_modulation(in.value()) != Status::ok; break;
      case 2: refused = cpg.set_leg_boost(leg, in.value(), in.value()) != Status::ok; break;
      case 3: refused = cpg.set_amplitudes(leg, std::abs(in.value()), std::abs(in.value())) != Status::ok; break;
      case 4: refused = cpg.set_offsets(leg, in.value(), in.value()) != Status::ok; break;
      case 5: refused = cpg.set_period(0.2 + std::abs(in.value())) != Status::ok; break;
      default: refused = cpg.set_gait(Gait{in.value(), in.value()}) != Status::ok; break;
    }
    check(cpg, before, refused, "cpg refusal changed state");
    Vector q(in.size(2 * kLegCount));
    const Status s = cpg.joint_targets(q);
    if ((s == Status::ok) != (q.size() == 2 * kLegCount)) fail("joint_targets size check");
    if (s == Status::ok && !q.allFinite()) fail("non-finite set-point");
    if (const std::string bad = state_rule_break(cpg); !bad.empty()) {
      std::fprintf(stderr, "  %s\n", bad.c_str());
      fail("the CPG reached a state a file may not hold");
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes in(data, size);
  switch (in.u8() % 15) {
    case 0: fuzz_stage<DetectionStage<Lms, ConfidenceRate, GaussianGain>>(in); break;
    case 1: fuzz_stage<DetectionStage<Nlms, ConfidenceRate, GaussianGain>>(in); break;
    case 2: fuzz_stage<DetectionStage<Newton, ConfidenceRate, GaussianGain>>(in); break;
    case 3: fuzz_stage<DetectionStage<Rls, ConfidenceRate, GaussianGain>>(in); break;
    case 4: fuzz_stage<DetectionStage<Lms, ConfidenceRate, ConfidenceGain>>(in); break;
    case 5: fuzz_stage<DetectionStage<Newton, ConfidenceRate, ConfidenceGain>>(in); break;
    case 6: fuzz_stage<DetectionStage<Rls, ConfidenceRate, ConfidenceGain>>(in); break;
    case 7: fuzz_predictor<Lms>(in); break;
    case 8: fuzz_predictor<Nlms>(in); break;
    case 9: fuzz_predictor<Newton>(in); break;
    case 10: fuzz_predictor<Rls>(in); break;
    case 13: fuzz_raw(in); break;
    case 14: fuzz_cpg(in); break;
    default: fuzz_map(in); break;
  }
  return 0;
}
