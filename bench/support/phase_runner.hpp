// SPDX-License-Identifier: MIT
/// @file
/// One detection stage fed from a record pool, timed n updates at a time, and
/// the quantile used to summarise paired chunk ratios (bench/README.md, "Method").
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "records.hpp"
#include "timing.hpp"

namespace hurdle_bench {

/// `Impl` is any DetectionStage (this tree's or a revision's), `Shape` its GridShape.
template <class Impl, class Shape>
struct PhaseRunner {
  Impl stage;
  const PhaseRecords& pool;
  Index k = 0;

  PhaseRunner(const Shape& shape, const PhaseRecords& records)
      : stage(shape, typename Impl::Params{}), pool(records) {}

  void updates(Index n) {
    for (Index s = 0; s < n; ++s) {
      auto status = stage.update(pool.phase(k), pool.inputs.col(k), pool.ranges.col(k));
      asm volatile("" : : "r"(&status) : "memory");  // keep the result, as benchmark::DoNotOptimize
      if (++k == pool.size()) k = 0;
    }
  }

  /// TSC ticks of n updates.
  std::uint64_t timed(Index n) {
    const std::uint64_t t0 = tsc_begin();
    updates(n);
    return tsc_end() - t0;
  }
};

/// The q-quantile (0 <= q <= 1, lower element) of v; 0 for an empty v.
inline double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

}  // namespace hurdle_bench
