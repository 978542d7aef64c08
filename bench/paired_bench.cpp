// SPDX-License-Identifier: MIT
/// @file
/// The goal ratios measured in pairs: two stages updated in alternating chunks of a few
/// strides, each chunk timed, and the ratio taken chunk pair by chunk pair.
///
/// Why: on a shared VM a slow spell lasts from milliseconds to seconds, so two
/// benchmarks run one after the other can see different machines (unchanged
/// code was seen 0.6-1.5x itself between back-to-back processes, bench/README.md
/// run 10). Chunks of ~10-60 us alternate many times within one benchmark, so
/// a spell slows both sides of most pairs alike and the median of the per-pair
/// ratios keeps the ratio the goals are stated in.
#include <benchmark/benchmark.h>

#include <hurdle/detection.hpp>
#include <hurdle/novelty/gaussian_gain.hpp>
#include <hurdle/predict/lms.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/rate.hpp>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "support/baseline.hpp"
#include "support/records.hpp"
#include "support/phase_runner.hpp"
#include "support/timing.hpp"

namespace hurdle_bench {
namespace {

constexpr Index kStridesPerChunk = 4;  // 64 updates at Bioloid, 160 at AIBO


/// Each iteration: a chunk of `first`, a chunk of `second` (their order
/// swapped every other iteration, so neither always runs after the other's
/// cache footprint). Counters: ns per update of each (median over chunks),
/// and second/first, the median and quartiles over the chunk pairs.
template <class First, class Second>
void paired(benchmark::State& state, GridShape shape) {
  const PhaseRecords pool(shape, kPoolStrides);
  PhaseRunner<First, GridShape> a(shape, pool);
  PhaseRunner<Second, GridShape> b(shape, pool);
  a.updates(kWarmupStrides * shape.phases);
  b.updates(kWarmupStrides * shape.phases);
  const Index chunk = kStridesPerChunk * shape.phases;
  const double scale = ns_per_tick() / static_cast<double>(chunk);
  std::vector<double> first_ns, second_ns, ratio;
  first_ns.reserve(1 << 16);
  second_ns.reserve(1 << 16);
  ratio.reserve(1 << 16);
  bool swap = false;
  for (auto _ : state) {
    std::uint64_t ta = 0, tb = 0;
    if (swap) {
      tb = b.timed(chunk);
      ta = a.timed(chunk);
    } else {
      ta = a.timed(chunk);
      tb = b.timed(chunk);
    }
    swap = !swap;
    first_ns.push_back(static_cast<double>(ta) * scale);
    second_ns.push_back(static_cast<double>(tb) * scale);
    ratio.push_back(static_cast<double>(tb) / static_cast<double>(ta));
  }
  state.counters["first_ns"] = quantile(first_ns, 0.5);
  state.counters["second_ns"] = quantile(second_ns, 0.5);
  state.counters["ratio"] = quantile(ratio, 0.5);
  state.counters["ratio_q25"] = quantile(ratio, 0.25);
  state.counters["ratio_q75"] = quantile(ratio, 0.75);
  state.counters["pairs"] = static_cast<double>(ratio.size());
}

using hurdle::ConfidenceRate;
using hurdle::DetectionStage;
using hurdle::GaussianGain;
using hurdle::Lms;
using hurdle::Newton;

const bool registered = [] {
  for (const BenchSize& size : kBenchSizes) {
    const GridShape s = size.shape;
    const std::string tail = std::string("/ConfidenceRate/GaussianGain/") + size.name;
    // The issue-6 goals: naive / hurdle for LMS and Newton, Newton / LMS.
    benchmark::RegisterBenchmark(("pair/hurdle-naive/Lms" + tail).c_str(), [s](benchmark::State& st) {
      paired<DetectionStage<Lms, ConfidenceRate, GaussianGain>, naive::Stage<Lms, ConfidenceRate, GaussianGain>>(st,
                                                                                                               s);
    });
    benchmark::RegisterBenchmark(("pair/hurdle-naive/Newton" + tail).c_str(), [s](benchmark::State& st) {
      paired<DetectionStage<Newton, ConfidenceRate, GaussianGain>,
             naive::Stage<Newton, ConfidenceRate, GaussianGain>>(st, s);
    });
    benchmark::RegisterBenchmark(("pair/Lms-Newton" + tail).c_str(), [s](benchmark::State& st) {
      paired<DetectionStage<Lms, ConfidenceRate, GaussianGain>, DetectionStage<Newton, ConfidenceRate, GaussianGain>>(
          st, s);
    });
  }
  return true;
}();

}  // namespace
}  // namespace hurdle_bench
