// SPDX-License-Identifier: MIT
/// @file
/// Reliability: no allocation in the loops, bad samples and ticks never reach learned state, determinism, configuration checks, a 10^6-stride run per predictor.
//
// Built with assertions on whatever the build type: Eigen's runtime
// no-malloc check is an eigen_assert, silently off under NDEBUG (the suite's
// Release build defines it). So NDEBUG is undefined here, before any include.
#undef NDEBUG
#define EIGEN_RUNTIME_NO_MALLOC
#include <hurdle/hurdle.hpp>
#include <hurdle/testing/conformance.hpp>
#include <hurdle/io/state_file.hpp>

#include <atomic>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <new>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "support/catch.hpp"
#include "support/synthetic_stride.hpp"

#ifdef NDEBUG
#error "test_reliability.cpp must be compiled with assertions on"
#endif

/// Strides of the long run per predictor; the sanitizer build lowers it.
#ifndef HURDLE_RELIABILITY_STRIDES
#define HURDLE_RELIABILITY_STRIDES 1000000
#endif

// ---- counting global allocation ---------------------------------------------

#include "support/counting_new.hpp"

namespace {
std::atomic<long>& g_allocations = hurdle_test::allocations;
std::atomic<bool>& g_counting = hurdle_test::counting_allocations;
}  // namespace

namespace {

using hurdle::ConfidenceGain;
using hurdle::ConfidenceRate;
using hurdle::ConfigError;
using hurdle::ConstantRate;
using hurdle::Controller;
using hurdle::DetectionStage;
using hurdle::DetectionStatus;
using hurdle::GaussianGain;
using hurdle::GridShape;
using hurdle::HopfCpg;
using hurdle::Index;
using hurdle::Lms;
using hurdle::Matrix;
using hurdle::Newton;
using hurdle::Nlms;
using hurdle::Rls;
using hurdle::Scalar;
using hurdle::StmMap;
using hurdle::TickInput;
using hurdle::TickResult;
using hurdle::TickStatus;
using hurdle::Vector;

constexpr Scalar kTwoPi = 6.283185307179586;
constexpr Scalar kNaN = std::numeric_limits<Scalar>::quiet_NaN();
constexpr Scalar kInf = std::numeric_limits<Scalar>::infinity();

/// Counts allocations in a region and forbids Eigen's.
class NoAllocationRegion {
 public:
  NoAllocationRegion() {
    g_allocations = 0;
    g_counting = true;
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~NoAllocationRegion() { stop(); }
  long stop() {
    Eigen::internal::set_is_malloc_allowed(true);
    g_counting = false;
    return g_allocations.load();
  }
};

/// Per-member snapshot of a state (each member serialised alone), so that a
/// difference can be reported by name and some members can be ignored.
template <class C>
std::vector<std::pair<std::string, std::string>> snapshot(const C& c, const std::set<std::string>& ignore = {}) {
  std::vector<std::pair<std::string, std::string>> out;
  auto visit = [&](const char* name, const auto& member, auto&&...) {
    if (ignore.count(name) != 0) return;
    std::string bytes;
    hurdle::io::StateWriter w(bytes);
    w(name, member);
    out.emplace_back(name, std::move(bytes));
  };
  c.visit_state(visit);
  return out;
}

template <class C>
std::string first_difference(const C& a, const C& b, const std::set<std::string>& ignore = {}) {
  const auto sa = snapshot(a, ignore);
  const auto sb = snapshot(b, ignore);
  if (sa.size() != sb.size()) return "member count";
  for (std::size_t k = 0; k < sa.size(); ++k)
    if (sa[k] != sb[k]) return sa[k].first;
  return "";
}

/// True if every real in the state is finite.
template <class S>
bool all_finite(const S& s, std::string* bad = nullptr) {
  bool ok = true;
  auto visit = [&](const char* name, const auto& member, auto&&...) {
    using T = std::decay_t<decltype(member)>;
    bool finite = true;
    if constexpr (hurdle::io::is_eigen_dense<T>::value) {
      finite = member.allFinite();
    } else if constexpr (std::is_floating_point_v<T>) {
      finite = std::isfinite(member);
    }
    if (!finite && ok) {
      ok = false;
      if (bad != nullptr) *bad = name;
    }
  };
  s.visit_state(visit);
  return ok;
}

/// A walking stream read off the controller's own stride phase (see test_io.cpp).
class Stream {
 public:
  Stream(Index sensors, Index features, unsigned seed)
      : rng_(seed), x_(Vector::Zero(features)), y_(Vector::Zero(sensors)), q_(Vector::Zero(8)) {}

  /// Fills the next sample without ticking.
  template <class C>
  void next(const C& c) {
    const Scalar phase = c.cpg().stride_phase();
    const long stride = static_cast<long>(static_cast<Scalar>(n_) * 0.01);
    for (Index k = 0; k < x_.size(); ++k) {
      x_(k) = 0.3 * std::cos(kTwoPi * (phase + 0.25 * static_cast<Scalar>(k))) + 0.005 * gauss_(rng_);
    }
    for (Index i = 0; i < y_.size(); ++i) {
      Scalar y = 40.0 + 30.0 * static_cast<Scalar>(i) / static_cast<Scalar>(y_.size()) +
                 5.0 * std::sin(2.0 * kTwoPi * phase + 0.3 * static_cast<Scalar>(i));
      if (stride % 7 == 6 && i < 2 && phase > 0.3 && phase < 0.5) y -= 20.0;
      y_(i) = y * (1.0 + 0.01 * gauss_(rng_));
    }
    in_.dt = 0.004 + 0.002 * static_cast<Scalar>(n_ % 4);
    in_.obstacle_distance = (n_ % 900) < 40 ? 0.05 : kNaN;
    ++n_;
  }
  template <class C>
  TickResult step(C& c) {
    next(c);
    if (n_ % 600 == 300) (void)c.learning_signal((n_ / 600) % 2 == 0 ? 1 : -1);
    return c.tick(x_, y_, in_, q_);
  }

  Vector& x() { return x_; }
  Vector& y() { return y_; }
  TickInput& input() { return in_; }
  Vector& targets() { return q_; }
  long count() const { return n_; }

 private:
  std::mt19937 rng_;
  std::normal_distribution<Scalar> gauss_{0.0, 1.0};
  Vector x_, y_, q_;
  TickInput in_;
  long n_ = 0;
};

bool bitwise_equal(const Vector& a, const Vector& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(Scalar)) == 0;
}

// ---- no allocation ------------------------------------------------------------

/// lift_off: the ODE example's signals too (lift-off learning, forgetting, a free norm).
template <class P, class R, class G>
void check_controller_never_allocates(bool lift_off = false) {
  using C = Controller<P, R, G, StmMap, HopfCpg>;
  typename C::Params params{};  // the Bioloid grid, 10 x 16 cells, 8 features
  params.lift_off_learning = params.forget_after_reflex = lift_off;
  if (lift_off) params.map.min_weight_norm = 1e-3, params.map.max_weight_norm = 4;
  C c(params);
  Stream s(params.shape.sensors, params.shape.features, 3);
  Vector wrong_size = Vector::Zero(params.shape.features + 1);
  Index phases = 0, lift_offs_known = 0;
  Index statuses[6] = {0, 0, 0, 0, 0, 0};
  long allocations = 0;
  {
    NoAllocationRegion region;
    for (int n = 0; n < 4000; ++n) {  // 40 strides from construction: calibration, learning, reflex
      s.next(c);
      // The distance known until the armed swing lifts off, so that it is graded.
      if (lift_off && n % 900 < 400) s.input().obstacle_distance = 0.05;
      if (n % 600 == 300) (void)c.learning_signal(n % 1200 == 300 ? 1 : -1);
      if (n % 97 == 5) s.x()(n % params.shape.features) = kNaN;
      if (n % 89 == 7) s.y()(n % params.shape.sensors) = -kInf;
      if (n % 83 == 9) s.y()(0) = 1e9;  // out of range
      if (n % 101 == 11) s.input().dt = kNaN;
      const TickResult r = n % 211 == 13 ? c.tick(wrong_size, s.y(), s.input(), s.targets())
                                         : c.tick(s.x(), s.y(), s.input(), s.targets());
      phases += r.phase_completed ? 1 : 0;
      lift_offs_known += c.lift_off_distance() >= 0 ? 1 : 0;
      ++statuses[static_cast<int>(r.status)];
    }
    allocations = region.stop();
  }
  CHECK(allocations == 0);
  CHECK(phases > 16 * 25);  // ~28 strides at a mean dt of 7 ms
  CHECK(c.reflex().fired_count() > 0);
  if (lift_off) CHECK(lift_offs_known > 0);  // the graded path ran in the region
  CHECK(c.learning_signals() > 0);
  CHECK(statuses[static_cast<int>(TickStatus::ok)] > 3000);
  CHECK(statuses[static_cast<int>(TickStatus::rejected_sample)] > 0);
  CHECK(statuses[static_cast<int>(TickStatus::bad_dt)] > 0);
  CHECK(statuses[static_cast<int>(TickStatus::bad_size)] > 0);
  CHECK(statuses[static_cast<int>(TickStatus::out_of_range)] > 0);
}

template <class P, class R, class G>
void check_detection_never_allocates() {
  using D = DetectionStage<P, R, G>;
  const GridShape shape{10, 16, 8};
  D d(shape, typename D::Params{});
  hurdle_test::SyntheticStride synth;
  synth.spike_strides = {20, 35};
  synth.change_stride = 30;
  std::vector<hurdle_test::PhaseSample> samples;
  synth.generate(40, [&](const hurdle_test::PhaseSample& p) { samples.push_back(p); });
  Vector bad_u = samples[0].inputs;
  bad_u(3) = kNaN;
  Index ok = 0;
  Index refused = 0;
  long allocations = 0;
  {
    NoAllocationRegion region;
    for (const auto& p : samples) {
      ok += d.update(p.phase, p.inputs, p.ranges) == DetectionStatus::ok ? 1 : 0;
      refused += d.update(p.phase, bad_u, p.ranges) == DetectionStatus::rejected_sample ? 1 : 0;
      refused += d.update(shape.phases, p.inputs, p.ranges) == DetectionStatus::bad_phase ? 1 : 0;
    }
    allocations = region.stop();
  }
  CHECK(allocations == 0);
  CHECK(ok == 40 * 16);
  CHECK(refused == 2 * 40 * 16);
}

template <class P>
void check_all_rates_and_gains() {
  check_controller_never_allocates<P, ConstantRate, GaussianGain>();
  check_controller_never_allocates<P, ConfidenceRate, GaussianGain>();
  check_controller_never_allocates<P, ConfidenceRate, GaussianGain>(true);
  check_controller_never_allocates<P, ConfidenceRate, ConfidenceGain>();
  check_detection_never_allocates<P, ConstantRate, GaussianGain>();
  check_detection_never_allocates<P, ConfidenceRate, GaussianGain>();
  check_detection_never_allocates<P, ConfidenceRate, ConfidenceGain>();
}

// ---- long run -----------------------------------------------------------------

/// xorshift64*: cheap noise for 10^7 phase samples.
class FastNoise {
 public:
  explicit FastNoise(std::uint64_t seed) : s_(seed) {}
  /// Uniform in [-1, 1).
  Scalar next() {
    s_ ^= s_ >> 12;
    s_ ^= s_ << 25;
    s_ ^= s_ >> 27;
    const std::uint64_t v = s_ * 0x2545F4914F6CDD1Dull;
    return static_cast<Scalar>(v >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  }

 private:
  std::uint64_t s_;
};

struct LongRunReport {
  Scalar max_weight = 0;
  Scalar max_inverse_hessian_eigenvalue = 0;
  Scalar min_inverse_hessian_eigenvalue = kInf;
  Scalar final_mean_abs_error = 0;
  long strides = 0;
  std::string non_finite;
};

template <class P>
LongRunReport long_run(const GridShape& shape, long strides) {
  using D = DetectionStage<P, ConfidenceRate, GaussianGain>;
  D d(shape, typename D::Params{});
  // One noiseless stride of each gait from the synthetic signal; noise, spikes
  // and outliers are added per sample below.
  hurdle_test::SyntheticStride synth;
  synth.sensors = shape.sensors;
  synth.phases = shape.phases;
  synth.noise = 0.0;
  synth.change_stride = 1;
  std::vector<Vector> u[2], y[2];
  synth.generate(2, [&](const hurdle_test::PhaseSample& p) {
    u[p.stride].push_back(p.inputs);
    y[p.stride].push_back(p.ranges);
  });
  FastNoise noise(12345);
  Vector un = u[0][0];
  Vector yn = y[0][0];
  LongRunReport report;
  Scalar error_sum = 0;
  for (long s = 0; s < strides; ++s) {
    const int g = static_cast<int>((s / 20000) % 2);  // a gait change every 20000 strides
    const bool spiked = s % 50 == 49;
    const bool last = s == strides - 1;
    for (Index j = 0; j < shape.phases; ++j) {
      for (Index k = 1; k < un.size(); ++k) un(k) = u[g][j](k) + 0.01 * noise.next();
      for (Index i = 0; i < yn.size(); ++i) {
        Scalar v = y[g][j](i) * (1.0 + 0.02 * noise.next());
        if (spiked && synth.is_spiked_cell(i, j)) v -= 0.3;
        yn(i) = std::clamp(v, 0.0, 1.0);  // the raw layer's normalised range
      }
      if (s % 997 == 500 && j == 0) yn.setConstant(1.0);  // a saturated reading
      if (d.update(j, un, yn) != DetectionStatus::ok) {
        report.non_finite = "update refused";
        return report;
      }
      if (last) error_sum += d.errors().segment(j * shape.sensors, shape.sensors).cwiseAbs().sum();
    }
    if (s % 10000 == 9999 && !all_finite(d, &report.non_finite)) {
      report.strides = s + 1;
      return report;
    }
  }
  report.strides = strides;
  all_finite(d, &report.non_finite);
  report.max_weight = d.predictor().weights().cwiseAbs().maxCoeff();
  report.final_mean_abs_error = error_sum / static_cast<Scalar>(shape.cells());
  if constexpr (std::is_same_v<P, Newton> || std::is_same_v<P, Rls>) {
    for (Index j = 0; j < shape.phases; ++j) {
      const Matrix pj = d.predictor().inverse_hessian(j);
      REQUIRE(pj.allFinite());
      REQUIRE((pj - pj.transpose()).cwiseAbs().maxCoeff() == 0.0);  // symmetric, exactly
      Eigen::LLT<Matrix> llt(pj);
      REQUIRE(llt.info() == Eigen::Success);  // positive definite
      Eigen::SelfAdjointEigenSolver<Matrix> eig(pj);
      report.min_inverse_hessian_eigenvalue =
          std::min(report.min_inverse_hessian_eigenvalue, eig.eigenvalues().minCoeff());
      report.max_inverse_hessian_eigenvalue =
          std::max(report.max_inverse_hessian_eigenvalue, eig.eigenvalues().maxCoeff());
    }
  }
  // Confidences in [0, 1], gains in ]0, gf_max].
  CHECK(d.confidence().minCoeff() >= 0.0);
  CHECK(d.confidence().maxCoeff() <= 1.0);
  CHECK(d.gains().minCoeff() > 0.0);
  CHECK(d.gains().maxCoeff() <= 2.0);
  return report;
}

template <class P>
void check_long_run(const char* name) {
  const GridShape shape{10, 16, 8};
  const long strides = HURDLE_RELIABILITY_STRIDES;
  const LongRunReport r = long_run<P>(shape, strides);
  INFO(name << ": " << r.strides << " strides");
  CHECK(r.non_finite.empty());
  CHECK(r.strides == strides);
  // Bounded: the weights of an affine model of ranges in [0, 1] from inputs
  // of size ~0.3 stay small, and the model still tracks the signal (2 %
  // noise on ranges of ~0.5: mean |d| ~ 0.005).
  CHECK(r.max_weight < 50.0);
  CHECK(r.final_mean_abs_error < 0.05);
  if constexpr (std::is_same_v<P, Newton> || std::is_same_v<P, Rls>) {
    // Bound on P_j in a direction the data never excite: the cycling
    // regulariser adds rho = (1 - lambda) delta n to each diagonal entry of
    // H_j once every n updates, and forgetting multiplies H_j by lambda at each,
    // so just before a renewal H_kk >= rho lambda^(n-1), P_j <= 1 / (rho lambda^(n-1)).
    // (That is ~1/delta only for lambda near 1: Newton's default lambda = 0.5
    // with n = 9 gives 5.7e4.) Strongest forgetting: Newton's lambda, Rls's min_forgetting.
    const Scalar lambda = std::is_same_v<P, Newton> ? Newton::Params{}.forgetting : Rls::Params{}.min_forgetting;
    const Scalar delta = std::is_same_v<P, Newton> ? Newton::Params{}.regularization : Rls::Params{}.regularization;
    const auto n = static_cast<Scalar>(shape.inputs());
    const Scalar bound = 1.0 / ((1.0 - lambda) * delta * n * std::pow(lambda, n - 1.0));
    CHECK(r.min_inverse_hessian_eigenvalue > 0.0);
    CHECK(r.max_inverse_hessian_eigenvalue < bound);
    WARN(name << ": P_j eigenvalues in [" << r.min_inverse_hessian_eigenvalue << ", "
              << r.max_inverse_hessian_eigenvalue << "], bound " << bound);
  }
  WARN(name << ": " << r.strides << " strides x " << shape.phases << " phases, max |w| " << r.max_weight
            << ", final mean |d| " << r.final_mean_abs_error);
}

// ---- configuration checks -------------------------------------------------------

/// Expects a ConfigError whose message names the parameter and its bound.
template <class F>
void expect_config_error(F&& make, const std::string& name, const std::string& bound) {
  try {
    make();
    FAIL_CHECK("no ConfigError for " << name);
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    INFO(what);
    CHECK(what.find(name) != std::string::npos);
    CHECK(what.find(bound) != std::string::npos);
  }
}

using Ctl = Controller<>;

Ctl::Params small() {
  Ctl::Params p;
  p.shape = GridShape{3, 8, 2};
  return p;
}

template <class Edit>
void controller_rejects(Edit edit, const std::string& name, const std::string& bound) {
  expect_config_error(
      [&] {
        Ctl::Params p = small();
        edit(p);
        Ctl c(p);
      },
      name, bound);
}

template <class Policy, class Edit>
void policy_rejects(Edit edit, const std::string& name, const std::string& bound) {
  expect_config_error(
      [&] {
        typename Policy::Params p;
        edit(p);
        Policy policy(GridShape{3, 8, 2}, p);
      },
      name, bound);
}

}  // namespace

TEST_CASE("the allocation counter counts", "[reliability]") {
  NoAllocationRegion region;
  // volatile: a new/delete pair whose result is unused may be elided.
  int* volatile p = new int(3);
  const long counted = region.stop();
  delete p;
  CHECK(counted == 1);
  CHECK(Eigen::internal::is_malloc_allowed());
}

TEST_CASE("Controller::tick and DetectionStage::update never allocate, every default policy combination",
          "[reliability][alloc]") {
  SECTION("Lms") { check_all_rates_and_gains<Lms>(); }
  SECTION("Nlms") { check_all_rates_and_gains<Nlms>(); }
  SECTION("Newton") { check_all_rates_and_gains<Newton>(); }
  SECTION("Rls") { check_all_rates_and_gains<Rls>(); }
}

TEST_CASE("non-finite and out-of-range samples never reach the learned state", "[reliability]") {
  // Three controllers see the same good ticks; at the same ticks each gets a
  // different bad sample. Everything learned must be bit-identical, and only
  // the counters of bad samples differ.
  enum Kind { kNaNFeature, kInfRange, kTooFar, kNegativeRange, kHugeFeature };
  const std::vector<Kind> kinds = {kNaNFeature, kInfRange, kTooFar, kNegativeRange, kHugeFeature};
  std::vector<Ctl> controllers;
  for (std::size_t k = 0; k < kinds.size(); ++k) controllers.emplace_back(small());
  std::vector<Stream> streams;
  for (std::size_t k = 0; k < kinds.size(); ++k) streams.emplace_back(3, 2, 17);
  // The out-of-range rule switched off: the far reading then does poison the running maximum.
  Ctl::Params open = small();
  open.max_range = kInf;
  Ctl unprotected(open);
  Stream unprotected_stream(3, 2, 17);

  Index bad = 0;
  for (int n = 0; n < 5000; ++n) {
    const bool corrupt = n % 37 == 3;
    bad += corrupt ? 1 : 0;
    for (std::size_t k = 0; k < kinds.size(); ++k) {
      Stream& s = streams[k];
      s.next(controllers[k]);
      if (corrupt) {
        switch (kinds[k]) {
          case kNaNFeature: s.x()(n % 2) = kNaN; break;
          case kInfRange: s.y()(n % 3) = (n % 2 ? kInf : -kInf); break;
          case kTooFar: s.y()(n % 3) = 2e6; break;
          case kNegativeRange: s.y()(n % 3) = -0.5; break;
          case kHugeFeature: s.x()(n % 2) = -3e6; break;
        }
      }
      const TickResult r = controllers[k].tick(s.x(), s.y(), s.input(), s.targets());
      const TickStatus expected = !corrupt ? TickStatus::ok
                                  : (kinds[k] == kNaNFeature || kinds[k] == kInfRange) ? TickStatus::rejected_sample
                                                                                       : TickStatus::out_of_range;
      REQUIRE(r.status == expected);
    }
    unprotected_stream.next(unprotected);
    if (corrupt) unprotected_stream.y()(n % 3) = 2e6;
    (void)unprotected.tick(unprotected_stream.x(), unprotected_stream.y(), unprotected_stream.input(),
                           unprotected_stream.targets());
  }
  REQUIRE(controllers[0].detection().iterations().sum() > 250);  // 35 s of walking, 8 phases
  const std::set<std::string> counters = {"raw.rejected_samples", "rejected_samples", "out_of_range_samples"};
  for (std::size_t k = 1; k < kinds.size(); ++k) {
    INFO("kind " << k);
    CHECK(first_difference(controllers[0], controllers[k], counters).empty());
    CHECK(bitwise_equal(streams[0].targets(), streams[k].targets()));
  }
  // Counted once, by the controller: the raw layer never sees a bad sample.
  CHECK(controllers[0].rejected_samples() == bad);
  CHECK(controllers[0].raw().rejected_samples() == 0);
  CHECK(controllers[0].out_of_range_samples() == 0);
  CHECK(controllers[2].out_of_range_samples() == bad);
  CHECK(controllers[2].rejected_samples() == 0);
  CHECK(controllers[2].raw().rejected_samples() == 0);
  // The running maxima are those of the good readings (< 80 * 1.05).
  CHECK(controllers[2].raw().range_max().maxCoeff() < 90.0);
  CHECK(unprotected.raw().range_max().maxCoeff() == 2e6);
  for (const auto& c : controllers) CHECK(all_finite(c));
}

TEST_CASE("the out-of-range limits are inclusive and configurable", "[reliability]") {
  Ctl::Params p = small();
  p.min_range = 10;
  p.max_range = 100;
  p.max_feature = 2;
  Ctl c(p);
  Vector q = Vector::Zero(8);
  TickInput in;
  auto tick = [&](Scalar x0, Scalar y0) {
    Vector x(2), y(3);
    x << x0, 0.5;
    y << y0, 50, 50;
    return c.tick(x, y, in, q).status;
  };
  CHECK(tick(2.0, 100.0) == TickStatus::ok);
  CHECK(tick(-2.0, 10.0) == TickStatus::ok);
  CHECK(tick(2.0000001, 50.0) == TickStatus::out_of_range);
  CHECK(tick(0.0, 100.0000001) == TickStatus::out_of_range);
  CHECK(tick(0.0, 9.9999999) == TickStatus::out_of_range);
  CHECK(tick(kNaN, 200.0) == TickStatus::rejected_sample);  // non-finite wins, counted once
  CHECK(c.out_of_range_samples() == 3);
  CHECK(c.rejected_samples() == 1);
}

TEST_CASE("a bad dt or size advances nothing and holds the set-points", "[reliability]") {
  Ctl c(small());
  Stream s(3, 2, 8);
  for (int n = 0; n < 1234; ++n) (void)s.step(c);
  const Vector held = s.targets();
  const std::string before = hurdle::state_bytes(c);
  const Index bad_before = c.bad_ticks();
  const Scalar max_dt = c.params().max_dt;
  const std::vector<Scalar> bad_dts = {0.0,   -0.0, -1e-3, -kInf, kInf, kNaN, std::nextafter(max_dt, 1.0),
                                       1e300, 2 * max_dt};
  for (const Scalar dt : bad_dts) {
    s.next(c);
    s.input().dt = dt;
    s.targets().setConstant(123.0);
    const TickResult r = c.tick(s.x(), s.y(), s.input(), s.targets());
    INFO("dt = " << dt);
    CHECK(r.status == TickStatus::bad_dt);
    CHECK_FALSE(r.phase_completed);
    CHECK(bitwise_equal(s.targets(), held));
  }
  CHECK(c.bad_ticks() == bad_before + static_cast<Index>(bad_dts.size()));
  CHECK(first_difference(c, Ctl(small()), {}) != "");  // the snapshot sees state at all
  // Nothing but the bad-tick counter changed.
  Ctl reference(small());
  REQUIRE(hurdle::load_state_bytes(reference, before).ok());
  CHECK(first_difference(c, reference, {"bad_ticks"}).empty());

  // Wrong sizes: not even counted.
  Vector x3 = Vector::Zero(3), y2 = Vector::Zero(2), q7 = Vector::Zero(7);
  CHECK(c.tick(x3, s.y(), s.input(), s.targets()).status == TickStatus::bad_size);
  CHECK(c.tick(s.x(), y2, s.input(), s.targets()).status == TickStatus::bad_size);
  CHECK(c.tick(s.x(), s.y(), s.input(), q7).status == TickStatus::bad_size);
  CHECK(first_difference(c, reference, {"bad_ticks"}).empty());

  // dt = max_dt exactly is a valid tick.
  s.next(c);
  s.input().dt = max_dt;
  CHECK(c.tick(s.x(), s.y(), s.input(), s.targets()).status == TickStatus::ok);
}

TEST_CASE("the same inputs give bit-identical set-points and saved state", "[reliability]") {
  auto run = [](auto tag, unsigned seed, std::vector<Vector>& targets) {
    using C = typename decltype(tag)::type;
    typename C::Params p;  // the full Bioloid grid
    C c(p);
    Stream s(p.shape.sensors, p.shape.features, seed);
    for (int n = 0; n < 3000; ++n) {
      (void)s.step(c);
      if (n % 10 == 0) targets.push_back(s.targets());
    }
    return hurdle::state_bytes(c);
  };
  auto compare = [&](auto tag) {
    std::vector<Vector> ta, tb, tc;
    const std::string a = run(tag, 4, ta);
    const std::string b = run(tag, 4, tb);
    const std::string other = run(tag, 5, tc);
    REQUIRE(ta.size() == tb.size());
    for (std::size_t k = 0; k < ta.size(); ++k) REQUIRE(bitwise_equal(ta[k], tb[k]));
    CHECK(a == b);
    CHECK(a != other);  // a different noise stream does change the state
  };
  compare(std::common_type<Controller<Lms, ConfidenceRate, GaussianGain>>{});
  compare(std::common_type<Controller<Newton, ConfidenceRate, ConfidenceGain>>{});
  compare(std::common_type<Controller<Rls, ConstantRate, GaussianGain>>{});
  compare(std::common_type<Controller<Nlms, ConfidenceRate, GaussianGain>>{});
}

TEST_CASE("every described parameter is refused outside its bounds, naming it", "[reliability][config]") {
  // Derived from the descriptions (visit_params): each field of a whole
  // controller's Params, just outside its bounds and at NaN (and at +-inf
  // where they ask for finite values), must be refused by name.
  const auto check = [](auto tag) {
    using C = typename decltype(tag)::type;
    typename C::Params p;
    p.shape = GridShape{3, 8, 2};
    const auto problems = hurdle::testing::check_bounds_refused(p, [](const typename C::Params& q) { C c(q); });
    for (const auto& line : problems) FAIL_CHECK(line);
    CHECK(hurdle::testing::leaves(p).size() > 60);
  };
  check(std::common_type<Controller<Lms, ConfidenceRate, GaussianGain>>{});
  check(std::common_type<Controller<Nlms, ConfidenceRate, ConfidenceGain>>{});
  check(std::common_type<Controller<Newton, ConfidenceRate, ConfidenceGain>>{});
  check(std::common_type<Controller<Rls, ConstantRate, GaussianGain>>{});
}

TEST_CASE("the rules that tie parameters together are checked at construction, naming them",
          "[reliability][config]") {
  SECTION("controller") {
    controller_rejects([](Ctl::Params& p) { p.shape.sensors = 0; }, "sensors", ">= 1");
    controller_rejects([](Ctl::Params& p) { p.shape.phases = 0; }, "phases", ">= 1");
    controller_rejects([](Ctl::Params& p) { p.shape.features = -1; }, "features", ">= 0");
    controller_rejects([](Ctl::Params& p) { p.reflex_trigger = hurdle::ReflexTrigger::detection; },
                       "obstacle.reach.size()", "n_s");
    controller_rejects([](Ctl::Params& p) { p.min_range = 5, p.max_range = 5; }, "min_range", "< max_range");
    controller_rejects([](Ctl::Params& p) { p.reflex_trigger = static_cast<hurdle::ReflexTrigger>(7); },
                       "reflex_trigger", "distance, detection or both");
  }
  SECTION("mismatched sizes") {
    controller_rejects([](Ctl::Params& p) { p.raw.feature_scale = Vector::Ones(3); }, "feature_scale.size()",
                       "0 or n_f");
    controller_rejects([](Ctl::Params& p) { p.raw.feature_offset = Vector::Ones(1); }, "feature_offset.size()",
                       "0 or n_f");
    controller_rejects([](Ctl::Params& p) { p.raw.range_max = Vector::Ones(2); }, "range_max.size()", "n_s");
    controller_rejects(
        [](Ctl::Params& p) { p.raw.range_scaling = hurdle::StrideDivider::RangeScaling::configured_max; },
        "range_max.size()", "n_s");
  }
  SECTION("raw layer") {
    controller_rejects([](Ctl::Params& p) { p.raw.range_floor = 0; }, "range_floor", "finite and > 0");
    controller_rejects([](Ctl::Params& p) { p.raw.range_max = Vector::Constant(3, kNaN); }, "range_max[i]",
                       "finite and > 0");
    controller_rejects([](Ctl::Params& p) { p.raw.feature_scale = Vector::Constant(2, kInf); }, "feature_scale[k]",
                       "finite and >= DBL_MIN");
    // Denormal: 1 / scale overflows, every feature would normalise to inf.
    controller_rejects([](Ctl::Params& p) { p.raw.feature_scale = Vector::Constant(2, 1e-320); },
                       "feature_scale[k]", ">= DBL_MIN");
    // Normal, but max_feature / scale = 1e6 / 1e-303 = 1e309 overflows.
    controller_rejects([](Ctl::Params& p) { p.raw.feature_scale = Vector::Constant(2, 1e-303); },
                       "raw.feature_scale[k]", "is finite");
    controller_rejects([](Ctl::Params& p) { p.raw.feature_offset = Vector::Constant(2, kNaN); }, "feature_offset[k]",
                       "finite");
  }
  SECTION("policies") {
    // A subnormal kappa made eta = 1 / (kappa lambda_max) infinite.
    policy_rejects<Lms>([](Lms::Params& p) { p.rate_divisor = 5e-324; }, "rate_divisor", ">= 1e-6");
    policy_rejects<ConfidenceRate>([](ConfidenceRate::Params& p) { p.alpha1 = 0.5; }, "alpha1 + alpha2", "1");
    policy_rejects<GaussianGain>([](GaussianGain::Params& p) { p.bounds.min_gain = 2; }, "min_gain",
                                 "(0, max_gain]");
    policy_rejects<GaussianGain>([](GaussianGain::Params& p) { p.bounds.initial_gain = 3; }, "initial_gain",
                                 "[min_gain, max_gain]");
    policy_rejects<StmMap>([](StmMap::Params& p) { p.stm_tau_decay = 0.5; }, "stm_tau_decay", ">= stm_tau_rise");
    policy_rejects<StmMap>([](StmMap::Params& p) { p.max_weight_norm = 0.9; }, "max_weight_norm",
                           ">= min_weight_norm");
  }
  SECTION("CPG and reflex") {
    controller_rejects([](Ctl::Params& p) { p.cpg.coupling = 2; }, "coupling", "[0, alpha/3)");
    controller_rejects([](Ctl::Params& p) { p.cpg.max_substep = 1; }, "max_substep", "period/20");
    controller_rejects([](Ctl::Params& p) { p.cpg.alpha = 1e6; }, "alpha * max_substep", "<= 0.5");
    controller_rejects([](Ctl::Params& p) { p.cpg.hip_sign(0) = 0.5; }, "hip_sign[i]", "+1 or -1");
    controller_rejects(
        [](Ctl::Params& p) {
          p.cpg.logistic_slope = 1;
          p.cpg.gait.duty_factor = 0.99;
        },
        "duty_factor", "rates are positive");
  }
}

TEST_CASE("10^6 strides of noisy data per predictor stay finite and bounded", "[reliability][long]") {
  SECTION("Lms") { check_long_run<Lms>("Lms"); }
  SECTION("Nlms") { check_long_run<Nlms>("Nlms"); }
  SECTION("Newton") { check_long_run<Newton>("Newton"); }
  SECTION("Rls") { check_long_run<Rls>("Rls"); }
}

namespace {

#ifndef HURDLE_EXTREME_TICKS
#define HURDLE_EXTREME_TICKS 1500
#endif

/// Every real field of a Controller's Params (a vector: all its values at
/// once), from the descriptions, and the two weight norms together (each
/// alone is refused beyond the other).
template <class C>
std::vector<std::string> real_fields() {
  std::vector<std::string> names;
  for (const auto& leaf : hurdle::testing::leaves(typename C::Params{}))
    if (leaf.is_real && leaf.size > 0 && leaf.name.rfind("shape.", 0) != 0) names.push_back(leaf.name);
  names.push_back("map weight norms (both)");
  return names;
}

template <class P>
void set_field(P& p, const std::string& name, Scalar v) {
  if (name == "map weight norms (both)") {
    p.map.min_weight_norm = p.map.max_weight_norm = v;
  } else {
    REQUIRE(hurdle::testing::set_leaf(p, name, v));
  }
}

/// Each field at each extreme value: refused at construction, or finite
/// state and set-points through an approach-like stream (stride-shaped
/// features and ranges, a range bump every 1.2 s, growing features, 0.1-49 ms
/// ticks, paw distances that arm the reflex, learning signals of both signs).
template <class C>
void check_extreme_parameters(int& accepted) {
  const Scalar values[] = {std::numeric_limits<Scalar>::denorm_min(), 1e-300, 1e-12, 1e-6, -1e-6, 1e6, 1e12, -1e6,
                           1e300, -1e300, std::numeric_limits<Scalar>::max()};
  for (const std::string& name : real_fields<C>()) {
    for (const Scalar value : values) {
      typename C::Params p;
      p.shape = GridShape{3, 6, 4};
      set_field(p, name, value);
      std::optional<C> made;
      try {
        made.emplace(p);
      } catch (const ConfigError&) {
        continue;
      }
      ++accepted;
      C& c = *made;
      Vector x(4), y(3), q(8);
      TickInput in;
      in.stride_length = std::numeric_limits<Scalar>::quiet_NaN();
      std::string bad;
      bool finite = true;
      for (int n = 0; n < HURDLE_EXTREME_TICKS && finite; ++n) {
        in.dt = n % 97 == 0 ? 0.049 : (n % 13 == 0 ? 1e-4 : 0.005);
        const Scalar phase = c.cpg().stride_phase();
        const Scalar feature_scale = n > 750 ? 3 : 1;
        const Scalar bump = (n / 240) % 4 == 3 ? 0.8 : 0.0;
        for (Index k = 0; k < 4; ++k)
          x(k) = feature_scale * std::cos(6.283185307179586 * (phase + 0.2 * static_cast<Scalar>(k)));
        for (Index i = 0; i < 3; ++i)
          y(i) = 1.0 + 0.5 * std::sin(6.283185307179586 * phase + static_cast<Scalar>(i)) + bump;
        in.obstacle_distance = 0.2 - 0.0004 * (n % 500);
        (void)c.tick(x, y, in, q);
        if (n % 250 == 249) (void)c.learning_signal(n % 500 == 249 ? 1 : -1);
        finite = q.allFinite() && (n % 25 != 24 || all_finite(c, &bad));
      }
      finite = finite && all_finite(c, &bad);
      INFO(name << " = " << value << ": non-finite " << (bad.empty() ? "set-point" : bad));
      CHECK(finite);
    }
  }
}

}  // namespace

TEST_CASE("every accepted extreme parameter keeps the controller finite", "[reliability][config]") {
  // 11 values from denorm_min to DBL_MAX, both signs, for each real field
  // the descriptions name and 8 policy combinations. Before this check existed such a sweep found
  // 109 configurations that were accepted and then went non-finite (STM map,
  // detections, predictor rates and inverse Hessians).
  int accepted = 0;
  check_extreme_parameters<Controller<Lms, ConstantRate, GaussianGain>>(accepted);
  check_extreme_parameters<Controller<Lms, ConfidenceRate, ConfidenceGain>>(accepted);
  check_extreme_parameters<Controller<Nlms, ConfidenceRate, GaussianGain>>(accepted);
  check_extreme_parameters<Controller<Nlms, ConstantRate, GaussianGain>>(accepted);
  check_extreme_parameters<Controller<Newton, ConfidenceRate, GaussianGain>>(accepted);
  check_extreme_parameters<Controller<Newton, ConfidenceRate, ConfidenceGain>>(accepted);
  check_extreme_parameters<Controller<Rls, ConfidenceRate, GaussianGain>>(accepted);
  check_extreme_parameters<Controller<Rls, ConfidenceRate, ConfidenceGain>>(accepted);
  INFO(accepted << " configurations accepted");
  CHECK(accepted > 2000);
}
