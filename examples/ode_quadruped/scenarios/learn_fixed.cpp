// SPDX-License-Identifier: MIT
/// @file
/// learn-fixed: every trial from the same start distance (dissertation Fig. 5.24).
#include "scenarios/scenarios.hpp"
#include "scenarios/trial_plan.hpp"

namespace quadruped {

/// Trial k starts at --distance, whatever k: the activation pattern to learn is one.
Outcome run_learn_fixed(const Options& o, std::ostream& out, std::ostream& err) {
  Plan plan{"learn-fixed", true, [&o](int, double L) { return start_distance(o, L); }};
  return run_plan(o, plan, out, err);
}

}  // namespace quadruped
