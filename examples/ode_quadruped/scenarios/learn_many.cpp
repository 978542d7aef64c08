// SPDX-License-Identifier: MIT
/// @file
/// learn-many: start distances drawn from N positions over one stride length (Figs. 5.28-5.29).
#include <algorithm>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "scenarios/scenarios.hpp"
#include "scenarios/trial_plan.hpp"

namespace quadruped {

/// learn-many (Figs. 5.28-5.29): start distances drawn from N evenly spaced
/// positions st + L (1 + k / N), k < N, in [st + L, st + 2L).
Outcome run_learn_many(const Options& o, std::ostream& out, std::ostream& err) {
  // The CLI refuses these already; a caller that builds Options gets the same answer.
  if (o.aps < 1) throw std::invalid_argument("learn-many: aps must be >= 1 (got " + std::to_string(o.aps) + ")");
  if (o.trials < 1) throw std::invalid_argument("learn-many: trials must be >= 1 (got " + std::to_string(o.trials) + ")");
  Options opt = o;
  const int n = o.aps;
  opt.quiet_last = 50;
  std::vector<int> pick(static_cast<std::size_t>(opt.trials));
  std::mt19937_64 rng(o.seed * 7919 + 17);
  std::uniform_int_distribution<int> u(0, n - 1);
  for (int& p : pick) p = u(rng);
  const auto distance = [&o, &pick, n](int k, double L) {
    return start_distance(o, L) + L * (1.0 + static_cast<double>(pick[static_cast<std::size_t>(k)]) / n);
  };
  Outcome r = run_plan(opt, Plan{"learn-many", true, distance}, out, err);
  const auto b = block_signals(r, kBlock);
  int last50 = 0, last = 0;
  const int done = static_cast<int>(r.trials.size());
  const int window = std::min(50, (opt.trials + 1) / 2);  // the rule of every trial scenario (--help)
  for (int k = 0; k < done; ++k) {
    if (k >= done - window) last50 += r.trials[k].learning_signals;
    if (r.trials[k].learning_signals > 0) last = k + 1;
  }
  std::vector<int> per_ap(static_cast<std::size_t>(n), 0), per_ap_last50(static_cast<std::size_t>(n), 0);
  for (int k = 0; k < done; ++k) {
    per_ap[pick[k]] += r.trials[k].learning_signals;
    if (k >= done - window) per_ap_last50[pick[k]] += r.trials[k].learning_signals;
  }
  const bool ok = done == opt.trials && last50 == 0;
  rejudge(r, ok,
          std::string("VERDICT: ") + (ok ? "learned" : "not learned") + " " + std::to_string(n) +
              " activation patterns (" + std::to_string(last50) + " learning signals in the last " +
              std::to_string(window) + " of " +
              std::to_string(done) + " trials, the last in trial " + std::to_string(last) + "; per block of 10: " +
              comma_list(b) + ")",
          {{"aps", n},
           {"ap_of_trial", pick},
           {"block_trials", kBlock},
           {"block_signals", b},
           {"learning_signals_last50", last50},
           {"signals_per_ap", per_ap},
           {"signals_per_ap_last50", per_ap_last50},
           {"last_signal_trial", last}});
  return r;
}

}  // namespace quadruped
