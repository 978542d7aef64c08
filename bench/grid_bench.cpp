// SPDX-License-Identifier: MIT
/// @file
/// Growth with the grid: the per-phase update and the 1 kHz tick for n_s in {5, 10, 40, 160},
/// n_p in {16, 40, 64}, n_f in {8, 16, 32}, per predictor, with the state's bytes.
///
/// grid/phase/<P>/ns:../np:../nf:.. times DetectionStage<P, ConfidenceRate,
/// GaussianGain>::update as detection_bench.cpp does; its counters are the
/// cost per cell (one (sensor, phase) pair, n_s per update), the hand flop
/// count (support/flops.hpp) and the bytes of the stage's learned state.
/// Each predictor is one family whose complexity N is the flop count, so
/// Google Benchmark's oN fit says how well the hand count explains the
/// time (its RMS) and what a flop costs (its coefficient). grid/tick/<P>/..
/// times Controller<P>::tick (the mean; about n_p of every 1000 ticks
/// complete a phase), with the whole controller's state bytes.
#include <benchmark/benchmark.h>

#include <hurdle/controller.hpp>
#include <hurdle/detection.hpp>
#include <hurdle/novelty/gaussian_gain.hpp>
#include <hurdle/predict/lms.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/rate.hpp>
#include <hurdle/predict/rls.hpp>

#include <cstdint>
#include <memory>
#include <string>

#include "support/flops.hpp"
#include "support/records.hpp"
#include "support/state_bytes.hpp"
#include "support/tick_fixture.hpp"

namespace hurdle_bench {
namespace {

constexpr Index kGridPoolStrides = 16;  // 1.6 MB of records at the largest grid, streamed 1.5 KB an update

GridShape shape_of(const benchmark::State& state) {
  return GridShape{state.range(0), state.range(1), state.range(2)};
}

template <class P>
using GridStage = hurdle::DetectionStage<P, hurdle::ConfidenceRate, hurdle::GaussianGain>;

template <class P>
double grid_flops(const GridShape& shape) {
  const FlopShape f{static_cast<double>(shape.sensors), static_cast<double>(shape.inputs()),
                    static_cast<double>(hurdle::ConfidenceRate::Params{}.window)};
  return phase_update_flops<P, hurdle::ConfidenceRate, hurdle::GaussianGain>(f);
}

/// The warmed-up object of the last shape asked for: Google Benchmark calls
/// a case's function several times (to size its iteration count, then per
/// repetition) and the warm-up, up to a second at the largest grids, is
/// done once per case instead of on every call.
template <class T>
T& warmed(const GridShape& shape) {
  static GridShape key{0, 0, 0};
  static std::unique_ptr<T> slot;
  if (!slot || key.sensors != shape.sensors || key.phases != shape.phases || key.features != shape.features) {
    slot.reset();
    slot = std::make_unique<T>(shape);
    key = shape;
  }
  return *slot;
}

template <class P>
struct PhaseCase {
  PhaseRecords pool;
  GridStage<P> stage;
  Index k = 0;
  explicit PhaseCase(const GridShape& shape) : pool(shape, kGridPoolStrides), stage(shape, {}) {
    for (Index s = 0; s < kWarmupStrides * shape.phases; ++s) step();
  }
  void step() noexcept {
    auto status = stage.update(pool.phase(k), pool.inputs.col(k), pool.ranges.col(k));
    benchmark::DoNotOptimize(status);
    if (++k == pool.size()) k = 0;
  }
};

template <class P>
void grid_phase(benchmark::State& state) {
  const GridShape shape = shape_of(state);
  PhaseCase<P>& c = warmed<PhaseCase<P>>(shape);
  for (auto _ : state) c.step();
  const double flops = grid_flops<P>(shape);
  state.SetComplexityN(static_cast<std::int64_t>(flops));
  const auto cells = static_cast<double>(shape.sensors);
  state.counters["ns_per_cell"] =
      benchmark::Counter(cells * 1e-9, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["flops"] = flops;
  state.counters["state_bytes"] = static_cast<double>(state_bytes(c.stage));
}

template <class P>
void grid_tick(benchmark::State& state) {
  const GridShape shape = shape_of(state);
  auto& fx = warmed<TickFixture<hurdle::Controller<P>>>(shape);
  for (auto _ : state) {
    auto r = fx.tick();
    benchmark::DoNotOptimize(r);
  }
  state.counters["state_bytes"] = static_cast<double>(state_bytes(fx.controller));
}

void grid_args(benchmark::internal::Benchmark* b) {
  b->ArgNames({"ns", "np", "nf"});
  for (long ns : {5, 10, 40, 160})
    for (long np : {16, 40, 64})
      for (long nf : {8, 16, 32}) b->Args({ns, np, nf});
}

template <class P>
void register_predictor() {
  const std::string name = P::name;
  benchmark::RegisterBenchmark(("grid/phase/" + name).c_str(), grid_phase<P>)
      ->Apply(grid_args)
      ->Complexity(benchmark::oN);
  benchmark::RegisterBenchmark(("grid/tick/" + name).c_str(), grid_tick<P>)->Apply(grid_args);
}

const bool registered = [] {
  register_predictor<hurdle::Lms>();
  register_predictor<hurdle::Newton>();
  register_predictor<hurdle::Rls>();
  return true;
}();

}  // namespace
}  // namespace hurdle_bench
