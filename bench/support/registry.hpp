// SPDX-License-Identifier: MIT
/// @file
/// Checks that run once before the benchmarks (e.g. that the naive baseline computes
/// what hurdle computes); their results go into the benchmark context.
#pragma once

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace hurdle_bench {

struct StartupCheck {
  std::string name;
  std::function<std::string()> run;  ///< returns a one-line result
};

inline std::vector<StartupCheck>& startup_checks() {
  static std::vector<StartupCheck> checks;
  return checks;
}

}  // namespace hurdle_bench
