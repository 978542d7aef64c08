// SPDX-License-Identifier: MIT
/// @file
/// gait-switch: walk, slow walk, trot, walk; strides until each forward model readapts.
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

constexpr double kReadaptedLevel = 0.025;  ///< stride-mean |d| counted as readapted

}  // namespace

/// gait-switch (Figs. 5.7, 5.10, 5.12, 5.14): no obstacles; walk, slow walk,
/// trot, walk, 30 strides each (the first 30 are the warm-up walk).
Outcome run_gait_switch(const Options& o, std::ostream& out, std::ostream& err) {
  StreamPlan plan;
  plan.name = "gait-switch";
  plan.strides = 120;
  plan.gait = [](int k) -> const char* {
    if (k == 30) return "slow-walk";
    if (k == 60) return "trot";
    if (k == 90) return "walk";
    return nullptr;
  };
  const hurdle::GridShape shape{o.range.count, o.learner.phases, o.learner.features};
  auto stages = predictor_stages(shape, o.learner);
  const StreamRun run = run_stream(o, plan, stages, err);
  std::vector<std::vector<double>> e;
  for (const auto& recs : run.records) e.push_back(stride_errors(recs, plan.strides));
  nlohmann::json j = run_json(o, plan.name, run);
  j["switches"] = nlohmann::json::array();
  std::vector<double> level;
  for (std::size_t s = 0; s < run.switches.size(); ++s) {
    const int from = run.switches[s].first;
    const int to = s + 1 < run.switches.size() ? run.switches[s + 1].first : plan.strides;
    // One yardstick for every stage and switch: 2.5 % of range, about twice
    // the walk's stride-mean error of LMS (0.012; Newton and RLS reach 0.004).
    (void)to;
    level.push_back(kReadaptedLevel);
    j["switches"].push_back({{"stride", from}, {"gait", run.switches[s].second}, {"readapted_level", level.back()}});
  }
  j["configs"] = nlohmann::json::array();
  out << "config                readapt strides per switch (slow-walk, trot, walk)   peak error   end error\n";
  bool ok = !run.fell && run.switches.size() == 3;
  std::ostringstream summary;
  for (std::size_t k = 0; k < e.size(); ++k) {
    nlohmann::json rs = nlohmann::json::array(), peaks = nlohmann::json::array(), ends = nlohmann::json::array();
    std::string line;
    int worst = 0;
    for (std::size_t s = 0; s < run.switches.size(); ++s) {
      const int from = run.switches[s].first;
      const int to = s + 1 < run.switches.size() ? run.switches[s + 1].first : plan.strides;
      // Strides after the switch until the mean of three consecutive strides
      // is first back under the level (sporadic later spikes, e.g. a stumble
      // in the trot, do not undo it; they show in stride_error.png).
      int readapt = -1;
      for (int t = from; t + 3 <= to; ++t) {
        if (mean_over(e[k], t, t + 3) <= level[s]) {
          readapt = t - from;
          break;
        }
      }
      double peak = 0;
      for (int t = from; t < to; ++t) peak = std::max(peak, std::isfinite(e[k][t]) ? e[k][t] : 0.0);
      rs.push_back(readapt >= 0 ? nlohmann::json(readapt) : nlohmann::json(nullptr));
      peaks.push_back(peak);
      ends.push_back(json_number(mean_over(e[k], to - 10, to)));
      line += readapt >= 0 ? std::to_string(readapt) : std::string(">") + std::to_string(to - from - 1);
      line += s + 1 < run.switches.size() ? ", " : "";
      worst = readapt < 0 ? 1000 : std::max(worst, readapt);
    }
    char buf[200];
    std::snprintf(buf, sizeof buf, "%-20s  %-52s  %9.4f  %9.4f\n", run.names[k].c_str(), line.c_str(),
                  peaks.empty() ? 0.0 : peaks[0].get<double>(), mean_over(e[k], plan.strides - 10, plan.strides));
    out << buf;
    if (stages[k]->schedule == "confidence" && stages[k]->predictor == "lms" && worst > 12) ok = false;
    summary << (summary.str().empty() ? "" : "; ") << run.names[k] << " " << line;
    j["configs"].push_back({{"name", run.names[k]},
                            {"predictor", stages[k]->predictor},
                            {"schedule", stages[k]->schedule},
                            {"readapt_strides", rs},
                            {"peak_error", peaks},
                            {"end_error", ends}});
  }
  Outcome r;
  r.success = ok;
  r.stride_length = run.L;
  r.timing = run.timing;
  r.verdict = std::string("VERDICT: ") +
              (ok ? "LMS with the confidence rate readapts within 12 strides" : "not reproduced (dissertation: 12)") +
              " (strides to readapt per switch: " + summary.str() + ")";
  j["verdict"] = r.verdict;
  r.json = j.dump(2);
  return r;
}

}  // namespace quadruped
