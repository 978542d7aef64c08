// SPDX-License-Identifier: MIT
/// @file
/// learn-two: two start distances half a stride apart, alternating in blocks of 10 trials (Figs. 5.25-5.26).
#include <string>
#include <vector>

#include "scenarios/scenarios.hpp"
#include "scenarios/trial_plan.hpp"

namespace quadruped {

/// learn-two (Figs. 5.25-5.26): d1 and d2 = d1 + L/2 alternate every 10 trials, four blocks.
Outcome run_learn_two(const Options& o, std::ostream& out, std::ostream& err) {
  Options opt = o;
  opt.trials = 4 * kBlock;
  const auto distance = [&o](int k, double L) { return start_distance(o, L) + ((k / kBlock) % 2 == 1 ? 0.5 * L : 0.0); };
  Outcome r = run_plan(opt, Plan{"learn-two", true, distance}, out, err);
  const auto b = block_signals(r, kBlock);
  // Figs. 5.25-5.26: d1 not forgotten while d2 is learned (block 3 quiet),
  // and d2 learned in the end, possibly over more than one period (5.26:
  // shared cells); here: no signal in the last 5 trials.
  int tail = 0;
  for (std::size_t k = r.trials.size() >= 5 ? r.trials.size() - 5 : 0; k < r.trials.size(); ++k)
    tail += r.trials[k].learning_signals;
  const bool ok = b.size() == 4 && b[2] == 0 && tail == 0;
  rejudge(r, ok,
          std::string("VERDICT: ") + (ok ? "both start distances learned, d1 not forgotten" : "not reproduced") +
              " (learning signals per block of 10, d1 d2 d1 d2: " + comma_list(b) + "; " + std::to_string(tail) +
              " in the last 5 trials; L = " + fmt("%.4f", r.stride_length) + " m)",
          {{"block_trials", kBlock},
           {"block_signals", b},
           {"learning_signals_last5", tail},
           {"second_distance_offset_L", 0.5}});
  return r;
}

}  // namespace quadruped
