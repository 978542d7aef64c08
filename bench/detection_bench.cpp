// SPDX-License-Identifier: MIT
/// @file
/// Per-phase update of DetectionStage<Predictor, Rate, Gain> for every combination, at the
/// Bioloid and AIBO sizes, against the naive per-cell baseline doing the same maths.
#include <benchmark/benchmark.h>

#include <hurdle/detection.hpp>
#include <hurdle/novelty/confidence_gain.hpp>
#include <hurdle/novelty/gaussian_gain.hpp>
#include <hurdle/predict/lms.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/nlms.hpp>
#include <hurdle/predict/rate.hpp>
#include <hurdle/predict/rls.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <type_traits>
#include <vector>

#include "support/baseline.hpp"
#include "support/flops.hpp"
#include "support/records.hpp"
#include "support/registry.hpp"
#include "support/timing.hpp"

namespace hurdle_bench {
namespace {

using hurdle::DetectionStage;

constexpr std::size_t kTailSamples = 20000;

/// The fixture: one stage (hurdle's or the naive one), warmed up on the pool,
/// then updated phase after phase with the pool's records. The timed loop
/// gives the mean; a second pass timed call by call gives the tail.
template <class Impl>
struct PhaseUpdateFixture {
  static void run(benchmark::State& state, GridShape shape, double flops) {
    const PhaseRecords pool(shape, kPoolStrides);
    Impl stage(shape, typename Impl::Params{});
    Index k = 0;
    auto step = [&] {
      auto status = stage.update(pool.phase(k), pool.inputs.col(k), pool.ranges.col(k));
      benchmark::DoNotOptimize(status);
      if (++k == pool.size()) k = 0;
    };
    for (Index s = 0; s < kWarmupStrides * shape.phases; ++s) step();

    for (auto _ : state) step();

    benchmark::ClobberMemory();
    std::vector<std::uint64_t> samples;
    const TailStats tail = sample_calls(step, kTailSamples, samples);
    state.counters["flops"] = flops;
    state.counters["FLOPS"] = benchmark::Counter(flops, benchmark::Counter::kIsIterationInvariantRate);
    state.counters["p99_ns"] = tail.p99_ns;
    state.counters["p999_ns"] = tail.p999_ns;
    state.counters["max_ns"] = tail.max_ns;
  }
};

/// Runs hurdle's stage and the naive one on the same records and returns the
/// largest differences of h and o (they must agree to rounding).
template <class P, class R, class G>
std::string compare_with_baseline(const GridShape& shape) {
  const PhaseRecords pool(shape, kPoolStrides);
  DetectionStage<P, R, G> fast(shape, {});
  naive::Stage<P, R, G> slow(shape, {});
  double dh = 0, dout = 0, hmax = 0;
  long mismatched = 0, detections = 0;
  for (Index k = 0; k < 300 * shape.phases; ++k) {
    const Index m = k % pool.size();
    const Index j = pool.phase(m);
    (void)fast.update(j, pool.inputs.col(m), pool.ranges.col(m));
    (void)slow.update(j, pool.inputs.col(m), pool.ranges.col(m));
    for (Index i = 0; i < shape.sensors; ++i) {
      const auto c = shape.cell(i, j);
      dh = std::fmax(dh, std::abs(fast.predictions()(c) - slow.cell(i, j).h));
      hmax = std::fmax(hmax, std::abs(fast.predictions()(c)));
      dout = std::fmax(dout, std::abs(fast.detections()(c) - slow.cell(i, j).o));
      const bool a = fast.detections()(c) != 0.0, b = slow.cell(i, j).o != 0.0;
      mismatched += a != b;
      detections += a;
    }
  }
  char line[200];
  std::snprintf(line, sizeof line, "max|dh|=%.2e (|h|<=%.2f) max|do|=%.2e detections=%ld mismatched=%ld", dh, hmax,
                dout, detections, mismatched);
  return line;
}

/// The share of cells whose Gaussian F (its exp) the stage evaluates over the
/// pool after the warm-up, as the timed loop meets them; 1 for other gains.
template <class P, class R, class G>
double exp_share(const GridShape& shape) {
  if constexpr (!std::is_same_v<G, hurdle::GaussianGain>) {
    return 1.0;
  } else {
    const PhaseRecords pool(shape, kPoolStrides);
    DetectionStage<P, R, G> stage(shape, {});
    const Scalar gf_max = stage.params().gain.bounds.max_gain;
    long cells = 0, evaluated = 0;
    for (Index k = 0; k < (kWarmupStrides + kPoolStrides) * shape.phases; ++k) {
      const Index m = k % pool.size();
      const Index j = pool.phase(m);
      const hurdle::Vector before = stage.gains().segment(j * shape.sensors, shape.sensors);
      (void)stage.update(j, pool.inputs.col(m), pool.ranges.col(m));
      if (k < kWarmupStrides * shape.phases) continue;
      for (Index i = 0; i < shape.sensors; ++i) {
        const Scalar x = stage.gain().exponent_of(stage.errors().segment(j * shape.sensors + i, 1).array())(0);
        ++cells;
        evaluated += before(i) >= gf_max && x > hurdle::GaussianGain::kPositiveFactor ? 0 : 1;
      }
    }
    return static_cast<double>(evaluated) / static_cast<double>(cells);
  }
}

/// Registers phase/{hurdle,naive}/<P>/<R>/<G>/<size>, hurdle and naive next to
/// each other so their ratio is measured close in time.
template <class P, class R, class G>
void register_combination() {
  const std::string combo = std::string(P::name) + "/" + R::name + "/" + G::name;
  for (const BenchSize& size : kBenchSizes) {
    const FlopShape f{static_cast<double>(size.shape.sensors), static_cast<double>(size.shape.inputs()),
                      static_cast<double>(hurdle::ConfidenceRate::Params{}.window), exp_share<P, R, G>(size.shape)};
    const double flops = phase_update_flops<P, R, G>(f);
    const GridShape shape = size.shape;
    benchmark::RegisterBenchmark(("phase/hurdle/" + combo + "/" + size.name).c_str(),
                                 [shape, flops](benchmark::State& st) {
                                   PhaseUpdateFixture<DetectionStage<P, R, G>>::run(st, shape, flops);
                                 });
    benchmark::RegisterBenchmark(("phase/naive/" + combo + "/" + size.name).c_str(),
                                 [shape, flops](benchmark::State& st) {
                                   PhaseUpdateFixture<naive::Stage<P, R, G>>::run(st, shape, flops);
                                 });
    startup_checks().push_back({"check/" + combo + "/" + size.name,
                                [shape] { return compare_with_baseline<P, R, G>(shape); }});
  }
}

// Every pair DetectionStage accepts: ConfidenceGain needs ConfidenceRate's beta.
template <class P>
void register_rates() {
  register_combination<P, hurdle::ConstantRate, hurdle::GaussianGain>();
  register_combination<P, hurdle::ConfidenceRate, hurdle::GaussianGain>();
  register_combination<P, hurdle::ConfidenceRate, hurdle::ConfidenceGain>();
}

const bool registered = [] {
  register_rates<hurdle::Lms>();
  register_rates<hurdle::Nlms>();
  register_rates<hurdle::Newton>();
  register_rates<hurdle::Rls>();
  return true;
}();

}  // namespace
}  // namespace hurdle_bench
