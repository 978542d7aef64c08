// SPDX-License-Identifier: MIT
/// @file
/// Raw layer tests: phase binning, averaging, normalisation, jumps, resets and rejected samples, against hand-worked numbers.

// Eigen's allocation check is an eigen_assert, compiled out under NDEBUG; count
// failed assertions ourselves so the no-allocation test also holds in Release.
#define EIGEN_RUNTIME_NO_MALLOC
namespace hurdle_test {
inline int eigen_assert_failures = 0;
}
#define eigen_assert(x)                                   \
  do {                                                    \
    if (!(x)) ++::hurdle_test::eigen_assert_failures;     \
  } while (false)

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>
#include <type_traits>

#include "hurdle/raw/stride_divider.hpp"
#include "support/catch.hpp"

using hurdle::GridShape;
using hurdle::Scalar;
using hurdle::StrideDivider;
using hurdle::Vector;
using hurdle_test::Approx;

namespace {

Vector vec(std::initializer_list<Scalar> values) {
  Vector v(static_cast<hurdle::Index>(values.size()));
  hurdle::Index k = 0;
  for (Scalar x : values) v[k++] = x;
  return v;
}

bool mentions(const std::string& message, const char* a, const char* b = "") {
  return message.find(a) != std::string::npos && message.find(b) != std::string::npos;
}

std::string config_message(const GridShape& shape, const StrideDivider::Params& params) {
  try {
    StrideDivider divider(shape, params);
  } catch (const hurdle::ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("averages of a phase's ticks - configured maximum and feature offset/scale", "[raw]") {
  // n_s = 2, n_p = 4, n_f = 2; bins are [0, .25), [.25, .5), [.5, .75), [.75, 1).
  StrideDivider::Params p;
  p.range_scaling = StrideDivider::RangeScaling::configured_max;
  p.range_max = vec({2, 4});
  p.feature_offset = vec({1, 0});
  p.feature_scale = vec({2, 1});
  StrideDivider d(GridShape{2, 4, 2}, p);

  // The phase we start in may have been entered half-way: never published.
  CHECK_FALSE(d.add(0.9, vec({100, 100}), vec({1, 1})));
  // Phase 0, three ticks: x = (1,2), (3,4), (5,0); y = (1,1), (2,3), (0,2).
  CHECK_FALSE(d.add(0.05, vec({1, 2}), vec({1, 1})));
  CHECK_FALSE(d.add(0.10, vec({3, 4}), vec({2, 3})));
  CHECK_FALSE(d.add(0.20, vec({5, 0}), vec({0, 2})));
  CHECK(d.emitted_records() == 0);
  CHECK(d.completed_phase() == -1);
  // Entering phase 1 publishes phase 0: mean x = (3, 2) -> ((3-1)/2, (2-0)/1)
  // = (1, 2); mean y = (1, 2) -> (1/2, 2/4) = (0.5, 0.5).
  REQUIRE(d.add(0.30, vec({7, 7}), vec({9, 9})));
  CHECK(d.completed_phase() == 0);
  CHECK(d.emitted_records() == 1);
  CHECK(d.features()[0] == Approx(1.0));
  CHECK(d.features()[1] == Approx(2.0));
  CHECK(d.ranges()[0] == Approx(0.5));
  CHECK(d.ranges()[1] == Approx(0.5));
  REQUIRE(d.inputs().size() == 3);
  CHECK(d.inputs()[0] == 1.0);
  CHECK(d.inputs()[1] == Approx(1.0));
  CHECK(d.inputs()[2] == Approx(2.0));
  CHECK(d.discarded_phases() == 1);  // the partial start phase

  // Phase 1 had one tick, y = (9, 9): above the configured maximum -> 1.
  CHECK_FALSE(d.add(0.45, vec({1, 1}), vec({0.5, 1})));  // y mean = (4.75, 5)
  REQUIRE(d.add(0.5, vec({0, 0}), vec({0, 0})));
  CHECK(d.completed_phase() == 1);
  // x mean = (4, 4) -> ((4-1)/2, 4) = (1.5, 4); y mean = (4.75, 5) / (2, 4) -> clamped (1, 1).
  CHECK(d.features()[0] == Approx(1.5));
  CHECK(d.features()[1] == Approx(4.0));
  CHECK(d.ranges()[0] == 1.0);
  CHECK(d.ranges()[1] == 1.0);
}

TEST_CASE("running maximum is the largest raw per-tick reading - floored above 0", "[raw]") {
  StrideDivider::Params p;  // running_max by default
  p.range_floor = 0.5;
  StrideDivider d(GridShape{3, 2, 0}, p);
  CHECK(d.range_max()[0] == 0.5);

  CHECK_FALSE(d.add(0.9, Vector(), vec({10, 1, 0})));  // partial phase 1, still a valid reading
  CHECK_FALSE(d.add(0.1, Vector(), vec({2, 4, 0})));
  CHECK_FALSE(d.add(0.3, Vector(), vec({4, 2, 0})));
  REQUIRE(d.add(0.6, Vector(), vec({1, 1, 0})));
  // mean y = (3, 3, 0); maxima over every accepted tick, this one included:
  // (10, 4, floor 0.5) -> (0.3, 0.75, 0).
  CHECK(d.completed_phase() == 0);
  CHECK(d.ranges()[0] == Approx(0.3));
  CHECK(d.ranges()[1] == Approx(0.75));
  CHECK(d.ranges()[2] == 0.0);
  CHECK(d.range_max()[0] == 10.0);
  CHECK(d.range_max()[1] == 4.0);
  CHECK(d.range_max()[2] == 0.5);
  REQUIRE(d.inputs().size() == 1);
  CHECK(d.inputs()[0] == 1.0);

  // A new, larger reading during phase 1 rescales the record published next.
  CHECK_FALSE(d.add(0.7, Vector(), vec({20, 3, 0.25})));
  REQUIRE(d.add(0.05, Vector(), vec({0, 0, 0})));
  CHECK(d.completed_phase() == 1);
  // mean y over (1,1,0), (20,3,0.25) = (10.5, 2, 0.125); maxima (20, 4, 0.5).
  CHECK(d.ranges()[0] == Approx(0.525));
  CHECK(d.ranges()[1] == Approx(0.5));
  CHECK(d.ranges()[2] == Approx(0.25));
}

TEST_CASE("initial running maxima are taken from range_max", "[raw]") {
  StrideDivider::Params p;
  p.range_max = vec({8});
  StrideDivider d(GridShape{1, 2, 0}, p);
  CHECK_FALSE(d.add(0.7, Vector(), vec({1})));
  CHECK_FALSE(d.add(0.2, Vector(), vec({2})));
  REQUIRE(d.add(0.5, Vector(), vec({2})));
  CHECK(d.ranges()[0] == Approx(0.25));  // 2 / 8
}

TEST_CASE("a skipped phase emits nothing and does not leak into the next average", "[raw]") {
  StrideDivider d(GridShape{1, 4, 1}, StrideDivider::Params{});
  CHECK_FALSE(d.add(0.8, vec({0}), vec({1})));  // start in phase 3 (partial)
  CHECK_FALSE(d.add(0.1, vec({100}), vec({1})));  // phase 0, whole
  // Jump 0 -> 2: phase 0 is interrupted, phase 1 skipped; nothing published.
  CHECK_FALSE(d.add(0.6, vec({50}), vec({1})));
  CHECK(d.emitted_records() == 0);
  CHECK(d.current_bin() == 2);
  // 2 -> 3 is a normal advance, but phase 2 was entered by a jump: discarded.
  CHECK_FALSE(d.add(0.8, vec({2}), vec({1})));
  CHECK_FALSE(d.add(0.9, vec({4}), vec({1})));
  CHECK(d.emitted_records() == 0);
  // 3 -> 0 publishes phase 3 with its own two ticks only: mean x = 3.
  REQUIRE(d.add(0.0, vec({0}), vec({1})));
  CHECK(d.completed_phase() == 3);
  CHECK(d.features()[0] == Approx(3.0));
  CHECK(d.emitted_records() == 1);
  CHECK(d.discarded_phases() == 3);  // partial start, interrupted 0, jumped-into 2
}

TEST_CASE("going backwards is a jump - moving inside a bin is not", "[raw]") {
  StrideDivider d(GridShape{1, 4, 1}, StrideDivider::Params{});
  CHECK_FALSE(d.add(0.9, vec({0}), vec({1})));
  CHECK_FALSE(d.add(0.30, vec({1}), vec({1})));  // 3 -> 1: jump
  CHECK_FALSE(d.add(0.60, vec({1}), vec({1})));  // 1 -> 2: normal, but 1 was jumped into
  CHECK_FALSE(d.add(0.55, vec({3}), vec({1})));  // back inside bin 2: same phase
  CHECK_FALSE(d.add(0.40, vec({9}), vec({1})));  // 2 -> 1: backwards, phase 2 discarded
  CHECK_FALSE(d.add(0.60, vec({2}), vec({1})));  // 1 -> 2: 1 was jumped into
  CHECK_FALSE(d.add(0.70, vec({4}), vec({1})));
  REQUIRE(d.add(0.75, vec({0}), vec({1})));  // publishes phase 2 = mean(2, 4)
  CHECK(d.completed_phase() == 2);
  CHECK(d.features()[0] == Approx(3.0));
  CHECK(d.emitted_records() == 1);
}

TEST_CASE("reset discards the phase in progress and the partial phase after it", "[raw]") {
  StrideDivider d(GridShape{1, 4, 1}, StrideDivider::Params{});
  CHECK_FALSE(d.add(0.9, vec({0}), vec({1})));
  CHECK_FALSE(d.add(0.1, vec({1}), vec({1})));
  REQUIRE(d.add(0.3, vec({5}), vec({1})));  // publishes phase 0
  CHECK(d.emitted_records() == 1);
  CHECK_FALSE(d.add(0.4, vec({7}), vec({1})));
  d.reset();
  CHECK(d.current_bin() == -1);
  CHECK_FALSE(d.add(0.45, vec({100}), vec({1})));  // phase 1 again, after the reset: partial
  CHECK_FALSE(d.add(0.5, vec({6}), vec({1})));      // 1 -> 2: not published
  CHECK(d.emitted_records() == 1);
  CHECK_FALSE(d.add(0.6, vec({8}), vec({1})));
  REQUIRE(d.add(0.8, vec({0}), vec({1})));
  CHECK(d.completed_phase() == 2);
  CHECK(d.features()[0] == Approx(7.0));  // mean(6, 8): nothing from before the reset
  CHECK(d.emitted_records() == 2);
}

TEST_CASE("one phase per stride: the stride boundary is the phase wrapping", "[raw]") {
  StrideDivider d(GridShape{1, 1, 1}, StrideDivider::Params{});
  CHECK_FALSE(d.add(0.5, vec({9}), vec({1})));
  CHECK_FALSE(d.add(0.9, vec({9}), vec({1})));
  CHECK_FALSE(d.add(0.05, vec({1}), vec({1})));  // wrap: start stride was partial
  CHECK_FALSE(d.add(0.4, vec({2}), vec({1})));
  CHECK_FALSE(d.add(0.38, vec({9}), vec({1})));  // small backward jitter: same stride
  CHECK_FALSE(d.add(0.8, vec({0}), vec({1})));
  REQUIRE(d.add(0.01, vec({0}), vec({1})));
  CHECK(d.completed_phase() == 0);
  CHECK(d.features()[0] == Approx(3.0));  // (1 + 2 + 9 + 0) / 4
}

TEST_CASE("phase values outside (0 - 1) are wrapped - and just below 1 stays in the last bin", "[raw]") {
  StrideDivider d(GridShape{1, 4, 1}, StrideDivider::Params{});
  CHECK_FALSE(d.add(1.1, vec({0}), vec({1})));  // 0.1 -> bin 0
  CHECK(d.current_bin() == 0);
  CHECK_FALSE(d.add(-0.5, vec({0}), vec({1})));  // 0.5 -> bin 2
  CHECK(d.current_bin() == 2);
  CHECK_FALSE(d.add(std::nextafter(1.0, 0.0), vec({0}), vec({1})));
  CHECK(d.current_bin() == 3);
}

TEST_CASE("non-finite or wrongly sized samples are rejected - counted and kept out of the averages", "[raw]") {
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  StrideDivider d(GridShape{2, 2, 1}, StrideDivider::Params{});
  CHECK_FALSE(d.add(0.9, vec({0}), vec({1, 1})));
  CHECK_FALSE(d.add(0.1, vec({2}), vec({2, 4})));
  CHECK_FALSE(d.add(0.2, vec({nan}), vec({1, 1})));
  CHECK_FALSE(d.add(0.2, vec({1}), vec({inf, 1})));
  CHECK_FALSE(d.add(nan, vec({1}), vec({1, 1})));
  CHECK_FALSE(d.add(0.3, vec({1, 2}), vec({1, 1})));  // n_f + 1 features
  CHECK_FALSE(d.add(0.3, vec({1}), vec({1})));        // n_s - 1 ranges
  CHECK(d.rejected_samples() == 5);
  CHECK(d.current_bin() == 0);
  CHECK_FALSE(d.add(0.4, vec({4}), vec({0, 2})));
  REQUIRE(d.add(0.6, vec({0}), vec({0, 0})));
  CHECK(d.features()[0] == Approx(3.0));  // mean(2, 4)
  // mean y = (1, 3), maxima (2, 4): the rejected inf never became a maximum.
  CHECK(d.range_max()[0] == 2.0);
  CHECK(d.ranges()[0] == Approx(0.5));
  CHECK(d.ranges()[1] == Approx(0.75));
  CHECK(d.rejected_samples() == 5);
}

TEST_CASE("visit_state names the whole state: maxima, counters, the phase in progress, the last record", "[raw]") {
  StrideDivider d(GridShape{2, 2, 0}, StrideDivider::Params{});
  CHECK_FALSE(d.add(0.2, Vector(), vec({3, 1})));
  std::string names;
  int vectors = 0;
  struct Collector {
    std::string& names;
    int& vectors;
    void operator()(const char* name, const Vector& v, hurdle::StateRule = hurdle::StateRule::finite) {
      names += std::string(name) + ",";
      vectors += static_cast<int>(v.size());
    }
    void operator()(const char* name, const hurdle::Index&, hurdle::StateRule = hurdle::StateRule::finite) {
      names += std::string(name) + ",";
    }
    void operator()(const char* name, const Scalar&, hurdle::StateRule = hurdle::StateRule::finite) {
      names += std::string(name) + ",";
    }
    void operator()(const char* name, const bool&, hurdle::StateRule = hurdle::StateRule::finite) {
      names += std::string(name) + ",";
    }
  };
  const StrideDivider& cd = d;
  cd.visit_state(Collector{names, vectors});
  CHECK(names ==
        "range_max,emitted_records,rejected_samples,discarded_phases,bin,ticks,bin_whole,last_phase,feature_sum,"
        "range_sum,features,ranges,inputs,completed_phase,");
  CHECK(vectors == 2 + 0 + 2 + 0 + 2 + 1);  // range_max, the sums, the record, inputs = [1]

  // The non-const overload lets a loader restore the state.
  d.visit_state([](const char* name, auto& member, auto&&...) {
    if constexpr (std::is_same_v<std::decay_t<decltype(member)>, Vector>) {
      if (std::string(name) == "range_max") member = vec({6, 2});
    }
  });
  CHECK_FALSE(d.add(0.6, Vector(), vec({3, 1})));  // phase 0 was partial: nothing
  REQUIRE(d.add(0.1, Vector(), vec({0, 0})));       // phase 1: (3, 1) / (6, 2)
  CHECK(d.ranges()[0] == Approx(0.5));
  CHECK(d.ranges()[1] == Approx(0.5));
}

TEST_CASE("ConfigError names the parameter and its bound", "[raw]") {
  StrideDivider::Params ok;
  CHECK_NOTHROW(StrideDivider(GridShape{2, 4, 1}, ok));
  CHECK(mentions(config_message(GridShape{0, 4, 1}, ok), "sensors"));
  CHECK(mentions(config_message(GridShape{2, 0, 1}, ok), "phases"));
  CHECK(mentions(config_message(GridShape{2, 4, -1}, ok), "features"));

  StrideDivider::Params p = ok;
  p.range_floor = 0;
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "range_floor", "> 0"));

  p = ok;
  p.range_scaling = StrideDivider::RangeScaling::configured_max;
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "range_max.size()"));
  p.range_max = vec({1, 0});
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "range_max", "> 0"));
  p.range_max = vec({1, 2, 3});
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "range_max.size()", "got 3"));

  p = ok;
  p.range_max = vec({-1, 2});  // running mode: initial maxima are checked too
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "range_max"));

  p = ok;
  p.feature_scale = vec({0});
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "feature_scale", ">= DBL_MIN"));
  p.feature_scale = vec({1e-320});  // denormal: 1 / scale is inf
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "feature_scale", ">= DBL_MIN"));
  p.feature_scale = vec({1, 1});
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "feature_scale.size()"));

  p = ok;
  p.feature_offset = vec({1, 2});
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "feature_offset.size()"));
  p.feature_offset = vec({std::numeric_limits<Scalar>::quiet_NaN()});
  CHECK(mentions(config_message(GridShape{2, 4, 1}, p), "feature_offset", "finite"));
}

TEST_CASE("add and reset never allocate", "[raw]") {
  StrideDivider::Params p;
  p.feature_offset = vec({0.5, 0.5, 0.5});
  p.feature_scale = vec({2, 2, 2});
  StrideDivider d(GridShape{5, 40, 3}, p);
  const Vector x = vec({0.1, 0.2, 0.3});
  Vector y = Vector::Constant(5, 0.7);
  const Vector bad = vec({0.1, std::numeric_limits<Scalar>::quiet_NaN(), 0.3});

  const int before = hurdle_test::eigen_assert_failures;
  Eigen::internal::set_is_malloc_allowed(false);
  int published = 0;
  for (int t = 0; t < 4000; ++t) {
    y[t % 5] = 0.5 + 0.001 * t;
    published += d.add(static_cast<Scalar>(t % 400) / 400.0, x, y) ? 1 : 0;
    if (t % 997 == 0) published += d.add(0.5, bad, y) ? 1 : 0;
    if (t == 2000) d.reset();
  }
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(hurdle_test::eigen_assert_failures == before);
  // 10 strides of 40 phases, 10 ticks each: every phase after the first is
  // published, except the two lost around the reset.
  CHECK(published == 400 - 1 - 2);
  CHECK(d.rejected_samples() == 5);
}

TEST_CASE("a published record equals Eq. 3.1's averages, normalised", "[raw]") {
  // (sum / ticks - offset) ./ scale and (sum / ticks) ./ max clamped to
  // [0, 1], with max = max(max, y), accumulated independently here.
  const GridShape shape{5, 4, 3};
  StrideDivider::Params p;
  p.feature_offset = vec({0.1, -0.2, 0.3});
  p.feature_scale = vec({2.0, 0.7, 3.0});
  StrideDivider raw(shape, p);
  Vector feature_sum = Vector::Zero(3), range_sum = Vector::Zero(5), range_max = Vector::Constant(5, 1e-9);
  int ticks = 0;
  hurdle::Index bin = -1;
  bool whole = false;
  int published = 0;
  for (int t = 0; t < 400; ++t) {
    const Scalar phase = std::fmod(0.0137 * t, 1.0);
    Vector f(3), y(5);
    for (hurdle::Index k = 0; k < 3; ++k) f(k) = std::sin(0.37 * t + static_cast<Scalar>(k));
    for (hurdle::Index i = 0; i < 5; ++i) {
      // Sensor 4 reads 0 for part of the time (ranges are distances, >= 0).
      y(i) = std::max(0.0, 1.0 + std::cos(0.11 * t * static_cast<Scalar>(i + 1)) * (i == 4 ? 2.0 : 0.5));
    }
    range_max = range_max.cwiseMax(y);
    const auto b = static_cast<hurdle::Index>(phase * 4.0);
    const bool done = raw.add(phase, f, y);
    if (bin >= 0 && b == (bin + 1) % 4) {
      if (whole && ticks > 0) {
        REQUIRE(done);
        const Scalar inv = 1.0 / static_cast<Scalar>(ticks);
        const Vector x = (feature_sum * inv - p.feature_offset).cwiseProduct(p.feature_scale.cwiseInverse());
        const Vector r = (range_sum * inv).cwiseQuotient(range_max).cwiseMax(0.0).cwiseMin(1.0);
        for (hurdle::Index k = 0; k < 3; ++k) REQUIRE(raw.features()(k) == Approx(x(k)).margin(1e-15));
        for (hurdle::Index k = 0; k < 3; ++k) REQUIRE(raw.inputs()(k + 1) == raw.features()(k));
        for (hurdle::Index i = 0; i < 5; ++i) REQUIRE(raw.ranges()(i) == Approx(r(i)).margin(1e-15));
        ++published;
      }
      whole = true;
      ticks = 0;
      feature_sum.setZero();
      range_sum.setZero();
    } else if (b != bin) {
      whole = false;
      ticks = 0;
      feature_sum.setZero();
      range_sum.setZero();
    }
    bin = b;
    feature_sum += f;
    range_sum += y;
    ++ticks;
    for (hurdle::Index i = 0; i < 5; ++i) REQUIRE(raw.range_max()(i) == range_max(i));
  }
  CHECK(published > 10);
}
