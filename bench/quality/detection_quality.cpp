// SPDX-License-Identifier: MIT
/// @file
/// Detection quality with ground truth (bench/README.md, "Detection quality"):
/// synthetic strides whose obstacle cells are known, for every predictor x
/// rate + gain pair DetectionStage accepts, at several range-noise levels and
/// across a gait switch. Not a timing: it prints a table and writes the ROC points that
/// bench/quality/plot_roc.py draws.
///
/// The world, unlike the tests' sinusoids (tests/support/synthetic_stride.hpp)
/// and the timing records (support/records.hpp): each leg's hip moves linearly
/// back in stance and returns in a quick swing (a sawtooth set by the duty
/// factor), the body dips at each lift-off, and each stride has its own
/// amplitude, which the features carry and the ranges follow.
#include <hurdle/hurdle.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

using hurdle::DetectionStage;
using hurdle::DetectionStatus;
using hurdle::GridShape;
using hurdle::Index;
using hurdle::Scalar;
using hurdle::Vector;

constexpr GridShape kShape{10, 16, 8};  // the Bioloid's grid: 10 rays, 16 phases, 4 hips + 4 touches
constexpr int kWarmupStrides = 200;     // clean, first gait
constexpr int kSteadyStrides = 400;     // obstacles, first gait
constexpr int kAfterSwitchStrides = 200;  // obstacles, second gait
constexpr int kSwitchWindow = 30;         // strides after the switch whose false detections are counted apart
constexpr double kObstacleShare = 0.25;   // strides with an obstacle
constexpr std::array<double, 6> kDepths{0.05, 0.1, 0.2, 0.3, 0.4, 0.6};  // drop of the normalised range
// Relative noise of a phase record's range (the stage's input, after the raw
// layer's averaging; Table 4.2's per-reading noise averages down over a phase).
constexpr std::array<double, 4> kNoise{0.0, 0.02, 0.05, 0.10};

struct Gait {
  double duty;
  std::array<double, 4> offset;  // leg phase offsets, fractions of a stride
};
constexpr Gait kWalk{0.75, {0.0, 0.5, 0.75, 0.25}};
constexpr Gait kTrot{0.55, {0.0, 0.5, 0.5, 0.0}};

double frac(double x) { return x - std::floor(x); }

/// Hip of one leg at leg phase p: from +1 to -1 through stance, back in swing.
double hip(double p, double duty) { return p < duty ? 1.0 - 2.0 * p / duty : -1.0 + 2.0 * (p - duty) / (1.0 - duty); }

/// The body's dip: each leg's lift-off sinks the body for a tenth of a stride.
double dip(const Gait& g, double phi) {
  double s = 0;
  for (double o : g.offset) {
    const double since = frac(phi + o - g.duty);  // time since this leg lifted off
    if (since < 0.1) s += std::sin(M_PI * since / 0.1);
  }
  return s;
}

struct Record {
  Vector u = Vector::Zero(kShape.features + 1);
  Vector y = Vector::Zero(kShape.sensors);
  std::vector<char> obstacle = std::vector<char>(static_cast<std::size_t>(kShape.sensors), 0);
  double depth = 0;
};

/// Phase j of a stride with amplitude a; the obstacle, if any, is seen by
/// ray i in phase (j0 + i / 2) mod n_p.
void make_record(const Gait& g, Index j, double a, int j0, double depth, double noise, std::mt19937_64& rng,
                 Record& r) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double phi = (static_cast<double>(j) + 0.5) / static_cast<double>(kShape.phases);
  r.u(0) = 1.0;
  for (int leg = 0; leg < 4; ++leg) {
    const double p = frac(phi + g.offset[static_cast<std::size_t>(leg)]);
    r.u(1 + leg) = 0.5 + 0.4 * a * hip(p, g.duty) + 0.005 * gauss(rng);
    r.u(5 + leg) = p < g.duty ? 1.0 : 0.0;
  }
  const double body = 0.04 * a * dip(g, phi) + 0.03 * (a - 1.0);  // a longer stride also lifts the body
  r.depth = depth;
  for (Index i = 0; i < kShape.sensors; ++i) {
    const double base = 0.35 + 0.5 * static_cast<double>(i) / static_cast<double>(kShape.sensors - 1);
    double y = base - body * (1.0 + 0.1 * static_cast<double>(i));
    const bool hit = j0 >= 0 && (j0 + i / 2) % kShape.phases == j;
    r.obstacle[static_cast<std::size_t>(i)] = hit;
    if (hit) y -= depth;
    y *= 1.0 + noise * gauss(rng);
    r.y(i) = std::clamp(y, 0.0, 1.0);
  }
}

/// Thresholds of the ROC sweep, log-spaced.
std::vector<double> thresholds() {
  std::vector<double> t;
  for (int k = 0; k <= 80; ++k) t.push_back(std::pow(10.0, -3.0 + 3.0 * k / 80.0));
  return t;
}

struct Score {
  double s;  // g d with the gains before the update (Eq. 3.21's argument)
  int depth_index;  // -1 for a clean cell
};

struct Result {
  std::string name;
  double noise = 0;
  std::array<long, kDepths.size()> hits{}, cells{};
  long false_steady = 0, clean_steady = 0, false_switch = 0, clean_switch = 0;
  std::vector<int> readapt;  // strides to readapt, per seed
  std::vector<Score> scores;  // steady state, for the ROC
};

template <class Stage>
void run(const char* name, double noise, int seeds, Result& res) {
  res.name = name;
  res.noise = noise;
  const typename Stage::Params params{};  // the library's defaults: th 0.15, both polarities
  for (int seed = 1; seed <= seeds; ++seed) {
    Stage stage(kShape, params);
    std::mt19937_64 rng(static_cast<std::uint64_t>(seed) * 7919u + static_cast<std::uint64_t>(noise * 1000));
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::normal_distribution<double> gauss(0.0, 1.0);
    Record r;
    std::vector<double> rms;
    const int strides = kWarmupStrides + kSteadyStrides + kAfterSwitchStrides;
    for (int s = 0; s < strides; ++s) {
      const bool switched = s >= kWarmupStrides + kSteadyStrides;
      // As a controller's set_gait tells its stage (docs/learning.md §24).
      if (s == kWarmupStrides + kSteadyStrides) stage.gait_changed();
      const Gait& g = switched ? kTrot : kWalk;
      const double a = 1.0 + 0.05 * gauss(rng);
      int j0 = -1;
      int depth_index = -1;
      if (s >= kWarmupStrides && uni(rng) < kObstacleShare) {
        j0 = static_cast<int>(uni(rng) * kShape.phases);
        depth_index = static_cast<int>(uni(rng) * kDepths.size());
      }
      double sq = 0;
      long n_clean = 0;
      for (Index j = 0; j < kShape.phases; ++j) {
        make_record(g, j, a, j0, depth_index >= 0 ? kDepths[static_cast<std::size_t>(depth_index)] : 0.0, noise, rng, r);
        const Vector g_before = stage.gains().segment(j * kShape.sensors, kShape.sensors);
        if (stage.update(j, r.u, r.y) != DetectionStatus::ok) {
          std::fprintf(stderr, "detection_quality: %s refused a phase\n", name);
          std::exit(1);
        }
        const auto o = stage.phase_detections(j);
        for (Index i = 0; i < kShape.sensors; ++i) {
          const Index c = j * kShape.sensors + i;
          const double d = stage.errors()(c);
          const bool hit = r.obstacle[static_cast<std::size_t>(i)];
          if (!hit) {
            sq += d * d;
            ++n_clean;
          }
          if (s < kWarmupStrides) continue;
          if (hit) {
            res.cells[static_cast<std::size_t>(depth_index)] += 1;
            res.hits[static_cast<std::size_t>(depth_index)] += o(i) < 0 ? 1 : 0;
          } else if (!switched) {
            res.clean_steady += 1;
            res.false_steady += o(i) != 0 ? 1 : 0;
          } else if (s < kWarmupStrides + kSteadyStrides + kSwitchWindow) {
            res.clean_switch += 1;
            res.false_switch += o(i) != 0 ? 1 : 0;
          }
          if (!switched) res.scores.push_back({g_before(i) * d, hit ? depth_index : -1});
        }
      }
      rms.push_back(std::sqrt(sq / static_cast<double>(std::max<long>(n_clean, 1))));
    }
    // Readapted: the clean cells' RMS error is back within 1.5x (+0.005) of
    // the new gait's settled level (the median of its last 100 strides) for
    // 3 strides in a row.
    std::vector<double> tail(rms.end() - 100, rms.end());
    std::nth_element(tail.begin(), tail.begin() + 50, tail.end());
    const double settled = 1.5 * tail[50] + 0.005;
    const int first = kWarmupStrides + kSteadyStrides;
    int k = 0;
    for (; first + k + 2 < static_cast<int>(rms.size()); ++k) {
      if (rms[static_cast<std::size_t>(first + k)] <= settled && rms[static_cast<std::size_t>(first + k + 1)] <= settled &&
          rms[static_cast<std::size_t>(first + k + 2)] <= settled)
        break;
    }
    res.readapt.push_back(k);
  }
}

/// ROC over the threshold: an obstacle cell of depth >= 0.4 found (g d < -th)
/// against a clean cell flagged (|g d| > th, both polarities).
struct Roc {
  std::vector<double> th, tpr, fpr;
  double auc = 0;
};

Roc roc(const Result& r) {
  Roc out;
  long pos = 0, neg = 0;
  for (const Score& s : r.scores) {
    if (s.depth_index < 0) ++neg;
    else if (kDepths[static_cast<std::size_t>(s.depth_index)] >= 0.4) ++pos;
  }
  for (double t : thresholds()) {
    long tp = 0, fp = 0;
    for (const Score& s : r.scores) {
      if (s.depth_index < 0) fp += std::abs(s.s) > t ? 1 : 0;
      else if (kDepths[static_cast<std::size_t>(s.depth_index)] >= 0.4) tp += s.s < -t ? 1 : 0;
    }
    out.th.push_back(t);
    out.tpr.push_back(pos ? static_cast<double>(tp) / static_cast<double>(pos) : 0.0);
    out.fpr.push_back(neg ? static_cast<double>(fp) / static_cast<double>(neg) : 0.0);
  }
  // Trapezoids over FPR, from (0, 0) past the largest threshold to (1, 1).
  std::vector<std::pair<double, double>> pts{{0.0, 0.0}, {1.0, 1.0}};
  for (std::size_t k = 0; k < out.th.size(); ++k) pts.emplace_back(out.fpr[k], out.tpr[k]);
  std::sort(pts.begin(), pts.end());
  for (std::size_t k = 1; k < pts.size(); ++k)
    out.auc += (pts[k].first - pts[k - 1].first) * 0.5 * (pts[k].second + pts[k - 1].second);
  return out;
}

template <class P, class R, class G>
void combination(int seeds, std::vector<Result>& results) {
  const std::string name = std::string(P::name) + "/" + R::name + "/" + G::name;
  for (double noise : kNoise) {
    results.emplace_back();
    run<DetectionStage<P, R, G>>(name.c_str(), noise, seeds, results.back());
  }
}

/// The rate + gain pairs DetectionStage accepts (ConfidenceGain needs a confidence).
template <class P>
void predictor_rows(int seeds, std::vector<Result>& results) {
  combination<P, hurdle::ConfidenceRate, hurdle::GaussianGain>(seeds, results);
  combination<P, hurdle::ConstantRate, hurdle::GaussianGain>(seeds, results);
  combination<P, hurdle::ConfidenceRate, hurdle::ConfidenceGain>(seeds, results);
}

}  // namespace

int main(int argc, char** argv) {
  int seeds = 5;
  std::string roc_file = "detection_quality_roc.csv";
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: hurdle_detection_quality [--seeds N] [--roc FILE]\n"
          "Detection quality of every predictor x rate x gain on synthetic strides with known obstacle\n"
          "cells (bench/README.md). Prints a Markdown table; writes the ROC points to FILE\n"
          "(default detection_quality_roc.csv) for bench/quality/plot_roc.py.\n");
      return 0;
    }
    if ((a == "--seeds" || a == "--roc") && k + 1 >= argc) {
      std::fprintf(stderr, "hurdle_detection_quality: %s needs a value (see --help)\n", a.c_str());
      return 2;
    }
    if (a == "--seeds") {
      seeds = std::atoi(argv[++k]);
      if (seeds < 1 || seeds > 1000) {
        std::fprintf(stderr, "hurdle_detection_quality: --seeds must be in [1, 1000] (got %s)\n", argv[k]);
        return 2;
      }
    } else if (a == "--roc") {
      roc_file = argv[++k];
    } else {
      std::fprintf(stderr, "hurdle_detection_quality: unknown argument '%s' (see --help)\n", a.c_str());
      return 2;
    }
  }
  std::ofstream roc_out(roc_file);  // opened before the run, so a bad path fails at once
  if (!roc_out) {
    std::fprintf(stderr, "hurdle_detection_quality: cannot write '%s'\n", roc_file.c_str());
    return 2;
  }
  using namespace hurdle;
  std::vector<Result> results;
  predictor_rows<Lms>(seeds, results);
  predictor_rows<Nlms>(seeds, results);
  predictor_rows<Newton>(seeds, results);
  predictor_rows<Rls>(seeds, results);

  roc_out << "combination,noise,threshold,tpr,fpr,auc\n";
  std::printf("| combination | noise | detected, depth");
  for (double d : kDepths) std::printf(" %.2g", d);
  std::printf(" | false /1000 steady | false /1000 after switch | strides to readapt (median, max) | AUC |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- |\n");
  for (const Result& r : results) {
    const Roc c = roc(r);
    for (std::size_t k = 0; k < c.th.size(); ++k)
      roc_out << r.name << ',' << r.noise << ',' << c.th[k] << ',' << c.tpr[k] << ',' << c.fpr[k] << ',' << c.auc << '\n';
    std::printf("| %s | %.0f %% |", r.name.c_str(), 100 * r.noise);
    for (std::size_t k = 0; k < kDepths.size(); ++k)
      std::printf(" %.0f%%", r.cells[k] ? 100.0 * static_cast<double>(r.hits[k]) / static_cast<double>(r.cells[k]) : 0.0);
    std::vector<int> ra = r.readapt;
    std::sort(ra.begin(), ra.end());
    std::printf(" | %.1f | %.1f | %d, %d | %.3f |\n",
                1000.0 * static_cast<double>(r.false_steady) / static_cast<double>(std::max<long>(r.clean_steady, 1)),
                1000.0 * static_cast<double>(r.false_switch) / static_cast<double>(std::max<long>(r.clean_switch, 1)),
                ra[ra.size() / 2], ra.back(), c.auc);
  }
  std::printf("\n%d seeds per row; %d warm-up, %d steady and %d post-switch strides (walk, duty %.2f -> trot, %.2f); "
              "an obstacle in %.0f %% of strides after the warm-up; library defaults (th 0.15, both polarities). "
              "ROC points: %s\n",
              seeds, kWarmupStrides, kSteadyStrides, kAfterSwitchStrides, kWalk.duty, kTrot.duty,
              100 * kObstacleShare, roc_file.c_str());
  return 0;
}
