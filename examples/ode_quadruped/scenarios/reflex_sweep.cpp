// SPDX-License-Identifier: MIT
/// @file
/// reflex-sweep: the reflex alone, without learning, over one stride length of start distances.
#include "scenarios/scenarios.hpp"
#include "scenarios/trial_plan.hpp"

namespace quadruped {

/// reflex-sweep: no learning; trial k starts at d + k L / trials, so the
/// trials cover one stride length of start distances: where the reflex alone
/// clears the obstacle and which touch fails it elsewhere.
Outcome run_reflex_sweep(const Options& o, std::ostream& out, std::ostream& err) {
  const int n = o.trials;
  Plan plan{"reflex-sweep", false, [&o, n](int k, double L) { return start_distance(o, L) + L * k / n; }};
  return run_plan(o, plan, out, err);
}

}  // namespace quadruped
