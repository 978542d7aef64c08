// SPDX-License-Identifier: MIT
/// @file
/// detect: obstacles approached and removed before contact; which forward models absorb them (Figs. 5.5-5.14).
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

namespace {

constexpr int kFirstApproach = 35;  ///< stride of the first approach, after the warm-up

}  // namespace

/// detect (Figs. 5.5-5.14): obstacles approached and removed before contact.
Outcome run_detect(const Options& o, std::ostream& out, std::ostream& err) {
  Options opt = o;
  StreamPlan plan;
  plan.name = "detect";
  const int approaches = 8;
  plan.strides = kFirstApproach + 10 * approaches + 5;
  plan.approach = [](int k) { return k >= kFirstApproach && (k - kFirstApproach) % 10 == 0 && k < kFirstApproach + 80; };
  const hurdle::GridShape shape{o.range.count, o.learner.phases, o.learner.features};
  auto stages = predictor_stages(shape, o.learner);
  const StreamRun run = run_stream(opt, plan, stages, err);
  nlohmann::json j = run_json(o, plan.name, run);
  j["approaches"] = run.approaches;
  j["configs"] = nlohmann::json::array();
  char buf[240];
  out << "config                absorbed  spike_d  obstacle_cells  detected  false_det  err_before  err_after\n";
  bool ok = !run.fell;
  std::ostringstream absorbing, clean;
  for (std::size_t k = 0; k < run.records.size(); ++k) {
    const auto& recs = run.records[k];
    const ObstacleStats s = obstacle_stats(recs, kFirstApproach, plan.strides);
    const auto e = stride_errors(recs, plan.strides);
    const double before = mean_over(e, kFirstApproach - 5, kFirstApproach);
    const double after = mean_over(e, plan.strides - 5, plan.strides);
    std::snprintf(buf, sizeof buf, "%-20s  %8.3f  %7.3f  %14d  %8d  %9d  %10.4f  %9.4f\n", run.names[k].c_str(),
                  s.absorbed, s.spike_error, s.cells, s.detected, s.false_detections, before, after);
    out << buf;
    const bool absorbs = s.absorbed > 0.3;
    std::ostringstream& dst = absorbs ? absorbing : clean;
    if (!dst.str().empty()) dst << ", ";
    dst << run.names[k] << " " << fmt("%.2f", s.absorbed);
    if (stages[k]->schedule == "confidence" && absorbs) ok = false;
    j["configs"].push_back({{"name", run.names[k]},
                            {"predictor", stages[k]->predictor},
                            {"schedule", stages[k]->schedule},
                            {"absorbed", s.absorbed},
                            {"absorbed_cells", s.absorbed_cells},
                            {"spike_error", s.spike_error},
                            {"obstacle_cells", s.cells},
                            {"obstacle_cells_detected", s.detected},
                            {"false_detections", s.false_detections},
                            {"error_before", json_number(before)},
                            {"error_after", json_number(after)}});
  }
  Outcome r;
  r.success = ok;
  r.stride_length = run.L;
  r.timing = run.timing;
  r.verdict = std::string("VERDICT: ") + (ok ? "adaptive rates keep obstacles out of the model" : "not reproduced") +
              " (absorbed share of an obstacle error one stride later: absorbing [" + absorbing.str() + "], not [" +
              clean.str() + "]; " + std::to_string(run.approaches) + " approaches)";
  j["verdict"] = r.verdict;
  r.json = j.dump(2);
  return r;
}

}  // namespace quadruped
