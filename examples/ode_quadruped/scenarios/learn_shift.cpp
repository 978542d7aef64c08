// SPDX-License-Identifier: MIT
/// @file
/// learn-shift: the start distance moved by one stride length either way after learning (Fig. 5.27).
#include <string>
#include <vector>

#include "scenarios/scenarios.hpp"
#include "scenarios/trial_plan.hpp"

namespace quadruped {

/// learn-shift (Fig. 5.27): d1, d1 + L, d1 - L, 10 trials each.
Outcome run_learn_shift(const Options& o, std::ostream& out, std::ostream& err) {
  Options opt = o;
  opt.trials = 3 * kBlock;
  const auto distance = [&o](int k, double L) {
    const int b = k / kBlock;
    return start_distance(o, L) + (b == 1 ? L : b == 2 ? -L : 0.0);
  };
  Outcome r = run_plan(opt, Plan{"learn-shift", true, distance}, out, err);
  const auto b = block_signals(r, kBlock);
  const bool ok = b.size() == 3 && b[1] == 0 && b[2] == 0;
  rejudge(r, ok,
          std::string("VERDICT: ") + (ok ? "d1 +- L give the learned activation pattern, nothing new learned"
                                         : "not reproduced") +
              " (learning signals per block of 10, d1, d1 + L, d1 - L: " + comma_list(b) + "; L = " +
              fmt("%.4f", r.stride_length) + " m)",
          {{"block_trials", kBlock}, {"block_signals", b}});
  return r;
}

}  // namespace quadruped
