// SPDX-License-Identifier: MIT
/// @file
/// The dissertation's chapter-5 experiments as scenarios (issue 5): detect, gait-switch, noise, learn-two, learn-shift, learn-many.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

#include "quadruped/scenario.hpp"

namespace quadruped {

/// Names of the chapter-5 scenarios, in the order --help lists them.
std::vector<std::string> ch5_scenario_names();
/// True if `name` is one of ch5_scenario_names().
bool is_ch5_scenario(const std::string& name);
/// Runs a chapter-5 scenario (scenarios_ch5.cpp).
Outcome run_ch5_scenario(const Options& options, std::ostream& out, std::ostream& err);

/// The trial loop of scenario.cpp (run_trials, learning on) over trials
/// whose start distance is distance(k, L) m, L the measured stride length.
/// Defined in scenario.cpp.
Outcome run_distance_plan(const Options& options, const std::string& name,
                          std::function<double(int k, double L)> distance, std::ostream& out, std::ostream& err);

}  // namespace quadruped
