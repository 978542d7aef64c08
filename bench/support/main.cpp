// SPDX-License-Identifier: MIT
/// @file
/// hurdle_bench's main: runs the startup checks, records the build in the context, runs the benchmarks.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <cstdio>
#include <string>

#include "support/registry.hpp"
#include "support/timing.hpp"

#ifndef HURDLE_BENCH_BUILD
#define HURDLE_BENCH_BUILD "unknown"
#endif

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext("hurdle.build", HURDLE_BENCH_BUILD);
  benchmark::AddCustomContext("hurdle.compiler", __VERSION__);
  benchmark::AddCustomContext("hurdle.eigen_simd", Eigen::SimdInstructionSetsInUse());
  // The widest floating-point peak this build can reach (machine_bench's probe of the same name).
#if defined(__AVX512F__) && defined(__FMA__)
  benchmark::AddCustomContext("hurdle.build_isa", "avx512_fma");
#elif defined(__AVX2__) && defined(__FMA__)
  benchmark::AddCustomContext("hurdle.build_isa", "avx2_fma");
#else
  benchmark::AddCustomContext("hurdle.build_isa", "sse2");
#endif
  benchmark::AddCustomContext("hurdle.tsc_ns_per_tick", std::to_string(hurdle_bench::ns_per_tick()));
  benchmark::AddCustomContext("hurdle.timer_overhead_ticks", std::to_string(hurdle_bench::timer_overhead_ticks()));
  for (const auto& check : hurdle_bench::startup_checks()) {
    const std::string result = check.run();
    benchmark::AddCustomContext(check.name, result);
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
