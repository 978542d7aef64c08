// SPDX-License-Identifier: MIT
/// @file
/// A revision against the working tree, in one process: the revision's headers
/// (namespace hurdle_before, made by bench/revision/pair.sh) and the tree's
/// (namespace hurdle) updated in alternating chunks, each chunk timed, the
/// ratio taken chunk pair by chunk pair (bench/README.md, "Method").
///
/// Phase: DetectionStage::update, chunks of 4 strides; tick: Controller::tick,
/// chunks of one stride (1000 ticks). Usage: pair [filter] [pairs].
#include <hurdle/controller.hpp>
#include <hurdle/detection.hpp>
#include <hurdle/novelty/confidence_gain.hpp>
#include <hurdle/novelty/gaussian_gain.hpp>
#include <hurdle/predict/lms.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/nlms.hpp>
#include <hurdle/predict/rate.hpp>
#include <hurdle/predict/rls.hpp>

#include <hurdle_before/controller.hpp>
#include <hurdle_before/detection.hpp>
#include <hurdle_before/novelty/confidence_gain.hpp>
#include <hurdle_before/novelty/gaussian_gain.hpp>
#include <hurdle_before/predict/lms.hpp>
#include <hurdle_before/predict/newton.hpp>
#include <hurdle_before/predict/nlms.hpp>
#include <hurdle_before/predict/rate.hpp>
#include <hurdle_before/predict/rls.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "../support/phase_runner.hpp"
#include "../support/records.hpp"
#include "../support/timing.hpp"

using namespace hurdle_bench;

static int g_pairs = 2000;


template <class A, class B>
void report(const char* name, A& a, B& b, Index chunk) {
  const double scale = ns_per_tick() / static_cast<double>(chunk);
  std::vector<double> na, nb, r;
  bool swap = false;
  for (int p = 0; p < g_pairs; ++p) {
    std::uint64_t ta, tb;
    if (swap) {
      tb = b.timed(chunk);
      ta = a.timed(chunk);
    } else {
      ta = a.timed(chunk);
      tb = b.timed(chunk);
    }
    swap = !swap;
    na.push_back(ta * scale);
    nb.push_back(tb * scale);
    r.push_back(double(tb) / double(ta));
  }
  std::printf("%-44s before %8.1f ns  now %8.1f ns  ratio %.3f [%.3f, %.3f]\n", name, quantile(na, 0.5),
              quantile(nb, 0.5), quantile(r, 0.5), quantile(r, 0.25), quantile(r, 0.75));
  std::fflush(stdout);
}

template <class Old, class New>
void phase_pair(const char* name, const BenchSize& size) {
  const hurdle::GridShape s = size.shape;
  const hurdle_before::GridShape so{s.sensors, s.phases, s.features};
  const PhaseRecords pool(s, kPoolStrides);
  PhaseRunner<Old, hurdle_before::GridShape> a(so, pool);
  PhaseRunner<New, hurdle::GridShape> b(s, pool);
  a.updates(kWarmupStrides * s.phases);
  b.updates(kWarmupStrides * s.phases);
  report((std::string("phase/") + name + "/" + size.name).c_str(), a, b, 4 * s.phases);
}

constexpr Index kTicksPerStride = 1000;

template <class Ctl, class In, class Sh>
struct TickRunner {
  Ctl controller;
  const TickSamples& samples;
  hurdle::Vector targets = hurdle::Vector::Zero(Ctl::kJointCount);
  Index k = 0;
  static typename Ctl::Params params(const Sh& shape) {
    typename Ctl::Params p;
    p.shape = shape;
    return p;
  }
  TickRunner(const Sh& shape, const TickSamples& s) : controller(params(shape)), samples(s) {
    for (Index t = 0; t < 60 * kTicksPerStride; ++t) tick();
  }
  void tick() noexcept {
    In in;
    in.dt = 1e-3;
    const Index stride = k / kTicksPerStride;
    if (stride % 4 == 2) in.obstacle_distance = 0.3 * (1.0 - static_cast<double>(k % kTicksPerStride) / kTicksPerStride);
    auto r = controller.tick(samples.features.col(k), samples.ranges.col(k), in, targets);
    asm volatile("" : : "r"(&r) : "memory");
    if (++k == samples.size()) k = 0;
  }
  std::uint64_t timed(Index n) {
    const std::uint64_t t0 = tsc_begin();
    for (Index i = 0; i < n; ++i) tick();
    return tsc_end() - t0;
  }
};

template <class Old, class New>
void tick_pair(const char* name, const BenchSize& size) {
  const hurdle::GridShape s = size.shape;
  const hurdle_before::GridShape so{s.sensors, s.phases, s.features};
  const TickSamples samples(s, 8, kTicksPerStride);
  TickRunner<Old, hurdle_before::TickInput, hurdle_before::GridShape> a(so, samples);
  TickRunner<New, hurdle::TickInput, hurdle::GridShape> b(s, samples);
  const int saved = g_pairs;
  g_pairs = std::max(50, g_pairs / 10);
  report((std::string("tick/") + name + "/" + size.name).c_str(), a, b, kTicksPerStride);
  g_pairs = saved;
}

int main(int argc, char** argv) {
  const char* filter = argc > 1 ? argv[1] : "";
  if (argc > 2) g_pairs = std::atoi(argv[2]);
  for (const BenchSize& size : kBenchSizes) {
    auto want = [&](const char* n) { return std::strstr(n, filter) != nullptr; };
    namespace o = hurdle_before;
    namespace n = hurdle;
    if (want("phase/Lms")) phase_pair<o::DetectionStage<o::Lms, o::ConfidenceRate, o::GaussianGain>, n::DetectionStage<n::Lms, n::ConfidenceRate, n::GaussianGain>>("Lms/ConfidenceRate/GaussianGain", size);
    if (want("phase/Nlms")) phase_pair<o::DetectionStage<o::Nlms, o::ConfidenceRate, o::GaussianGain>, n::DetectionStage<n::Nlms, n::ConfidenceRate, n::GaussianGain>>("Nlms/ConfidenceRate/GaussianGain", size);
    if (want("phase/Newton")) phase_pair<o::DetectionStage<o::Newton, o::ConfidenceRate, o::GaussianGain>, n::DetectionStage<n::Newton, n::ConfidenceRate, n::GaussianGain>>("Newton/ConfidenceRate/GaussianGain", size);
    if (want("phase/Rls")) phase_pair<o::DetectionStage<o::Rls, o::ConfidenceRate, o::GaussianGain>, n::DetectionStage<n::Rls, n::ConfidenceRate, n::GaussianGain>>("Rls/ConfidenceRate/GaussianGain", size);
    if (want("phase/LmsCG")) phase_pair<o::DetectionStage<o::Lms, o::ConfidenceRate, o::ConfidenceGain>, n::DetectionStage<n::Lms, n::ConfidenceRate, n::ConfidenceGain>>("LmsCG/ConfidenceRate/ConfidenceGain", size);
    if (want("tick/Lms")) tick_pair<o::Controller<>, n::Controller<>>("Lms", size);
    if (want("tick/Newton")) tick_pair<o::Controller<o::Newton>, n::Controller<n::Newton>>("Newton", size);
    if (want("tick/Nlms")) tick_pair<o::Controller<o::Nlms>, n::Controller<n::Nlms>>("Nlms", size);
    if (want("tick/Rls")) tick_pair<o::Controller<o::Rls>, n::Controller<n::Rls>>("Rls", size);
  }
}
