// SPDX-License-Identifier: MIT
// The chapter-5 behaviour of the detection stage on a synthetic stride
// signal (tests/support/synthetic_stride.hpp): which predictors absorb an
// obstacle spike, which readapt after a gait change within 12 strides, and
// how the two gain rules treat the errors of that change.
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "hurdle/detection.hpp"
#include "hurdle/novelty/confidence_gain.hpp"
#include "hurdle/novelty/gaussian_gain.hpp"
#include "hurdle/predict/lms.hpp"
#include "hurdle/predict/newton.hpp"
#include "hurdle/predict/nlms.hpp"
#include "hurdle/predict/rate.hpp"
#include "hurdle/predict/rls.hpp"
#include "support/catch.hpp"
#include "support/synthetic_stride.hpp"

using namespace hurdle;

namespace {

constexpr Index kStrides = 160;
constexpr Index kFirstSpike = 60;
constexpr Index kSecondSpike = 80;
constexpr Index kChange = 100;

struct Outcome {
  /// Share of a spike taken into the model: the error one stride after the
  /// spike, at the spiked cells, over the spike's own error (sign flipped),
  /// averaged over the spiked cells and both spikes. The second error peak
  /// of Fig. 5.5 is this share of the first.
  Scalar absorbed = 0.0;
  Scalar error_before_change = 0.0;  ///< stride-mean |d| over the 10 strides before the change
  /// Strides after the change until the stride-mean |d| is back under
  /// `readapted_level` for good; -1 if never.
  Index readapt_strides = -1;
  /// Detections (|o| > 0) in the 30 strides after the change, and the
  /// largest number any one cell produced.
  Index detections_after_change = 0;
  Index worst_cell_after_change = 0;
  Index cells_fired_after_change = 0;     ///< cells with at least one detection then
  Index cells_fired_again_after_change = 0;  ///< cells with two or more
  Index spike_detections = 0;  ///< spiked cells detected in the spike strides
};

constexpr Scalar kReadaptedLevel = 0.02;  // 2 % of range: about 4x the noise floor

template <class P, class R, class G>
Outcome run(typename P::Params pp, typename R::Params rp, typename G::Params gp = {}, unsigned seed = 1,
            Scalar noise = 0.01, bool announce_change = false) {
  hurdle_test::SyntheticStride signal;
  signal.spike_strides = {kFirstSpike, kSecondSpike};
  signal.change_stride = kChange;
  signal.seed = seed;
  signal.noise = noise;
  const GridShape shape{signal.sensors, signal.phases, hurdle_test::SyntheticStride::features};
  using Stage = DetectionStage<P, R, G>;
  typename Stage::Params params;
  params.predictor = pp;
  params.rate = rp;
  params.gain = gp;
  Stage stage(shape, params);

  std::vector<Scalar> stride_error(kStrides, 0.0);
  std::vector<Scalar> spike_error, next_error;
  std::vector<Index> cell_detections(shape.cells(), 0);
  Outcome out;
  signal.generate(kStrides, [&](const hurdle_test::PhaseSample& s) {
    // As a controller's set_gait does, before the new gait's first phase.
    if (announce_change && s.stride == kChange && s.phase == 0) stage.gait_changed();
    REQUIRE(stage.update(s.phase, s.inputs, s.ranges) == DetectionStatus::ok);
    const Index ns = shape.sensors;
    stride_error[s.stride] += stage.errors().segment(s.phase * ns, ns).cwiseAbs().sum() / static_cast<Scalar>(shape.cells());
    for (Index i = 0; i < ns; ++i) {
      if (!signal.is_spiked_cell(i, s.phase)) continue;
      const Scalar d = stage.errors()(shape.cell(i, s.phase));
      if (signal.is_spike_stride(s.stride)) {
        spike_error.push_back(d);
        if (stage.detections()(shape.cell(i, s.phase)) < 0.0) ++out.spike_detections;
      }
      if (signal.is_spike_stride(s.stride - 1)) next_error.push_back(d);
    }
    if (s.stride >= kChange && s.stride < kChange + 30) {
      for (Index i = 0; i < ns; ++i) {
        if (stage.detections()(shape.cell(i, s.phase)) != 0.0) {
          ++out.detections_after_change;
          ++cell_detections[shape.cell(i, s.phase)];
        }
      }
    }
  });
  for (std::size_t k = 0; k < spike_error.size(); ++k) out.absorbed += next_error[k] / -spike_error[k];
  out.absorbed /= static_cast<Scalar>(spike_error.size());
  for (Index s = kChange - 10; s < kChange; ++s) out.error_before_change += stride_error[s] / 10.0;
  for (Index s = kStrides - 1; s >= kChange; --s) {
    if (stride_error[s] >= kReadaptedLevel) {
      out.readapt_strides = s == kStrides - 1 ? -1 : s + 1 - kChange;
      break;
    }
  }
  for (Index c : cell_detections) {
    out.worst_cell_after_change = std::max(out.worst_cell_after_change, c);
    out.cells_fired_after_change += c >= 1 ? 1 : 0;
    out.cells_fired_again_after_change += c >= 2 ? 1 : 0;
  }
  return out;
}

void report(const char* name, const Outcome& o) {
  std::printf("%-34s absorbed %.3f  error before change %.4f  readapt %3ld strides  detections after change %3ld "
              "(worst cell %ld, %ld of %ld cells more than once)  spike cells detected %ld/6\n",
              name, o.absorbed, o.error_before_change, static_cast<long>(o.readapt_strides),
              static_cast<long>(o.detections_after_change), static_cast<long>(o.worst_cell_after_change),
              static_cast<long>(o.cells_fired_again_after_change), static_cast<long>(o.cells_fired_after_change),
              static_cast<long>(o.spike_detections));
}

Lms::Params lms_rate(Scalar divisor) {
  Lms::Params p;
  p.rate_divisor = divisor;
  return p;
}

}  // namespace

TEST_CASE("Static fast LMS absorbs an obstacle spike - the confidence rate does not", "[detection][scenario][lms]") {
  const Outcome fast = run<Lms, ConstantRate, GaussianGain>(lms_rate(1.25), {});
  const Outcome adaptive = run<Lms, ConfidenceRate, GaussianGain>(lms_rate(1.25), {});
  report("LMS static eta (kappa 1.25)", fast);
  report("LMS confidence rate (kappa 1.25)", adaptive);
  // A step removes ~1/kappa = 0.8 of an error at a repeated input: the model
  // takes in most of the spike and a second peak of the opposite sign follows.
  CHECK(fast.absorbed > 0.5);
  // Confident cells step at eta (1 - beta) with beta ~ 0.93: ~6 % is taken in.
  CHECK(adaptive.absorbed < 0.1);
  CHECK(adaptive.spike_detections == 6);
}

TEST_CASE("Static Newton with mu = 1 absorbs a spike too - with the confidence rate it does not",
          "[detection][scenario][newton]") {
  const Outcome fixed = run<Newton, ConstantRate, GaussianGain>({}, {});
  const Outcome adaptive = run<Newton, ConfidenceRate, GaussianGain>({}, {});
  report("Newton mu = 1 (forgetting 0.5)", fixed);
  report("Newton confidence rate", adaptive);
  // A full step at forgetting 0.5 removes 1 - 0.5 of an error at a repeated input.
  CHECK(fixed.absorbed > 0.3);
  CHECK(adaptive.absorbed < 0.1);
}

TEST_CASE("After a gait change the confidence rate readapts within 12 strides - slow static LMS does not",
          "[detection][scenario][readapt]") {
  const Outcome adaptive = run<Lms, ConfidenceRate, GaussianGain>(lms_rate(1.25), {});
  const Outcome slow = run<Lms, ConstantRate, GaussianGain>(lms_rate(12.5), {});
  report("LMS confidence rate", adaptive);
  report("LMS static slow (kappa 12.5)", slow);
  CHECK(adaptive.error_before_change < kReadaptedLevel / 2);
  CHECK(adaptive.readapt_strides >= 0);
  CHECK(adaptive.readapt_strides <= 12);
  // The same for other noise seeds.
  for (unsigned seed = 2; seed <= 4; ++seed) {
    const Outcome other = run<Lms, ConfidenceRate, GaussianGain>(lms_rate(1.25), {}, {}, seed);
    CHECK(other.readapt_strides >= 0);
    CHECK(other.readapt_strides <= 12);
    CHECK(other.absorbed < 0.1);
  }
  CHECK((slow.readapt_strides < 0 || slow.readapt_strides > 12));
  const Outcome nlms = run<Nlms, ConfidenceRate, GaussianGain>({}, {});
  const Outcome rls = run<Rls, ConfidenceRate, GaussianGain>({}, {});
  const Outcome newton = run<Newton, ConfidenceRate, GaussianGain>({}, {});
  report("NLMS confidence rate", nlms);
  report("RLS variable forgetting", rls);
  report("Newton confidence rate", newton);
  CHECK(nlms.readapt_strides >= 0);
  CHECK(nlms.readapt_strides <= 12);
  CHECK(rls.readapt_strides >= 0);
  CHECK(rls.readapt_strides <= 12);
  // Newton at forgetting 0.5 takes a full step of only 1/2 at a repeated
  // input: it readapts more slowly than LMS (11 strides on this signal with
  // seed 1, 14-16 before the regulariser kept H's floor at delta).
  CHECK(newton.readapt_strides >= 0);
  CHECK(newton.readapt_strides <= 20);
  for (const Outcome* o : {&nlms, &rls, &newton}) CHECK(o->absorbed < 0.1);
}

TEST_CASE("An announced gait change restarts the confidence: the rate readapts nearly as fast as static eta",
          "[detection][scenario][readapt][gait]") {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    const Outcome silent = run<Lms, ConfidenceRate, GaussianGain>(lms_rate(1.25), {}, {}, seed);
    const Outcome announced = run<Lms, ConfidenceRate, GaussianGain>(lms_rate(1.25), {}, {}, seed, 0.01, true);
    const Outcome fast = run<Lms, ConstantRate, GaussianGain>(lms_rate(1.25), {}, {}, seed);
    if (seed == 1) {
      report("LMS confidence rate, change unannounced", silent);
      report("LMS confidence rate, change announced", announced);
      report("LMS static eta", fast);
    }
    // beta = 0 at the change gives mu = eta; Eq. 3.18 then rebuilds beta
    // by alpha2 = 0.2 an iteration (mu 0.8 eta, ~0.67 eta, ...): slower
    // than eta throughout, but faster than the unannounced rate, which
    // stays under ~0.6 eta (beta* >= 0.4 for e <= 0.2).
    REQUIRE(announced.readapt_strides >= 0);
    REQUIRE(fast.readapt_strides >= 0);
    CHECK(announced.readapt_strides >= fast.readapt_strides);
    CHECK(announced.readapt_strides < silent.readapt_strides);
    // Before the change it is the same stage: the spikes are not absorbed.
    CHECK(announced.absorbed == silent.absorbed);
  }
  // The confidence gain reads beta: F = beta - 1/2 = -1/2 at the change,
  // so its gains fall at once and fewer errors pass than unannounced.
  const Outcome confidence = run<Lms, ConfidenceRate, ConfidenceGain>(lms_rate(1.25), {});
  const Outcome confidence_announced =
      run<Lms, ConfidenceRate, ConfidenceGain>(lms_rate(1.25), {}, {}, 1, 0.01, true);
  report("Confidence gain, change announced", confidence_announced);
  CHECK(confidence_announced.detections_after_change * 2 < confidence.detections_after_change);
  // The Gaussian gain takes one step of F = -1/2 at the change: every g is
  // 0.25, so a cell's first error under the new gait must exceed th / 0.25
  // = 0.6 to pass, where unannounced each cell passes its first (98 cells).
  const Outcome gaussian = run<Lms, ConfidenceRate, GaussianGain>(lms_rate(1.25), {});
  const Outcome gaussian_announced = run<Lms, ConfidenceRate, GaussianGain>(lms_rate(1.25), {}, {}, 1, 0.01, true);
  report("Gaussian gain, change announced", gaussian_announced);
  CHECK(gaussian_announced.detections_after_change * 2 < gaussian.detections_after_change);
  CHECK(gaussian_announced.spike_detections == 6);  // before the change: the same stage
}

TEST_CASE("The Gaussian gain silences a gait change after one activation - the confidence gain lets several through",
          "[detection][scenario][gain]") {
  const Outcome gaussian = run<Lms, ConfidenceRate, GaussianGain>(lms_rate(1.25), {});
  const Outcome confidence = run<Lms, ConfidenceRate, ConfidenceGain>(lms_rate(1.25), {});
  report("Gaussian gain", gaussian);
  report("Confidence gain", confidence);
  // One activation, then the gain has dropped: (almost) no cell fires twice.
  CHECK(gaussian.cells_fired_after_change > 50);
  CHECK(gaussian.cells_fired_again_after_change * 10 <= gaussian.cells_fired_after_change);
  CHECK(gaussian.worst_cell_after_change <= 2);
  // The confidence gain waits for beta to fall: most cells fire repeatedly.
  CHECK(confidence.cells_fired_again_after_change * 2 > confidence.cells_fired_after_change);
  CHECK(confidence.worst_cell_after_change >= 4);
  CHECK(confidence.detections_after_change > 2 * gaussian.detections_after_change);
  CHECK(gaussian.spike_detections == 6);
}

TEST_CASE("detail::all_finite flags an infinity or a NaN at any position", "[detection]") {
  // One sum of x - x instead of a test per value: every position of
  // vectors of 0-11 values (a packet loop and its tail), each kind of
  // non-finite value, and huge finite ones (x - x is 0 for them too).
  const Scalar bad[] = {std::numeric_limits<Scalar>::infinity(), -std::numeric_limits<Scalar>::infinity(),
                        std::numeric_limits<Scalar>::quiet_NaN()};
  for (Index n = 0; n <= 11; ++n) {
    Vector v = Vector::Constant(n, 0.5);
    if (n > 0) v(0) = std::numeric_limits<Scalar>::max();
    if (n > 1) v(n - 1) = -std::numeric_limits<Scalar>::max();
    REQUIRE(detail::all_finite(v));
    for (Index k = 0; k < n; ++k) {
      for (const Scalar b : bad) {
        Vector w = v;
        w(k) = b;
        REQUIRE_FALSE(detail::all_finite(w));
        REQUIRE(detail::max_abs_or_inf(w) == std::numeric_limits<Scalar>::infinity());
      }
    }
  }
}
