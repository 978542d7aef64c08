// SPDX-License-Identifier: MIT
// Gain rules and the thresholded output: F of Eq. 3.23 at chosen errors, the
// bounded update of Eq. 3.22, the sign convention of the detection stage.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "hurdle/detection.hpp"
#include "hurdle/novelty/confidence_gain.hpp"
#include "hurdle/novelty/gaussian_gain.hpp"
#include "hurdle/predict/lms.hpp"
#include "hurdle/predict/rate.hpp"
#include "support/status.hpp"
#include "support/catch.hpp"

using namespace hurdle;
using hurdle_test::Approx;

namespace {

}  // namespace

TEST_CASE("Gaussian F is 1/2 at zero error and tends to -1/2 for large errors (Eq. 3.23)", "[novelty][gaussian]") {
  GaussianGain gain(GridShape{1, 1, 0}, GaussianGain::Params{});  // mu = 0, sigma = 0.1
  CHECK(gain.factor(0.0) == Approx(0.5).epsilon(1e-15));
  CHECK(gain.factor(0.1) == Approx(-0.5 + std::exp(-0.5)).epsilon(1e-12));  // 0.10653
  CHECK(gain.factor(-0.1) == Approx(gain.factor(0.1)).epsilon(1e-15));
  CHECK(gain.factor(1.0) == Approx(-0.5 + std::exp(-50.0)).epsilon(1e-12));
  CHECK(gain.factor(10.0) == -0.5);
}

TEST_CASE("Gain update g += F g alpha is applied from the gains before it (Eq. 3.22)", "[novelty][gaussian]") {
  GaussianGain::Params params;  // g0 = 1
  params.bounds.rate = 1.0;      // alpha_gf
  params.bounds.max_gain = 2.0;
  GaussianGain gain(GridShape{3, 1, 0}, params);
  Vector d(3), beta = Vector::Zero(3);
  d << 0.0, 0.1, 5.0;
  REQUIRE(hurdle_test::ok(gain.update(0, d, beta)));
  CHECK(gain.gains()(0) == Approx(1.5).epsilon(1e-15));                      // 1 (1 + 0.5)
  CHECK(gain.gains()(1) == Approx(1.0 + (-0.5 + std::exp(-0.5))).epsilon(1e-12));  // 1.10653
  CHECK(gain.gains()(2) == Approx(0.5).epsilon(1e-15));                      // 1 (1 - 0.5)
  REQUIRE(hurdle_test::ok(gain.update(0, d, beta)));
  CHECK(gain.gains()(0) == 2.0);  // 1.5 * 1.5 = 2.25, clamped to gf_max = 2
  CHECK(gain.gains()(2) == Approx(0.25).epsilon(1e-15));
}

TEST_CASE("A gait change is one Eq. 3.22 step with F = factor_at_gait_change in every cell", "[novelty][gaussian][gait]") {
  GaussianGain::Params params;  // alpha_gf = 1.5, g0 = gf_max = 1
  CHECK(params.factor_at_gait_change == -0.5);
  params.bounds.min_gain = 0.1;
  const GridShape shape{2, 2, 0};
  GaussianGain gain(shape, params);
  gain.gait_changed();
  CHECK(gain.gains() == Vector::Constant(4, 0.25));  // 1 (1 - 1.5 / 2)
  gain.gait_changed();
  CHECK(gain.gains() == Vector::Constant(4, 0.1));  // 0.0625, floored at min_gain
  params.factor_at_gait_change = 0.0;               // the dissertation: no step
  GaussianGain unchanged(shape, params);
  unchanged.gait_changed();
  CHECK(unchanged.gains() == Vector::Constant(4, 1.0));
  STATIC_REQUIRE(gain_has_gait_changed_v<GaussianGain>);
  STATIC_REQUIRE_FALSE(gain_has_gait_changed_v<ConfidenceGain>);  // it reads beta, which the rate restarts
}

TEST_CASE("Gains stay in )0 - gf_max) under any error sequence", "[novelty]") {
  GaussianGain::Params gp;
  gp.bounds.rate = 1.9;
  GaussianGain gaussian(GridShape{4, 2, 0}, gp);
  ConfidenceGain::Params cp;
  cp.bounds.rate = 1.9;
  ConfidenceGain confidence(GridShape{4, 2, 0}, cp);
  std::mt19937 rng(9);
  std::uniform_real_distribution<Scalar> uni(-2.0, 2.0), unit(0.0, 1.0);
  Vector d(4), beta(4);
  for (int n = 0; n < 20000; ++n) {
    for (int i = 0; i < 4; ++i) {
      d(i) = n < 10000 ? uni(rng) : 5.0;  // then a long run of F = -1/2
      beta(i) = n < 10000 ? unit(rng) : 0.0;
    }
    REQUIRE(hurdle_test::ok(gaussian.update(n % 2, d, beta)));
    REQUIRE(hurdle_test::ok(confidence.update(n % 2, d, beta)));
    REQUIRE(gaussian.gains().minCoeff() > 0.0);
    REQUIRE(gaussian.gains().maxCoeff() <= gp.bounds.max_gain);
    REQUIRE(confidence.gains().minCoeff() > 0.0);
    REQUIRE(confidence.gains().maxCoeff() <= cp.bounds.max_gain);
  }
  // After 5000 halvings-or-worse per cell, the floor holds and can recover.
  CHECK(gaussian.gains().minCoeff() == gp.bounds.min_gain);
}

TEST_CASE("Confidence gain uses F = beta - 1/2", "[novelty][confidence]") {
  ConfidenceGain::Params params;
  params.bounds.rate = 1.0;
  params.bounds.max_gain = 2.0;
  ConfidenceGain gain(GridShape{2, 1, 0}, params);
  Vector d = Vector::Zero(2), beta(2);
  beta << 1.0, 0.2;
  REQUIRE(hurdle_test::ok(gain.update(0, d, beta)));
  CHECK(gain.gains()(0) == Approx(1.5).epsilon(1e-15));
  CHECK(gain.gains()(1) == Approx(0.7).epsilon(1e-15));
}

TEST_CASE("Detections: |g d| above th passes with its sign - nearer surfaces are negative", "[novelty][detection]") {
  // Bias-only model that has learned y = 0.5 exactly, so d = y - 0.5.
  using Stage = DetectionStage<Lms, ConstantRate, GaussianGain>;
  Stage::Params params;
  params.predictor.fixed_rate = 1e-12;  // effectively frozen
  params.threshold = 0.1;
  params.gain.bounds.rate = 1.0;
  params.range_min = -1;  // a signed range, to see both signs from a model at 0
  const GridShape shape{3, 1, 0};
  Stage both(shape, params);
  params.polarity = Polarity::nearer;
  Stage nearer(shape, params);
  Vector u = Vector::Ones(1), y(3);
  // The model starts at 0: first feed nothing useful, just check the sign logic
  // with known d = y - 0 and g = 1 (the initial gain).
  y << 0.05, -0.3, 0.3;
  REQUIRE(both.update(0, u, y) == DetectionStatus::ok);
  REQUIRE(nearer.update(0, u, y) == DetectionStatus::ok);
  CHECK(both.detections()(0) == 0.0);                       // |0.05| < th
  CHECK(both.detections()(1) == Approx(-0.3).margin(1e-9));  // nearer than expected
  CHECK(both.detections()(2) == Approx(0.3).margin(1e-9));   // farther
  CHECK(nearer.detections()(1) == Approx(-0.3).margin(1e-9));
  CHECK(nearer.detections()(2) == 0.0);
  // After the large error the gain is 1 + F(-0.3) = 0.5 + e^-4.5, and the
  // next identical error is scaled by it.
  REQUIRE(both.update(0, u, y) == DetectionStatus::ok);
  CHECK(both.detections()(1) == Approx((0.5 + std::exp(-4.5)) * -0.3).margin(1e-9));
}

TEST_CASE("Detections saturate at DBL_MAX - a huge gain times an error is not an infinity", "[novelty][detection]") {
  // g fixed at DBL_MAX (min = initial = max), the model at 0, so o = DBL_MAX d:
  // d = 2 and -3 are past double's range and saturate, d = 0.5 is exact.
  // Three cells: the first pair takes the two-lane path, the third the scalar one.
  using Stage = DetectionStage<Lms, ConstantRate, GaussianGain>;
  const Scalar largest = std::numeric_limits<Scalar>::max();
  Stage::Params params;
  params.predictor.fixed_rate = 1e-12;
  params.threshold = 0.1;
  params.gain.bounds.max_gain = params.gain.bounds.initial_gain = params.gain.bounds.min_gain = largest;
  params.range_min = -4;
  params.range_max = 4;
  Stage stage(GridShape{3, 1, 0}, params);
  Vector u = Vector::Ones(1), y(3);
  y << 2.0, 0.5, -3.0;
  REQUIRE(stage.update(0, u, y) == DetectionStatus::ok);
  CHECK(stage.detections()(0) == largest);
  CHECK(stage.detections()(1) == 0.5 * largest);
  CHECK(stage.detections()(2) == -largest);
  y << -3.0, 2.0, 4.0;
  REQUIRE(stage.update(0, u, y) == DetectionStatus::ok);
  CHECK(stage.detections()(0) == -largest);
  CHECK(stage.detections()(1) == largest);
  CHECK(stage.detections()(2) == largest);
}

TEST_CASE("The detection stage rejects non-finite samples and leaves its state alone", "[novelty][detection]") {
  using Stage = DetectionStage<Lms, ConfidenceRate, GaussianGain>;
  Stage stage(GridShape{2, 2, 1}, Stage::Params{});
  Vector u(2), y(2);
  u << 1.0, 0.3;
  y << 0.4, 0.6;
  REQUIRE(stage.update(0, u, y) == DetectionStatus::ok);
  const Matrix weights = stage.predictor().weights();
  const Vector gains = stage.gains();
  y(1) = std::numeric_limits<Scalar>::quiet_NaN();
  CHECK(stage.update(0, u, y) == DetectionStatus::rejected_sample);
  y(1) = 0.6;
  u(1) = std::numeric_limits<Scalar>::infinity();
  CHECK(stage.update(0, u, y) == DetectionStatus::rejected_sample);
  CHECK(stage.update(2, u, y) == DetectionStatus::bad_phase);
  CHECK(stage.predictor().weights() == weights);
  CHECK(stage.gains() == gains);
  CHECK(stage.iterations()(0) == 1.0);
}

TEST_CASE("Invalid gain and threshold parameters are rejected with their names", "[novelty][config]") {
  auto message_of = [](auto&& make) -> std::string {
    try {
      make();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  const GridShape shape{2, 2, 2};
  GaussianGain::Params g;
  g.sigma = 0.0;
  CHECK(message_of([&] { GaussianGain(shape, g); }).find("sigma") != std::string::npos);
  g = {};
  g.bounds.max_gain = 0.0;
  CHECK(message_of([&] { GaussianGain(shape, g); }).find("max_gain") != std::string::npos);
  ConfidenceGain::Params c;
  c.bounds.rate = 2.0;
  CHECK(message_of([&] { ConfidenceGain(shape, c); }).find("rate") != std::string::npos);
  DetectionStage<Lms, ConfidenceRate, GaussianGain>::Params dp;
  dp.threshold = -1.0;
  CHECK(message_of([&] { DetectionStage<Lms, ConfidenceRate, GaussianGain>(shape, dp); }).find("threshold") !=
        std::string::npos);
}

TEST_CASE("GainRule concept accepts the models and rejects others", "[novelty][concept]") {
  STATIC_REQUIRE(is_gain_rule_v<GaussianGain>);
  STATIC_REQUIRE(is_gain_rule_v<ConfidenceGain>);
  STATIC_REQUIRE_FALSE(is_gain_rule_v<Lms>);
  STATIC_REQUIRE_FALSE(is_gain_rule_v<double>);
#if HURDLE_HAS_CONCEPTS
  STATIC_REQUIRE(GainRule<GaussianGain>);
#endif
}

TEST_CASE("The Gaussian gain's update equals F of Eq. 3.23 from std::exp, over the whole exponent range", "[novelty][gaussian]") {
  // x = -(d - mu)^2 / (2 sigma^2) from 0 down past the floor at -40, below
  // which -1/2 + e^x rounds to -1/2: every F the update uses, 5 and 10 cells
  // at a time (a packet loop and its tail), against the closed form.
  GaussianGain::Params params;
  params.mean = 0.02;
  params.sigma = 0.1;
  params.bounds.max_gain = 4.0;
  params.bounds.min_gain = 1e-9;
  std::mt19937 rng(17);
  std::uniform_real_distribution<Scalar> uni(-1.0, 1.0);
  Scalar worst = 0;
  for (const Index sensors : {Index{5}, Index{10}}) {
    for (int it = 0; it < 2000; ++it) {
      GaussianGain gain(GridShape{sensors, 1, 0}, params);
      Vector d(sensors);
      for (Index i = 0; i < sensors; ++i) d(i) = params.mean + uni(rng) * (it % 4 == 0 ? 1.0 : 0.3);
      REQUIRE(hurdle_test::ok(gain.update(0, d, Vector::Zero(sensors))));
      for (Index i = 0; i < sensors; ++i) {
        const Scalar x = -(d(i) - params.mean) * (d(i) - params.mean) / (2 * params.sigma * params.sigma);
        const Scalar f = std::exp(x) - 0.5;
        worst = std::max({worst, std::abs(gain.factor(d(i)) - f), std::abs(gain.gains()(i) - (1.0 + 1.5 * f))});
      }
    }
  }
  CHECK(worst <= 4 * std::numeric_limits<Scalar>::epsilon());
  // e^-40 = 4.2e-18 is below half an ulp of 1/2 (2^-55 = 2.8e-17): the floor changes no F.
  GaussianGain gain(GridShape{1, 1, 0}, GaussianGain::Params{});
  CHECK(gain.factor(0.1 * std::sqrt(80.0)) == -0.5);
  CHECK(gain.factor(1e6) == -0.5);
  CHECK(std::exp(-38.0) - 0.5 > -0.5);
}

TEST_CASE("The Gaussian gain update matches g (1 + alpha F) with libm's exp to 4 eps g", "[novelty][gaussian]") {
  // Plain Eqs. 3.22-3.23 with std::exp, the exponent formed as the update
  // forms it, -(d - mu)^2 (1 / (2 sigma^2)), so only the exp differs. The inline exp is within 1 ulp of
  // it, so F differs by at most 2^-53 (e^x - 1/2 is exact for e^x in
  // [1/4, 1] and e^x's ulp is smaller below) and g (1 + alpha F) by at
  // most alpha g 2^-53 plus its two roundings: 4 eps g bounds both.
  // Errors beyond 0.9 (x < -40) give F = -1/2 exactly in both.
  for (const Index sensors : {Index{5}, Index{10}}) {
    GaussianGain::Params params;
    params.mean = 0.01;
    params.sigma = 0.12;
    params.bounds.rate = 1.9;
    params.bounds.max_gain = 3.0;
    const GridShape shape{sensors, 3, 0};
    GaussianGain gain(shape, params);
    std::vector<Scalar> g(shape.cells(), params.bounds.initial_gain);
    std::mt19937 rng(static_cast<unsigned>(5 + sensors));
    std::uniform_real_distribution<Scalar> uni(-0.6, 0.6), far(0.9, 3.0);
    Vector d(sensors), beta = Vector::Zero(sensors);
    Scalar worst = 0.0;
    bool far_exact = true;
    for (int it = 0; it < 600; ++it) {
      const Index j = it % 3;
      for (Index i = 0; i < sensors; ++i) d(i) = (it + i) % 7 == 0 ? params.mean + far(rng) : uni(rng);
      REQUIRE(hurdle_test::ok(gain.update(j, d, beta)));
      for (Index i = 0; i < sensors; ++i) {
        const Index c = j * sensors + i;
        const Scalar dm = d(i) - params.mean;
        const Scalar f = -0.5 + std::exp(-(dm * dm) * (0.5 / (params.sigma * params.sigma)));
        const Scalar next = std::clamp(g[c] * (1.0 + params.bounds.rate * f), params.bounds.min_gain,
                                       params.bounds.max_gain);
        const Scalar err = std::abs(gain.gains()(c) - next) / g[c];
        worst = std::max(worst, err);
        if ((it + i) % 7 == 0) far_exact = far_exact && gain.gains()(c) == next;
        g[c] = gain.gains()(c);  // follow the gain's own trajectory: the bound is per update
      }
    }
    CHECK(worst <= 4 * std::numeric_limits<Scalar>::epsilon());
    CHECK(far_exact);
  }
  // factor() is the update's F: one cell of gain 1 at alpha 1 becomes 1 + F.
  GaussianGain::Params params;
  params.bounds.rate = 1.0;
  params.bounds.max_gain = 2.0;
  for (const Scalar e : {0.0, 0.03, -0.07, 0.1, 0.25, 0.5, 0.9, 5.0}) {
    GaussianGain gain(GridShape{1, 1, 0}, params);
    REQUIRE(hurdle_test::ok(gain.update(0, Vector::Constant(1, e), Vector::Zero(1))));
    CHECK(gain.gains()(0) == 1.0 + gain.factor(e));
  }
}

TEST_CASE("The confidence gain equals clamp(g (1 + alpha (beta - 1/2))) per cell (Eq. 3.22)", "[novelty][confidence]") {
  ConfidenceGain::Params params;
  params.bounds.rate = 1.7;
  params.bounds.max_gain = 1.5;
  params.bounds.min_gain = 1e-3;
  for (const Index sensors : {Index{5}, Index{10}}) {
    const GridShape shape{sensors, 2, 0};
    ConfidenceGain gain(shape, params);
    std::vector<Scalar> g(shape.cells(), params.bounds.initial_gain);
    std::mt19937 rng(static_cast<unsigned>(23 + sensors));
    std::uniform_real_distribution<Scalar> unit(0.0, 1.0);
    Vector d = Vector::Zero(sensors), beta(sensors);
    Index floored = 0, capped = 0;
    for (int it = 0; it < 400; ++it) {
      const Index j = it % 2;
      // Long low-confidence runs drive cells to the floor, high ones to the cap.
      for (Index i = 0; i < sensors; ++i) beta(i) = (it / 40) % 2 == 0 ? 0.3 * unit(rng) : 0.7 + 0.3 * unit(rng);
      REQUIRE(hurdle_test::ok(gain.update(j, d, beta)));
      for (Index i = 0; i < sensors; ++i) {
        const Index c = j * sensors + i;
        const Scalar next = g[c] * (1.0 + params.bounds.rate * (beta(i) - 0.5));
        g[c] = next < params.bounds.min_gain ? params.bounds.min_gain
                                             : (next > params.bounds.max_gain ? params.bounds.max_gain : next);
        REQUIRE(gain.gains()(c) == Approx(g[c]).epsilon(4e-16));
        g[c] = gain.gains()(c);  // each step checked from the gain it was taken from
        floored += g[c] == params.bounds.min_gain ? 1 : 0;
        capped += g[c] == params.bounds.max_gain ? 1 : 0;
      }
    }
    CHECK(floored > 0);
    CHECK(capped > 0);
  }
}

TEST_CASE("The stage's d = y - h and thresholded o = g d equal Eqs. 3.2 and 3.21 per cell", "[novelty][detection]") {
  // Eq. 3.2 and Eq. 3.21 per cell from the stage's own h and the gains
  // before the update, at 5 (a packet tail) and 10 cells, both polarities,
  // through the warm-up. One subtraction and one product per cell: exact.
  using Stage = DetectionStage<Lms, ConfidenceRate, GaussianGain>;
  for (const Index sensors : {Index{5}, Index{10}}) {
    for (const Polarity polarity : {Polarity::both, Polarity::nearer}) {
      Stage::Params params;
      params.threshold = 0.05;
      params.polarity = polarity;
      params.warmup_iterations = 3;
      params.range_min = -1;  // y below spans [-0.2, 1.2]
      params.range_max = 2;
      const GridShape shape{sensors, 2, 2};
      Stage stage(shape, params);
      std::mt19937 rng(static_cast<unsigned>(sensors) + (polarity == Polarity::both ? 0u : 100u));
      std::uniform_real_distribution<Scalar> uni(-1.0, 1.0);
      Vector u(3), y(sensors);
      Index cold = 0, passed = 0;
      for (int it = 0; it < 200; ++it) {
        const Index j = it % 2;
        u << 1.0, uni(rng), uni(rng);
        for (Index i = 0; i < sensors; ++i) y(i) = 0.5 + 0.3 * u(1) + (it % 9 == 4 ? 0.4 * uni(rng) : 0.02 * uni(rng));
        const Vector g = stage.gains().segment(j * sensors, sensors);
        const bool warm = stage.iterations()(j) >= 3.0;
        REQUIRE(stage.update(j, u, y) == DetectionStatus::ok);
        for (Index i = 0; i < sensors; ++i) {
          const Index c = j * sensors + i;
          const Scalar d = y(i) - stage.predictions()(c);
          REQUIRE(stage.errors()(c) == d);
          const Scalar scaled = g(i) * d;
          const bool sign_ok = polarity == Polarity::both || scaled < 0.0;
          const Scalar o = warm && sign_ok && std::abs(scaled) > 0.05 ? scaled : 0.0;
          REQUIRE(stage.detections()(c) == o);
          REQUIRE(std::signbit(stage.detections()(c)) == std::signbit(o));
          cold += warm ? 0 : 1;
          passed += o != 0.0 ? 1 : 0;
        }
      }
      CHECK(cold == 6 * sensors);  // 3 cold iterations of each of the 2 phases
      CHECK(passed > 0);
    }
  }
}

TEST_CASE("A gain rule that reads beta is held through the warm-up, the Gaussian one is not", "[novelty][detection]") {
  // During the warm-up beta ~ 0 (the experience of Eq. 3.20 is ~0 for a
  // young cell), so F = beta - 1/2 ~ -1/2 says nothing about the cell: the
  // confidence gain stays at its initial value until the phase is warm, then
  // follows Eq. 3.22 from there. The Gaussian rule's F reads the error only
  // and updates from the first iteration.
  const GridShape shape{4, 1, 1};
  Vector u(2), y(4);
  u << 1.0, 0.3;
  y << 0.9, 0.1, 0.5, 0.7;  // far from the blank model's h = 0: large errors
  {
    using Stage = DetectionStage<Lms, ConfidenceRate, ConfidenceGain>;
    Stage::Params params;
    params.warmup_iterations = 4;
    Stage stage(shape, params);
    const Scalar g0 = params.gain.bounds.initial_gain;
    for (int it = 0; it < 4; ++it) {
      REQUIRE(stage.update(0, u, y) == DetectionStatus::ok);
      for (Index i = 0; i < 4; ++i) REQUIRE(stage.gains()(i) == g0);
    }
    REQUIRE(stage.update(0, u, y) == DetectionStatus::ok);  // the first warm iteration
    for (Index i = 0; i < 4; ++i) {
      const Scalar f = stage.confidence()(i) - 0.5;
      CHECK(f < 0);  // a young cell: the gain drops
      CHECK(stage.gains()(i) == Approx(std::max(g0 * (1 + params.gain.bounds.rate * f), params.gain.bounds.min_gain)));
    }
  }
  {
    using Stage = DetectionStage<Lms, ConfidenceRate, GaussianGain>;
    Stage::Params params;
    params.warmup_iterations = 4;
    Stage stage(shape, params);
    REQUIRE(stage.update(0, u, y) == DetectionStatus::ok);
    // error 0.9 - 0 against sigma 0.1: F = e^{-40.5} - 1/2 ~ -1/2, g = 1 (1 - 0.75)
    CHECK(stage.gains()(0) == Approx(0.25).epsilon(1e-12));
  }
}
