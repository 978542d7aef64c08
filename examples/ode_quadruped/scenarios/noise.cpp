// SPDX-License-Identifier: MIT
/// @file
/// noise: 10 % range noise and a gait change; how fast each gain rule silences it (Figs. 5.15-5.16).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "scenarios/scenarios.hpp"
#include "scenarios/stream_run.hpp"

namespace quadruped {

/// noise (Figs. 5.15-5.16): range noise 10 % on every table row, obstacles
/// approached (and removed before contact), walk -> trot at stride 70, the
/// dissertation's.
Outcome run_noise(const Options& o, std::ostream& out, std::ostream& err) {
  Options opt = o;
  // "10 % for each entry instead of 1 %": every row's noise raised to at least 10 %.
  for (std::size_t k = 1; k < opt.range.lookup.noise.size(); ++k)
    opt.range.lookup.noise[k] = std::max(opt.range.lookup.noise[k], 0.1);
  StreamPlan plan;
  plan.name = "noise";
  const int change = 70;
  plan.strides = 160;
  plan.gait = [change](int k) -> const char* { return k == change ? "trot" : nullptr; };
  plan.approach = [](int k) { return k >= 32 && (k - 32) % 10 == 0 && k < 155; };
  const hurdle::GridShape shape{o.range.count, o.learner.phases, o.learner.features};
  // Both signs pass the novelty layer, as in Eq. 3.21: with the example's
  // nearer-only polarity the trot's errors, mostly farther than expected,
  // never reach the gain rules (measured: 2 false detections each).
  LearnerSettings ls = o.learner;
  ls.nearer_only = false;
  auto stages = gain_stages(shape, ls);
  const StreamRun run = run_stream(opt, plan, stages, err);
  nlohmann::json j = run_json(o, plan.name, run);
  j["gait_change_stride"] = change;
  j["polarity"] = "both";
  j["noise_rows"] = opt.range.lookup.noise;
  j["approaches"] = run.approaches;
  j["configs"] = nlohmann::json::array();
  out << "gain rule         false detections before / after the change (30 strides)   obstacle cells detected before / "
         "after\n";
  std::vector<int> false_after;
  for (std::size_t k = 0; k < run.records.size(); ++k) {
    const ObstacleStats before = obstacle_stats(run.records[k], change - 30, change);
    const ObstacleStats after = obstacle_stats(run.records[k], change, change + 30);
    const ObstacleStats rest = obstacle_stats(run.records[k], change + 30, plan.strides);
    char buf[200];
    std::snprintf(buf, sizeof buf, "%-16s  %6d / %-6d (then %d in strides %d-%d)   %d/%d / %d/%d\n",
                  stages[k]->gain.c_str(), before.false_detections, after.false_detections, rest.false_detections,
                  change + 30, plan.strides, before.detected, before.cells, after.detected, after.cells);
    out << buf;
    false_after.push_back(after.false_detections);
    j["configs"].push_back({{"name", run.names[k]},
                            {"gain", stages[k]->gain},
                            {"false_detections_before_change", before.false_detections},
                            {"false_detections_after_change", after.false_detections},
                            {"false_detections_later", rest.false_detections},
                            {"obstacle_cells_before", before.cells},
                            {"obstacle_cells_detected_before", before.detected},
                            {"obstacle_cells_after", after.cells},
                            {"obstacle_cells_detected_after", after.detected}});
  }
  Outcome r;
  r.success = !run.fell && false_after.size() == 2 && false_after[0] < false_after[1];
  r.stride_length = run.L;
  r.timing = run.timing;
  r.verdict = std::string("VERDICT: ") +
              (r.success ? "the Gaussian gain silences the gait change faster than the confidence gain"
                         : "not reproduced") +
              " (false detections in the 30 strides after walk -> trot: gaussian " +
              std::to_string(false_after.empty() ? -1 : false_after[0]) + ", confidence " +
              std::to_string(false_after.size() < 2 ? -1 : false_after[1]) + ")";
  j["verdict"] = r.verdict;
  r.json = j.dump(2);
  return r;
}

}  // namespace quadruped
