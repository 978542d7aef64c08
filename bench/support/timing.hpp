// SPDX-License-Identifier: MIT
/// @file
/// Per-call timing with the time-stamp counter, for the worst-case figures the mean loop cannot give.
#pragma once

#include <x86intrin.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <vector>

namespace hurdle_bench {

/// TSC reads fenced so the timed call cannot move across them.
inline std::uint64_t tsc_begin() noexcept {
  _mm_lfence();
  const std::uint64_t t = __rdtsc();
  _mm_lfence();
  return t;
}
inline std::uint64_t tsc_end() noexcept {
  unsigned aux = 0;
  const std::uint64_t t = __rdtscp(&aux);
  _mm_lfence();
  return t;
}

/// Nanoseconds per TSC tick, measured once against steady_clock over 20 ms.
inline double ns_per_tick() {
  static const double value = [] {
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    const std::uint64_t c0 = tsc_begin();
    while (clock::now() - t0 < std::chrono::milliseconds(20)) {
    }
    const std::uint64_t c1 = tsc_end();
    const auto t1 = clock::now();
    return std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(c1 - c0);
  }();
  return value;
}

/// Cost of an empty tsc_begin/tsc_end pair in ticks (the minimum of many),
/// subtracted from every per-call sample.
inline std::uint64_t timer_overhead_ticks() {
  static const std::uint64_t value = [] {
    std::uint64_t best = ~std::uint64_t{0};
    for (int k = 0; k < 100000; ++k) {
      const std::uint64_t a = tsc_begin();
      const std::uint64_t b = tsc_end();
      best = std::min(best, b - a);
    }
    return best;
  }();
  return value;
}

/// Mean, 99th and 99.9th percentile and maximum of per-call times, ns.
struct TailStats {
  double mean_ns = 0;
  double p99_ns = 0;
  double p999_ns = 0;
  double max_ns = 0;
};

/// Statistics of samples (TSC ticks, overhead already subtracted); sorts them.
inline TailStats tail_stats(std::vector<std::uint64_t>& samples) {
  TailStats s;
  if (samples.empty()) return s;
  const double scale = ns_per_tick();
  double sum = 0;
  for (auto v : samples) sum += static_cast<double>(v);
  std::sort(samples.begin(), samples.end());
  const auto at = [&](double q) {
    const auto i = static_cast<std::size_t>(q * static_cast<double>(samples.size() - 1));
    return static_cast<double>(samples[i]) * scale;
  };
  s.mean_ns = sum / static_cast<double>(samples.size()) * scale;
  s.p99_ns = at(0.99);
  s.p999_ns = at(0.999);
  s.max_ns = static_cast<double>(samples.back()) * scale;
  return s;
}

/// Times `count` calls of f() one by one (after the mean loop, outside it).
/// @param samples reused buffer, resized here (not in a timed region)
template <class F>
TailStats sample_calls(F&& f, std::size_t count, std::vector<std::uint64_t>& samples) {
  samples.resize(count);
  const std::uint64_t overhead = timer_overhead_ticks();
  for (std::size_t k = 0; k < count; ++k) {
    const std::uint64_t a = tsc_begin();
    f();
    const std::uint64_t b = tsc_end();
    const std::uint64_t dt = b - a;
    samples[k] = dt > overhead ? dt - overhead : 0;
  }
  return tail_stats(samples);
}

}  // namespace hurdle_bench
