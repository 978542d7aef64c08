// SPDX-License-Identifier: MIT
// Gain rules and the thresholded output: F of Eq. 3.23 at chosen errors, the
// bounded update of Eq. 3.22, the sign convention of the detection stage.
#include <cmath>
#include <random>
#include <string>

#include "hurdle/detection.hpp"
#include "hurdle/novelty/confidence_gain.hpp"
#include "hurdle/novelty/gaussian_gain.hpp"
#include "hurdle/predict/lms.hpp"
#include "hurdle/predict/rate.hpp"
#include "support/catch.hpp"

using namespace hurdle;
using hurdle_test::Approx;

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
  gain.update(0, d, beta);
  CHECK(gain.gains()(0) == Approx(1.5).epsilon(1e-15));                      // 1 (1 + 0.5)
  CHECK(gain.gains()(1) == Approx(1.0 + (-0.5 + std::exp(-0.5))).epsilon(1e-12));  // 1.10653
  CHECK(gain.gains()(2) == Approx(0.5).epsilon(1e-15));                      // 1 (1 - 0.5)
  gain.update(0, d, beta);
  CHECK(gain.gains()(0) == 2.0);  // 1.5 * 1.5 = 2.25, clamped to gf_max = 2
  CHECK(gain.gains()(2) == Approx(0.25).epsilon(1e-15));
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
    gaussian.update(n % 2, d, beta);
    confidence.update(n % 2, d, beta);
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
  gain.update(0, d, beta);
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
