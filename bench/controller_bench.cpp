// SPDX-License-Identifier: MIT
/// @file
/// Controller::tick at 1 kHz: the mean, the worst case of ticks with and without a
/// completed phase, and the heap allocations inside the timed loop (must be 0).
#include <benchmark/benchmark.h>

#include <hurdle/controller.hpp>
#include <hurdle/predict/newton.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "support/alloc_counter.hpp"
#include "support/records.hpp"
#include "support/tick_fixture.hpp"
#include "support/timing.hpp"

namespace hurdle_bench {
namespace {

/// Per-tick times in 1 ns buckets up to 100 us (the last bucket holds the rest).
struct Histogram {
  static constexpr std::size_t kBuckets = 100000;
  std::vector<std::uint32_t> counts = std::vector<std::uint32_t>(kBuckets, 0);
  std::uint64_t n = 0;
  double sum_ns = 0, max_ns = 0;

  void add(double ns) noexcept {
    const auto b = ns < 0 ? 0 : static_cast<std::size_t>(ns);
    ++counts[b < kBuckets ? b : kBuckets - 1];
    ++n;
    sum_ns += ns;
    if (ns > max_ns) max_ns = ns;
  }
  double mean() const { return n ? sum_ns / static_cast<double>(n) : 0.0; }
  double quantile(double q) const {
    const auto target = static_cast<std::uint64_t>(q * static_cast<double>(n));
    std::uint64_t seen = 0;
    for (std::size_t b = 0; b < kBuckets; ++b) {
      seen += counts[b];
      if (seen > target) return static_cast<double>(b);
    }
    return static_cast<double>(kBuckets);
  }
};

/// The mean tick, nothing else in the loop.
template <class Ctl>
void tick_mean(benchmark::State& state, GridShape shape) {
  TickFixture<Ctl> fx(shape);
  for (auto _ : state) {
    auto r = fx.tick();
    benchmark::DoNotOptimize(r);
  }
  benchmark::DoNotOptimize(fx.targets.data());
}

/// Every tick timed and its allocations counted; ticks that completed a
/// phase (and so ran the detection stage) are kept apart from the others.
/// These times are wall-clock (TSC): on a shared machine a tick that was
/// preempted counts its wait, so the means and maxima carry other processes'
/// slices; the medians (p50) are hardly affected.
template <class Ctl>
void tick_split(benchmark::State& state, GridShape shape) {
  TickFixture<Ctl> fx(shape);
  Histogram with_phase, without_phase;
  const double scale = ns_per_tick();
  const auto overhead = static_cast<double>(timer_overhead_ticks());
  std::uint64_t allocations = 0;
  for (auto _ : state) {
    const std::uint64_t a0 = allocation_count();
    const std::uint64_t t0 = tsc_begin();
    const hurdle::TickResult r = fx.tick();
    const std::uint64_t t1 = tsc_end();
    allocations += allocation_count() - a0;
    const double ns = (static_cast<double>(t1 - t0) - overhead) * scale;
    (r.phase_completed ? with_phase : without_phase).add(ns);
  }
  state.counters["allocs"] = static_cast<double>(allocations);
  state.counters["phase_ticks"] = static_cast<double>(with_phase.n);
  state.counters["phase_mean_ns"] = with_phase.mean();
  state.counters["phase_p50_ns"] = with_phase.quantile(0.5);
  state.counters["phase_p99_ns"] = with_phase.quantile(0.99);
  state.counters["phase_max_ns"] = with_phase.max_ns;
  state.counters["plain_mean_ns"] = without_phase.mean();
  state.counters["plain_p50_ns"] = without_phase.quantile(0.5);
  state.counters["plain_p99_ns"] = without_phase.quantile(0.99);
  state.counters["plain_p999_ns"] = without_phase.quantile(0.999);
  state.counters["plain_max_ns"] = without_phase.max_ns;
}

/// The tick's parts alone, to see where a tick goes: the CPG step, the map's
/// integration over all cells, the raw layer's binning of one sample.
void part_cpg_step(benchmark::State& state) {
  hurdle::HopfCpg cpg(hurdle::HopfCpg::Params{});
  for (Index t = 0; t < kWarmupTicks; ++t) (void)cpg.step(kDt);
  for (auto _ : state) {
    (void)cpg.step(kDt);
    benchmark::DoNotOptimize(cpg.x().data());
  }
}

void part_map_integrate(benchmark::State& state, GridShape shape) {
  hurdle::StmMap map(shape, hurdle::StmMap::Params{});
  // Novelty as the detection stage would hand it over: 0.25 on the cells
  // where the pool's obstacle brings a range nearer, 0 elsewhere.
  const PhaseRecords pool(shape, 8);
  Matrix novelty = Matrix::Zero(shape.sensors, pool.size());
  for (Index c = 0; c < pool.size(); ++c) {
    const Scalar phi = (static_cast<Scalar>(pool.phase(c)) + 0.5) / static_cast<Scalar>(shape.phases);
    for (Index i = 0; i < shape.sensors; ++i) {
      if (pool.ranges(i, c) < floor_range(i, shape.sensors, phi) - 0.15) novelty(i, c) = 0.25;
    }
  }
  const Index ticks_per_phase = kTicksPerStride / shape.phases;
  Index k = 0;
  for (auto _ : state) {
    const Index record = k / ticks_per_phase % pool.size();
    if (k % ticks_per_phase == 0) (void)map.set_novelty(pool.phase(record), novelty.col(record));
    auto ok = map.integrate(pool.phase(record), kDt);
    benchmark::DoNotOptimize(ok);
    ++k;
  }
}

void part_stride_divider(benchmark::State& state, GridShape shape) {
  hurdle::StrideDivider raw(shape, hurdle::StrideDivider::Params{});
  const TickSamples samples(shape, 2, kTicksPerStride);
  Index k = 0;
  for (auto _ : state) {
    const hurdle::Scalar phi = static_cast<hurdle::Scalar>(k % kTicksPerStride) / kTicksPerStride;
    auto done = raw.add(phi, samples.features.col(k), samples.ranges.col(k));
    benchmark::DoNotOptimize(done);
    if (++k == samples.size()) k = 0;
  }
}

template <class Ctl>
void register_controller(const std::string& name) {
  for (const BenchSize& bench_size : kBenchSizes) {
    const GridShape s = bench_size.shape;
    const std::string size = bench_size.name;
    benchmark::RegisterBenchmark(("tick/" + name + "/" + size + "/mean").c_str(),
                                 [s](benchmark::State& st) { tick_mean<Ctl>(st, s); });
    benchmark::RegisterBenchmark(("tick/" + name + "/" + size + "/split").c_str(),
                                 [s](benchmark::State& st) { tick_split<Ctl>(st, s); });
  }
}

const bool registered = [] {
  benchmark::RegisterBenchmark("part/HopfCpg_step", part_cpg_step);
  benchmark::RegisterBenchmark("part/StmMap_integrate/bioloid",
                               [](benchmark::State& st) { part_map_integrate(st, kBioloid); });
  benchmark::RegisterBenchmark("part/StmMap_integrate/aibo",
                               [](benchmark::State& st) { part_map_integrate(st, kAibo); });
  benchmark::RegisterBenchmark("part/StrideDivider_add/bioloid",
                               [](benchmark::State& st) { part_stride_divider(st, kBioloid); });
  register_controller<hurdle::Controller<>>("Lms");
  register_controller<hurdle::Controller<hurdle::Newton>>("Newton");
  return true;
}();

}  // namespace
}  // namespace hurdle_bench
