// SPDX-License-Identifier: MIT
/// @file
/// Trial plans: the start distance of every trial, run by one trial loop and judged.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "quadruped/scenario.hpp"

namespace quadruped {

/// A trial plan: the start distance of every trial and how to judge the run.
/// learn-fixed, reflex-sweep, learn-two, learn-shift and learn-many are plans.
struct Plan {
  std::string name;
  bool learn = true;  ///< false: the learning signals are recorded, not sent (and the verdict says so)
  /// Start distance (m) of trial k, given the measured stride length L (m).
  std::function<double(int k, double L)> distance;
};

/// Runs o.trials trials of `plan` with hurdle's controller, its type picked
/// by --predictor and --gain (learning persists across trials), and judges
/// it: learned = no learning signal and every trial cleared in the last
/// min(quiet_last, ceil(trials / 2)) trials, no fall. Writes the per-trial
/// table to `out`, progress to `err`, --out's CSV logs, --poses, --load and
/// --save. Throws std::invalid_argument for an unknown predictor or gain.
Outcome run_plan(const Options& o, const Plan& plan, std::ostream& out, std::ostream& err);

/// The start distance --distance asks for, m: o.distance in m, or in stride
/// lengths L (m) when o.distance_in_strides.
double start_distance(const Options& o, double L);

/// The plans judged by blocks of trials (learn-two, learn-shift, learn-many)
/// use blocks of this many trials.
constexpr int kBlock = 10;

/// Learning signals of each block of `block` trials.
std::vector<int> block_signals(const Outcome& r, int block);

/// "3, 0, 1": the numbers separated by commas.
std::string comma_list(const std::vector<int>& v);

/// Re-judges a learning run: replaces its verdict and adds `extra`'s keys to
/// its JSON. A run that ended with a fall fails and says so, whatever the
/// plan judged.
void rejudge(Outcome& r, bool success, std::string verdict, const nlohmann::json& extra);

}  // namespace quadruped
