// SPDX-License-Identifier: MIT
// Predictors and rate schedules against closed forms: LMS convergence and
// its Eq. 5.1 rate, Newton as exact least squares, the incremental inverse
// against a direct one, a 10^6-update run, the experience curve and the
// confidence fixed point.
#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "hurdle/predict/detail/symmetric.hpp"
#include "hurdle/predict/lms.hpp"
#include "hurdle/predict/newton.hpp"
#include "hurdle/predict/nlms.hpp"
#include "hurdle/predict/rate.hpp"
#include "hurdle/predict/rls.hpp"
#include "support/status.hpp"
#include "support/catch.hpp"

using namespace hurdle;
using hurdle_test::Approx;

namespace {

Vector random_input(std::mt19937& rng, Index features) {
  std::uniform_real_distribution<Scalar> uni(-1.0, 1.0);
  Vector u(features + 1);
  u(0) = 1.0;
  for (Index k = 1; k <= features; ++k) u(k) = uni(rng);
  return u;
}

template <class P>
void one_iteration(P& p, Index j, const Vector& u, const Vector& y, Scalar mu_value) {
  Vector h(y.size()), d(y.size());
  REQUIRE(hurdle_test::ok(p.observe(j, u)));
  REQUIRE(hurdle_test::ok(p.predict(j, u, h)));
  d = y - h;
  const Vector mu = Vector::Constant(y.size(), mu_value);
  REQUIRE(hurdle_test::ok(p.learn(j, u, d, mu)));
}

}  // namespace

TEST_CASE("LMS converges to a known affine map", "[predict][lms]") {
  const GridShape shape{2, 3, 3};
  Lms::Params params;
  params.fixed_rate = 0.1;  // 0.1 * ||u||^2 <= 0.4 < 2: stable
  Lms lms(shape, params);
  Matrix truth(4, 2);
  truth << 0.5, -0.2, 1.0, 0.3, -0.7, 0.0, 0.25, 2.0;
  std::mt19937 rng(7);
  for (int n = 0; n < 3000; ++n) {
    const Index j = n % 3;
    const Vector u = random_input(rng, 3);
    one_iteration(lms, j, u, truth.transpose() * u, lms.max_rate(j));
  }
  for (Index j = 0; j < 3; ++j) {
    const Matrix w = lms.weights().middleCols(j * 2, 2);
    CHECK((w - truth).cwiseAbs().maxCoeff() < 1e-8);
  }
}

TEST_CASE("LMS static rate is 1 / (100 lambda_max) of the first 10 inputs (Eq. 5.1)", "[predict][lms]") {
  const GridShape shape{1, 2, 1};
  Lms::Params params;
  params.rate_divisor = 100.0;
  Lms lms(shape, params);
  // Five inputs [1, 0] and five [1, 2]: R = [[1, 1], [1, 2]], whose largest
  // eigenvalue is (3 + sqrt 5) / 2.
  for (int n = 0; n < 10; ++n) {
    Vector u(2);
    u << 1.0, n % 2 == 0 ? 0.0 : 2.0;
    REQUIRE(hurdle_test::ok(lms.observe(0, u)));
  }
  const Scalar lambda_max = (3.0 + std::sqrt(5.0)) / 2.0;
  CHECK(lms.max_rate(0) == Approx(1.0 / (100.0 * lambda_max)).epsilon(1e-12));
  // Calibration is over: an 11th, very different input changes nothing.
  Vector big(2);
  big << 1.0, 50.0;
  REQUIRE(hurdle_test::ok(lms.observe(0, big)));
  CHECK(lms.max_rate(0) == Approx(1.0 / (100.0 * lambda_max)).epsilon(1e-12));
  // Phase 1 has seen nothing yet.
  CHECK(lms.max_rate(1) == 0.0);

  SECTION("the slow variant is ten times smaller, and a 9-input case matches an eigen-solver") {
    const GridShape bioloid{10, 16, 8};
    Lms::Params slow;
    slow.rate_divisor = 1000.0;
    Lms lms_slow(bioloid, slow);
    std::mt19937 rng(3);
    Matrix r = Matrix::Zero(9, 9);
    for (int n = 0; n < 10; ++n) {
      const Vector u = random_input(rng, 8);
      r += u * u.transpose();
      REQUIRE(hurdle_test::ok(lms_slow.observe(5, u)));
    }
    r /= 10.0;
    Eigen::SelfAdjointEigenSolver<Matrix> solver(r);
    CHECK(lms_slow.max_rate(5) == Approx(1.0 / (1000.0 * solver.eigenvalues().maxCoeff())).epsilon(1e-10));
  }
}

TEST_CASE("LMS caps a rate at 1.5 / ||u||^2: a step cannot grow the error at u", "[predict][lms]") {
  // fixed_rate 10 with ||u||^2 = 1 + 0.25 + 4 = 5.25: the uncapped step
  // would leave (1 - 10 * 5.25) d = -51.5 d at u, and repeated steps would
  // diverge. Capped at 1.5 / 5.25 the first step leaves (1 - 1.5) d = -0.5 d,
  // and the second cell, whose rate 0.1 is under the cap, removes 0.1 * 5.25 of its error.
  const GridShape shape{2, 1, 2};
  Lms::Params params;
  params.fixed_rate = 10.0;
  Lms lms(shape, params);
  Vector u(3), y(2), h(2), d(2), mu(2);
  u << 1.0, 0.5, -2.0;
  y << 0.8, -0.4;
  mu << 10.0, 0.1;
  REQUIRE(hurdle_test::ok(lms.observe(0, u)));
  REQUIRE(hurdle_test::ok(lms.predict(0, u, h)));
  d = y - h;
  REQUIRE(hurdle_test::ok(lms.learn(0, u, d, mu)));
  REQUIRE(hurdle_test::ok(lms.predict(0, u, h)));
  CHECK(h(0) == Approx(0.8 * 1.5).margin(1e-12));
  CHECK(h(1) == Approx(-0.4 * 0.1 * 5.25).margin(1e-12));
  for (int n = 0; n < 1000; ++n) {
    REQUIRE(hurdle_test::ok(lms.predict(0, u, h)));
    d = y - h;
    REQUIRE(hurdle_test::ok(lms.learn(0, u, d, mu)));
  }
  CHECK(lms.weights().allFinite());
  REQUIRE(hurdle_test::ok(lms.predict(0, u, h)));
  CHECK(h(0) == Approx(0.8).margin(1e-9));  // -0.5 per step: 0.5^1000 of the first error is left
  CHECK(h(1) == Approx(-0.4).margin(1e-9));
}

TEST_CASE("Newton with mu = 1 and no forgetting solves least squares exactly", "[predict][newton]") {
  const GridShape shape{3, 1, 4};
  Newton::Params params;
  params.forgetting = 1.0;
  params.initial_inverse = 1e9;  // H_0 = 1e-9 I: a negligible ridge
  Newton newton(shape, params);
  std::mt19937 rng(11);
  std::normal_distribution<Scalar> noise(0.0, 0.1);
  const int m = 60;
  Matrix a(m, 5), b(m, 3);
  for (int n = 0; n < m; ++n) {
    const Vector u = random_input(rng, 4);
    Vector y(3);
    for (int i = 0; i < 3; ++i) y(i) = std::sin(1.0 + i) + u.dot(Vector::LinSpaced(5, -1.0, 1.0 + i)) + noise(rng);
    a.row(n) = u.transpose();
    b.row(n) = y.transpose();
    one_iteration(newton, 0, u, y, 1.0);
  }
  const Matrix least_squares = a.colPivHouseholderQr().solve(b);
  CHECK((newton.weights() - least_squares).cwiseAbs().maxCoeff() < 1e-6);
}

TEST_CASE("The incremental inverse Hessian matches a direct inverse", "[predict][newton]") {
  const GridShape shape{1, 1, 3};
  Newton::Params params;
  params.forgetting = 0.9;
  params.initial_inverse = 10.0;
  params.regularization = 0.01;
  Newton newton(shape, params);
  // The same recurrence written on H itself: H <- lambda H + u u^T, then the
  // cycling regulariser rho e_k e_k^T, k = update count mod 4, with
  // rho = delta (1 - lambda^4) / lambda^3 (its floor is then delta).
  Matrix h = Matrix::Identity(4, 4) / params.initial_inverse;
  const Scalar rho = params.regularization * (1.0 - std::pow(0.9, 4.0)) / std::pow(0.9, 3.0);
  std::mt19937 rng(5);
  for (int n = 0; n < 200; ++n) {
    const Vector u = random_input(rng, 3);
    REQUIRE(hurdle_test::ok(newton.observe(0, u)));
    h = params.forgetting * h + u * u.transpose();
    h(n % 4, n % 4) += rho;
  }
  const Matrix direct = h.ldlt().solve(Matrix::Identity(4, 4));
  const Matrix incremental = newton.inverse_hessian(0);
  CHECK((incremental - direct).cwiseAbs().maxCoeff() < 1e-9 * direct.cwiseAbs().maxCoeff());
}

TEST_CASE("Newton's step is the updated H's inverse times u, in order and out of order", "[predict][newton]") {
  // The weights written on H itself: H <- lambda H + u u^T + rho e_k e_k^T,
  // then w_i += mu_i d_i H^{-1} u (Eq. 3.16 with the updated H), solved
  // directly. observe() forms H^{-1} u from the Sherman-Morrison by-products;
  // a learn() whose u observe() did not see takes the product instead.
  for (const Scalar delta : {0.0, 0.01}) {
    const GridShape shape{2, 2, 3};
    Newton::Params params;
    params.forgetting = 0.7;
    params.initial_inverse = 10.0;
    params.regularization = delta;
    Newton newton(shape, params);
    const Scalar rho = delta > 0 ? delta * (1.0 - std::pow(0.7, 4.0)) / std::pow(0.7, 3.0) : 0.0;
    Matrix h[2] = {Matrix::Identity(4, 4) / 10.0, Matrix::Identity(4, 4) / 10.0};
    Matrix w = Matrix::Zero(4, 4);  // column cell(i, j) = j * 2 + i
    std::mt19937 rng(23);
    std::uniform_real_distribution<Scalar> uni(-1.0, 1.0);
    int updates[2] = {0, 0};
    for (int n = 0; n < 80; ++n) {
      const Index j = n % 2;
      const Vector u = random_input(rng, 3);
      Vector y(2), hv(2);
      y << uni(rng), uni(rng);
      const Vector mu = (Vector(2) << 0.9, 0.4).finished();
      REQUIRE(hurdle_test::ok(newton.observe(j, u)));
      h[j] = 0.7 * h[j] + u * u.transpose();
      h[j](updates[j] % 4, updates[j] % 4) += rho;
      ++updates[j];
      REQUIRE(hurdle_test::ok(newton.predict(j, u, hv)));
      const Vector d = y - hv;
      // Every fifth step learns at a nearby input observe() did not see.
      const Vector v = n % 5 == 4 ? Vector(u + 1e-3 * Vector::Ones(4)) : u;
      REQUIRE(hurdle_test::ok(newton.learn(j, v, d, mu)));
      const Vector direction = h[j].ldlt().solve(v);
      for (Index i = 0; i < 2; ++i) w.col(j * 2 + i) += mu(i) * d(i) * direction;
    }
    CHECK((newton.weights() - w).cwiseAbs().maxCoeff() < 1e-10 * (1.0 + w.cwiseAbs().maxCoeff()));
  }
}

TEST_CASE("10^6 inverse-Hessian updates at forgetting 0.999 stay finite - symmetric and bounded",
          "[predict][newton][rls][long]") {
  const GridShape shape{1, 1, 8};
  Newton::Params np;
  np.forgetting = 0.999;
  Newton newton(shape, np);
  Rls::Params rp;
  rp.min_forgetting = 0.999;
  Rls rls(shape, rp);
  std::mt19937 rng(17);
  std::normal_distribution<Scalar> noise(0.0, 0.01);
  Vector u = Vector::Zero(9), h(1), d(1), mu = Vector::Ones(1), y(1);
  for (int n = 0; n < 1000000; ++n) {
    // Stride-like inputs: nearly the same every time, so most directions are
    // barely excited, the case where an unregularised inverse winds up.
    u(0) = 1.0;
    for (Index k = 1; k < 9; ++k) u(k) = 0.3 * std::cos(0.7 * static_cast<Scalar>(k)) + noise(rng);
    y(0) = 0.5 + 0.2 * u(1) + noise(rng);
    REQUIRE(hurdle_test::ok(newton.observe(0, u)));
    REQUIRE(hurdle_test::ok(newton.predict(0, u, h)));
    d = y - h;
    REQUIRE(hurdle_test::ok(newton.learn(0, u, d, mu)));
    REQUIRE(hurdle_test::ok(rls.predict(0, u, h)));
    d = y - h;
    REQUIRE(hurdle_test::ok(rls.learn(0, u, d, mu)));
  }
  for (const Matrix& p : {newton.inverse_hessian(0), rls.inverse_hessian(0)}) {
    REQUIRE(p.allFinite());
    CHECK((p - p.transpose()).cwiseAbs().maxCoeff() == 0.0);
    Eigen::SelfAdjointEigenSolver<Matrix> solver(p);
    CHECK(solver.eigenvalues().minCoeff() > 0.0);
    // H >= ~delta I in every direction, so P <= ~1 / delta = 1000.
    CHECK(solver.eigenvalues().maxCoeff() < 2.0 / np.regularization);
  }
  CHECK(newton.weights().allFinite());
  CHECK(rls.weights().allFinite());
  // Both still predict the target: 0.5 + 0.2 u1.
  REQUIRE(hurdle_test::ok(newton.predict(0, u, h)));
  CHECK(std::abs(h(0) - (0.5 + 0.2 * u(1))) < 0.05);
}

TEST_CASE("Under strong forgetting the regulariser keeps P near 1 / delta where the data do not excite",
          "[predict][newton]") {
  // A repeated input excites one direction only; with lambda = 0.5 the
  // other eight would wind up as 2^n without the regulariser.
  const GridShape shape{1, 1, 8};
  Newton::Params params;  // forgetting 0.5, regularization delta = 1e-3
  Newton newton(shape, params);
  Vector u = Vector::Constant(9, 0.3), y = Vector::Constant(1, 0.5), h(1), d(1), mu = Vector::Ones(1);
  u(0) = 1.0;
  for (int n = 0; n < 10000; ++n) {
    REQUIRE(hurdle_test::ok(newton.observe(0, u)));
    REQUIRE(hurdle_test::ok(newton.predict(0, u, h)));
    d = y - h;
    REQUIRE(hurdle_test::ok(newton.learn(0, u, d, mu)));
  }
  const Matrix p = newton.inverse_hessian(0);
  REQUIRE(p.allFinite());
  // Every diagonal entry of H is >= delta just before its regulariser turn
  // and at most delta / lambda^8 = 256 delta just after, so the unexcited
  // part of P lies between 1 / (256 delta) and 1 / delta.
  Eigen::SelfAdjointEigenSolver<Matrix> solver(p);
  CHECK(solver.eigenvalues().maxCoeff() <= 1.0 / params.regularization * 1.0001);
  CHECK(solver.eigenvalues().maxCoeff() >= 1.0 / (256.0 * params.regularization));
  REQUIRE(hurdle_test::ok(newton.predict(0, u, h)));
  CHECK(h(0) == hurdle_test::Approx(0.5).margin(1e-9));
}

TEST_CASE("NLMS and Newton cap a rate at 1.5: a huge rate leaves -0.5 of the error, not a divergence",
          "[predict][nlms][newton]") {
  // NLMS, epsilon 1e-12: one step with rate mu removes the fraction
  // mu ||u||^2 / (epsilon + ||u||^2) = mu of d at u. With mu = 1e300 (a
  // ConstantRate scale of 1e300) capped at 1.5, h goes from 0 to 1.5 y, and
  // each further step leaves -0.5 of the error: 0.5^60 of it after 60.
  const GridShape shape{1, 1, 2};
  Vector u(3), y(1), h(1);
  u << 1.0, 0.5, -2.0;
  y << 0.6;
  Nlms::Params nl;
  nl.epsilon = 1e-12;
  Nlms nlms(shape, nl);
  one_iteration(nlms, 0, u, y, 1e300);
  REQUIRE(hurdle_test::ok(nlms.predict(0, u, h)));
  CHECK(h(0) == Approx(1.5 * 0.6).margin(1e-9));
  for (int n = 0; n < 60; ++n) one_iteration(nlms, 0, u, y, 1e300);
  CHECK(nlms.weights().allFinite());
  REQUIRE(hurdle_test::ok(nlms.predict(0, u, h)));
  CHECK(h(0) == Approx(0.6).margin(1e-12));

  // Newton from P = p0 I, lambda = 0.5, no regulariser: after observe,
  // u^T P u = q / (lambda + q) with q = p0 ||u||^2 = 5.25e6, so the capped
  // step removes 1.5 q / (0.5 + q) of d: h = 0.6 * 1.5 * 5.25e6 / (5.25e6 + 0.5).
  // At the repeated u, u^T P u tends to 1 - lambda: 0.75 of d per step.
  Newton::Params nw;
  nw.forgetting = 0.5;
  nw.regularization = 0.0;
  nw.initial_inverse = 1e6;
  nw.max_rate = 1e300;
  Newton newton(shape, nw);
  one_iteration(newton, 0, u, y, 1e300);
  REQUIRE(hurdle_test::ok(newton.predict(0, u, h)));
  CHECK(h(0) == Approx(0.6 * 1.5 * 5.25e6 / (5.25e6 + 0.5)).epsilon(1e-12));
  for (int n = 0; n < 200; ++n) one_iteration(newton, 0, u, y, 1e300);
  CHECK(newton.weights().allFinite());
  REQUIRE(hurdle_test::ok(newton.predict(0, u, h)));
  CHECK(h(0) == Approx(0.6).margin(1e-9));
}

TEST_CASE("NLMS with step 1 removes the whole error at the current input", "[predict][nlms]") {
  const GridShape shape{2, 1, 3};
  Nlms::Params params;
  params.step = 1.0;
  params.epsilon = 1e-12;
  Nlms nlms(shape, params);
  Vector u(4), y(2), h(2);
  u << 1.0, 0.5, -2.0, 3.0;
  y << 0.7, -0.1;
  one_iteration(nlms, 0, u, y, nlms.max_rate(0));
  REQUIRE(hurdle_test::ok(nlms.predict(0, u, h)));
  CHECK(h(0) == Approx(0.7).margin(1e-9));
  CHECK(h(1) == Approx(-0.1).margin(1e-9));
}

TEST_CASE("Newton at forgetting lambda removes 1 - lambda of an error at a repeated input", "[predict][newton]") {
  // Steady state for a repeated input u: H = u u^T / (1 - lambda) along u,
  // so u^T P u = 1 - lambda: the fraction one full step removes.
  const GridShape shape{1, 1, 0};  // bias only: u = [1]
  Newton::Params params;
  params.forgetting = 0.5;
  params.regularization = 0.0;
  Newton newton(shape, params);
  Vector u = Vector::Ones(1), y = Vector::Zero(1), h(1);
  for (int n = 0; n < 60; ++n) one_iteration(newton, 0, u, y, 1.0);
  y(0) = 1.0;  // a step in the target
  one_iteration(newton, 0, u, y, 1.0);
  REQUIRE(hurdle_test::ok(newton.predict(0, u, h)));
  CHECK(h(0) == Approx(0.5).epsilon(1e-6));
}

TEST_CASE("Experience follows the Gompertz curve of Eq. 3.20", "[predict][rate]") {
  CHECK(experience(50.0) == Approx(std::exp(-0.1)).epsilon(1e-14));  // 0.9048
  CHECK(experience(0.0) < 1e-300);                                  // exp(-0.1 e^10) = exp(-2202.6)
  CHECK(experience(25.0) == Approx(std::exp(-0.1 * std::exp(5.0))).epsilon(1e-12));  // 3.6e-7
  CHECK(experience(30.0) < 0.005);
  CHECK(experience(100.0) == Approx(1.0 - 0.1 * std::exp(-10.0)).epsilon(1e-9));
}

TEST_CASE("Confidence converges to alpha2 / (1 - alpha1 (1 - e)^2) for a constant error", "[predict][rate]") {
  const GridShape shape{2, 1, 1};
  ConfidenceRate::Params params;  // alpha1 = 0.8, alpha2 = 0.2
  ConfidenceRate rate(shape, params);
  Vector d(2), mu(2);
  d << 0.1, -0.01;
  for (int n = 0; n < 400; ++n) REQUIRE(hurdle_test::ok(rate.update(0, d, 0.4, mu)));
  // e = 0.1:  0.2 / (1 - 0.8 * 0.81)   = 0.2 / 0.352   = 0.568182
  // e = 0.01: 0.2 / (1 - 0.8 * 0.9801) = 0.2 / 0.21592 = 0.926269
  CHECK(rate.confidence()(0) == Approx(0.2 / 0.352).epsilon(1e-9));
  CHECK(rate.confidence()(1) == Approx(0.2 / 0.21592).epsilon(1e-9));
  CHECK(rate.steady_confidence(0.1) == Approx(0.2 / 0.352).epsilon(1e-12));
  // mu = eta (1 - beta) from the confidence before the last update (a fixed point: the same).
  CHECK(mu(0) == Approx(0.4 * (1.0 - 0.2 / 0.352)).epsilon(1e-9));
}

TEST_CASE("Confidence starts at 0 - so the first rate is eta - and one spike barely moves e", "[predict][rate]") {
  const GridShape shape{1, 1, 1};
  ConfidenceRate rate(shape, ConfidenceRate::Params{});
  Vector d = Vector::Constant(1, 0.01), mu(1);
  REQUIRE(hurdle_test::ok(rate.update(0, d, 0.5, mu)));
  CHECK(mu(0) == 0.5);
  for (int n = 0; n < 99; ++n) REQUIRE(hurdle_test::ok(rate.update(0, d, 0.5, mu)));
  const Scalar before = rate.confidence()(0);
  d(0) = 0.3;  // an obstacle spike
  REQUIRE(hurdle_test::ok(rate.update(0, d, 0.5, mu)));
  // With the default window N = 5, e becomes (4 * 0.01 + 0.3) / 5 = 0.068.
  CHECK(rate.mean_error()(0) == Approx(0.068).epsilon(1e-12));
  const Scalar eps = experience(101.0);
  CHECK(rate.confidence()(0) == Approx(0.8 * (1 - 0.068) * (1 - 0.068) * before + 0.2 * eps).epsilon(1e-12));
}

TEST_CASE("A gait change keeps kept_at_gait_change of beta: at 0 the next rate is eta (Eq. 3.17)",
          "[predict][rate][gait]") {
  const GridShape shape{2, 1, 1};
  Vector d(2), mu(2);
  d << 0.01, 0.05;
  auto learned = [&](Scalar kept) {
    ConfidenceRate::Params params;
    params.kept_at_gait_change = kept;
    ConfidenceRate rate(shape, params);
    for (int n = 0; n < 100; ++n) REQUIRE(hurdle_test::ok(rate.update(0, d, 0.4, mu)));
    return rate;
  };
  ConfidenceRate unchanged = learned(1.0);
  const Vector before = unchanged.confidence();
  // After 100 iterations beta is near its fixed point (0.926 and 0.72): well above 0.
  REQUIRE(before.minCoeff() > 0.5);

  ConfidenceRate restarted = learned(0.0);  // the default
  CHECK(ConfidenceRate::Params{}.kept_at_gait_change == 0.0);
  restarted.gait_changed();
  CHECK(restarted.confidence().isZero(0.0));
  REQUIRE(hurdle_test::ok(restarted.update(0, d, 0.4, mu)));
  CHECK(mu(0) == 0.4);  // eta (1 - 0)
  CHECK(mu(1) == 0.4);
  // Eq. 3.18 rebuilds beta from 0: alpha2 eps(101) after one iteration.
  CHECK(restarted.confidence()(0) == Approx(0.2 * experience(101.0)).epsilon(1e-12));

  ConfidenceRate halved = learned(0.5);
  halved.gait_changed();
  CHECK(halved.confidence()(0) == 0.5 * before(0));  // a halving is exact
  REQUIRE(hurdle_test::ok(halved.update(0, d, 0.4, mu)));
  CHECK(mu(1) == Approx(0.4 * (1.0 - 0.5 * before(1))).epsilon(1e-15));

  unchanged.gait_changed();  // 1: the dissertation, beta untouched
  CHECK(unchanged.confidence() == before);
  STATIC_REQUIRE(rate_has_gait_changed_v<ConfidenceRate>);
  STATIC_REQUIRE_FALSE(rate_has_gait_changed_v<ConstantRate>);
}

TEST_CASE("Invalid predictor and schedule parameters are rejected with their names", "[predict][config]") {
  const GridShape shape{2, 2, 2};
  auto message_of = [](auto&& make) -> std::string {
    try {
      make();
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  Lms::Params lp;
  lp.rate_divisor = 0.0;
  CHECK(message_of([&] { Lms(shape, lp); }).find("rate_divisor") != std::string::npos);
  Newton::Params np;
  np.forgetting = 1.5;
  CHECK(message_of([&] { Newton(shape, np); }).find("forgetting") != std::string::npos);
  ConfidenceRate::Params cp;
  cp.alpha1 = 0.7;  // + 0.2 != 1
  CHECK(message_of([&] { ConfidenceRate(shape, cp); }).find("alpha1 + alpha2") != std::string::npos);
  CHECK(message_of([&] { Lms(GridShape{0, 2, 2}, Lms::Params{}); }).find("sensors") != std::string::npos);
  Nlms::Params nl;
  nl.step = 2.0;
  CHECK(message_of([&] { Nlms(shape, nl); }).find("step") != std::string::npos);
}

namespace {
struct MissingLearn {
  struct Params {};
  MissingLearn(const GridShape&, const Params&) {}
  void observe(Index, ConstVectorView) noexcept {}
  void predict(Index, ConstVectorView, VectorView) const noexcept {}
  Scalar max_rate(Index) const noexcept { return 1; }
  const Matrix& weights() const noexcept { return w; }
  template <class V>
  void visit_state(V&) {}
  Matrix w;
};
struct ThrowingPredict : MissingLearn {
  using MissingLearn::MissingLearn;
  void predict(Index, ConstVectorView, VectorView) const {}  // not noexcept
  void learn(Index, ConstVectorView, ConstVectorView, ConstVectorView) noexcept {}
};
}  // namespace

TEST_CASE("Predictor and RateSchedule concepts accept the models and reject impostors", "[predict][concept]") {
  STATIC_REQUIRE(is_predictor_v<Lms>);
  STATIC_REQUIRE(is_predictor_v<Nlms>);
  STATIC_REQUIRE(is_predictor_v<Newton>);
  STATIC_REQUIRE(is_predictor_v<Rls>);
  STATIC_REQUIRE_FALSE(is_predictor_v<MissingLearn>);
  STATIC_REQUIRE_FALSE(is_predictor_v<ThrowingPredict>);
  STATIC_REQUIRE_FALSE(is_predictor_v<int>);
  STATIC_REQUIRE(is_rate_schedule_v<ConstantRate>);
  STATIC_REQUIRE(is_rate_schedule_v<ConfidenceRate>);
  STATIC_REQUIRE_FALSE(is_rate_schedule_v<Lms>);
#if HURDLE_HAS_CONCEPTS
  STATIC_REQUIRE(Predictor<Lms>);
  STATIC_REQUIRE_FALSE(Predictor<MissingLearn>);
  STATIC_REQUIRE(RateSchedule<ConfidenceRate>);
#endif
}

TEST_CASE("forget_add_regularise equals the inverse of lambda H + u u^T + rho e_k e_k^T", "[predict][newton]") {
  // An SPD P = H^{-1}, both triangles filled; the update reads and writes the upper one.
  const Index n = 5;
  Matrix a(n, n);
  a << 2, 0.3, -0.1, 0.2, 0, 0.3, 1.5, 0.4, 0, 0.1, -0.1, 0.4, 1.8, -0.3, 0.2, 0.2, 0, -0.3, 1.2, 0.25, 0, 0.1,
      0.2, 0.25, 0.9;
  const Matrix p0 = a.inverse();
  Vector u(n);
  u << 1.0, 0.4, -0.7, 0.2, 0.9;
  const Scalar lambda = 0.7;
  const Index k = 2;
  for (Scalar rho : {0.0, 0.3}) {
    Matrix p = p0;
    Vector g(n), c(n);
    Scalar bound = std::numeric_limits<Scalar>::infinity();  // unknown: computed from p
    const auto [denom, beta] = detail::forget_add_regularise(p, u, lambda, k, rho, g, c, bound);
    Matrix h = lambda * a + u * u.transpose();
    const Matrix forgotten = h.inverse();
    h(k, k) += rho;
    const Matrix expected = h.inverse();
    for (Index col = 0; col < n; ++col)
      for (Index r = 0; r <= col; ++r) CHECK(p(r, col) == Approx(expected(r, col)).margin(1e-12));
    // The bound it returns covers the new entries, from the old ones and the two rank-1 terms.
    CHECK(bound >= expected.cwiseAbs().maxCoeff() * (1 - 1e-12));
    const Scalar forgotten_max = forgotten.col(k).cwiseAbs().maxCoeff();
    CHECK(bound <= (p0.cwiseAbs().maxCoeff() + (p0 * u).squaredNorm() / (lambda + u.dot(p0 * u))) / lambda +
                       rho * forgotten_max * forgotten_max + 1e-12);
    CHECK(g.isApprox(p0 * u, 1e-13));
    CHECK(denom == Approx(lambda + u.dot(p0 * u)));
    if (rho > 0) {
      CHECK(c.isApprox(forgotten.col(k), 1e-12));
      CHECK(beta == Approx(rho / (1 + rho * forgotten(k, k))));
    } else {
      CHECK(beta == 0.0);
    }
  }
}

TEST_CASE("ConfidenceRate equals Eqs. 3.17-3.19 written out per cell", "[predict][rate]") {
  // The schedule per cell with its own ring of |d|, each iteration checked
  // from the schedule's own previous state, so the tolerance is one
  // iteration's rounding. 5 and 7 cells leave a packet tail; window 3 and
  // 5, 2 phases.
  for (const Index sensors : {Index{5}, Index{7}, Index{10}}) {
    for (const Index window : {Index{3}, Index{5}}) {
      const GridShape shape{sensors, 2, 1};
      ConfidenceRate::Params params;
      params.alpha1 = 0.7;
      params.alpha2 = 0.3;
      params.window = window;
      ConfidenceRate rate(shape, params);
      std::vector<Scalar> beta(shape.cells(), 0.0), e(shape.cells(), 0.0), ring(shape.cells() * window, 0.0);
      std::vector<Scalar> n(2, 0.0);
      std::mt19937 rng(static_cast<unsigned>(41 + sensors + window));
      std::uniform_real_distribution<Scalar> uni(-1.5, 1.5);  // |d| > 1 exercises the clamp of e
      Vector d(sensors), mu(sensors);
      for (int it = 0; it < 120; ++it) {
        const Index j = it % 2;
        for (Index i = 0; i < sensors; ++i) d(i) = it % 11 == 3 ? 0.02 * uni(rng) : uni(rng);
        const Scalar eta = 0.25 + 0.001 * it;
        REQUIRE(hurdle_test::ok(rate.update(j, d, eta, mu)));
        const auto slot = static_cast<Index>(n[j]) % window;
        const Index filled = std::min(static_cast<Index>(n[j]) + 1, window);
        n[j] += 1.0;
        const Scalar refill = params.alpha2 * experience(n[j]);
        for (Index i = 0; i < sensors; ++i) {
          const Index c = j * sensors + i;
          const Scalar expected_mu = eta * (1.0 - beta[c]);
          ring[c * window + slot] = std::abs(d(i));
          Scalar sum = 0.0;
          for (Index r = 0; r < filled; ++r) sum += ring[c * window + r];
          e[c] = std::min(sum / static_cast<Scalar>(filled), 1.0);
          beta[c] = params.alpha1 * (1.0 - e[c]) * (1.0 - e[c]) * beta[c] + refill;
          REQUIRE(mu(i) == Approx(expected_mu).epsilon(1e-15));
          REQUIRE(rate.mean_error()(c) == Approx(e[c]).epsilon(1e-15));
          REQUIRE(rate.confidence()(c) == Approx(beta[c]).epsilon(1e-15));
          beta[c] = rate.confidence()(c);
        }
      }
      CHECK(rate.iterations()(0) == 60.0);
    }
  }
}

TEST_CASE("affine_predict and affine_step are Eq. 3.3 and the rank-1 step W_j += u (mu .* d)^T", "[predict][lms]") {
  // Per cell and input, at sizes with a packet tail: 5, 7 and 10 cells,
  // 9 and 11 inputs; each phase checked from the grid's own weights.
  std::mt19937 rng(23);
  std::uniform_real_distribution<Scalar> uni(-1.0, 1.0);
  for (const Index sensors : {Index{5}, Index{7}, Index{10}}) {
    for (const Index features : {Index{8}, Index{10}}) {
      const GridShape shape{sensors, 3, features};
      const Index n = shape.inputs();
      Matrix w(n, shape.cells());
      for (Index c = 0; c < w.cols(); ++c) {
        for (Index k = 0; k < n; ++k) w(k, c) = uni(rng);
      }
      Matrix expected_w = w;
      const Vector u = random_input(rng, features);
      Vector mu(sensors), d(sensors), step(sensors), h(sensors);
      for (Index i = 0; i < sensors; ++i) {
        mu(i) = 0.1 + 0.01 * static_cast<Scalar>(i);
        d(i) = uni(rng);
      }
      for (Index j = 0; j < 3; ++j) {
        detail::affine_predict(w, sensors, j, u, h);
        const Scalar largest = detail::capped_rate_times_error(mu, d, detail::kMaxStepFraction, step);
        CHECK(largest == step.cwiseAbs().maxCoeff());
        detail::affine_step(w, sensors, j, u, step);
        for (Index i = 0; i < sensors; ++i) {
          const Index c = j * sensors + i;
          Scalar sum = 0.0;
          for (Index k = 0; k < n; ++k) sum += expected_w(k, c) * u(k);
          REQUIRE(h(i) == Approx(sum).margin(1e-14));
          const Scalar s = mu(i) * d(i);
          REQUIRE(step(i) == s);
          for (Index k = 0; k < n; ++k) expected_w(k, c) += s * u(k);
        }
        for (Index c = 0; c < w.cols(); ++c) {
          for (Index k = 0; k < n; ++k) REQUIRE(w(k, c) == Approx(expected_w(k, c)).margin(1e-15));
        }
        expected_w = w;
      }
    }
  }
}
