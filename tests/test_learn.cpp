// SPDX-License-Identifier: MIT
/// @file
/// Learning-map tests: STM dynamics, weight learning, synapses and bl against closed forms and hand-worked sequences.

// Eigen's allocation check is an eigen_assert, compiled out under NDEBUG; count
// failed assertions ourselves so the no-allocation test also holds in Release.
#define EIGEN_RUNTIME_NO_MALLOC
namespace hurdle_test {
inline int eigen_assert_failures = 0;
}
#define eigen_assert(x)                               \
  do {                                                \
    if (!(x)) ++::hurdle_test::eigen_assert_failures; \
  } while (false)

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>
#include <random>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hurdle/learn/stm_map.hpp"
#include "support/status.hpp"
#include "support/catch.hpp"

using hurdle::GridShape;
using hurdle::Index;
using hurdle::Scalar;
using hurdle::Status;
using hurdle::Readout;
using hurdle::SignalSign;
using hurdle::StmMap;
using hurdle::WeightUpdate;
using hurdle::Vector;
using hurdle_test::Approx;

namespace {

Vector vec(std::initializer_list<Scalar> values) {
  Vector v(static_cast<Index>(values.size()));
  Index k = 0;
  for (Scalar x : values) v[k++] = x;
  return v;
}

void run(StmMap& m, Index j, Scalar dt, int ticks) {
  for (int t = 0; t < ticks; ++t) REQUIRE(hurdle_test::ok(m.integrate(j, dt)));
}

/// Overwrites one Vector member through the non-const visit_state (as a loader would).
void set_member(StmMap& m, const std::string& name, const Vector& value) {
  m.visit_state([&](const char* member_name, auto& member, auto&&...) {
    if constexpr (std::is_same_v<std::decay_t<decltype(member)>, Vector>) {
      if (name == member_name) member = value;
    }
  });
}

/// A map whose activation follows o within one tick (tau_act << dt), so
/// the STM cells see a step input and (3.25) has a closed-form solution.
StmMap::Params instant_activation() {
  StmMap::Params p;
  p.tau_act = 1e-6;
  return p;
}

std::string config_message(const StmMap::Params& p, GridShape shape = GridShape{2, 2, 0}) {
  try {
    StmMap m(shape, p);
  } catch (const hurdle::ConfigError& e) {
    return e.what();
  }
  return "";
}

bool mentions(const std::string& message, const char* a, const char* b = "") {
  return message.find(a) != std::string::npos && message.find(b) != std::string::npos;
}

}  // namespace

TEST_CASE("activation cells follow the held novelty with tau_act (3.24)", "[learn][stm]") {
  StmMap::Params p;
  p.tau_act = 0.1;
  StmMap m(GridShape{1, 2, 0}, p);
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({-0.8}))));  // magnitude taken: o = 0.8
  CHECK(m.held_novelty()[0] == 0.8);
  // Exact solution x_act(t) = o (1 - e^{-t / tau_act}); the robot is in
  // phase 1 meanwhile: phase 0's cells are integrated all the same.
  run(m, 1, 1e-3, 100);
  CHECK(m.activation()[0] == Approx(0.8 * (1 - std::exp(-1.0))).epsilon(1e-12));  // 0.505696
  run(m, 1, 1e-3, 200);
  CHECK(m.activation()[0] == Approx(0.8 * (1 - std::exp(-3.0))).epsilon(1e-12));  // 0.760170
  CHECK(m.activation()[1] == 0.0);
  // o is held until phase 0's next set_novelty; setting phase 1 leaves it.
  REQUIRE(hurdle_test::ok(m.set_novelty(1, vec({0.5}))));
  CHECK(m.held_novelty()[0] == 0.8);
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({0.0}))));
  const Scalar a0 = m.activation()[0];
  run(m, 0, 1e-3, 50);
  CHECK(m.activation()[0] == Approx(a0 * std::exp(-0.5)).epsilon(1e-12));
  CHECK(m.activation()[1] == Approx(0.5 * (1 - std::exp(-0.5))).epsilon(1e-12));
}

TEST_CASE("STM rises with tau ~ 1 s and decays with tau ~ 3 s - as (3.26) predicts", "[learn][stm]") {
  StmMap m(GridShape{2, 1, 0}, instant_activation());
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({1.0, 0.0}))));
  // Rise: x_act = 1 from the first tick; while 1 - x_stm > 0.3, d > 30 and
  // tau_stm = 1 + 2 / (1 + e^d) = 1 to 1e-12, so x_stm(t) = 1 - e^{-t}.
  run(m, 0, 1e-3, 500);
  CHECK(m.memory()[0] == Approx(1 - std::exp(-0.5)).epsilon(1e-9));  // 0.393469
  run(m, 0, 1e-3, 500);
  const Scalar peak = m.memory()[0];
  CHECK(peak == Approx(1 - std::exp(-1.0)).epsilon(1e-9));  // 0.632121
  // A symmetric tau = 3 would have reached only 1 - e^{-1/3} = 0.28.
  CHECK(peak > 2 * (1 - std::exp(-1.0 / 3.0)));
  CHECK(m.memory()[1] == 0.0);

  // Decay: o = 0, x_act = 0 from the next tick; d = -100 x_stm < -30 and
  // tau_stm = 3 to 1e-12, so x_stm(t) = peak e^{-t/3}: one and two 1 s
  // strides after the detection the memory still holds 0.453 and 0.325.
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({0.0, 0.0}))));
  run(m, 0, 1e-3, 1000);
  CHECK(m.memory()[0] == Approx(peak * std::exp(-1.0 / 3.0)).epsilon(1e-9));
  CHECK(m.memory()[0] == Approx(0.452934).epsilon(1e-5));
  run(m, 0, 1e-3, 1000);
  CHECK(m.memory()[0] == Approx(peak * std::exp(-2.0 / 3.0)).epsilon(1e-9));
  CHECK(m.memory()[0] == Approx(0.3245415).epsilon(1e-5));
  CHECK(m.activation()[0] == 0.0);
}

TEST_CASE("a decayed memory comes to rest at memory_floor", "[learn][stm]") {
  StmMap m(GridShape{1, 1, 0}, instant_activation());
  set_member(m, "memory", vec({1.0}));
  // With x_act = 0, dx/dt = -x / tau(x), tau(x) = 1 + 2 / (1 + e^{-100 x}),
  // so reaching x = 1e-9 from 1 takes the integral of tau(u) du over
  // u = ln x in [ln 1e-9, 0]: 46.18 s (Simpson's rule, by hand-written script).
  run(m, 0, 1e-3, 45680);
  // 0.5 s before: 1e-9 e^{0.5 / 2} (tau -> 2 s as x -> 0).
  CHECK(m.memory()[0] == Approx(1e-9 * std::exp(0.5 / 2.0)).epsilon(0.01));
  run(m, 0, 1e-3, 1000);
  CHECK(m.memory()[0] == 0.0);

  StmMap::Params keep = instant_activation();
  keep.memory_floor = 0;
  StmMap tail(GridShape{1, 1, 0}, keep);
  set_member(tail, "memory", vec({1.0}));
  run(tail, 0, 1e-3, 46680);
  CHECK(tail.memory()[0] > 0.0);
  CHECK(tail.memory()[0] == Approx(1e-9 * std::exp(-0.5 / 2.0)).epsilon(0.01));
}

TEST_CASE("stm_time_scale stretches tau_stm - rise and decay constants can be set apart", "[learn][stm]") {
  StmMap::Params p = instant_activation();
  p.stm_time_scale = 2.0;
  p.stm_tau_decay = 6.0;
  StmMap m(GridShape{1, 1, 0}, p);
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({1.0}))));
  run(m, 0, 5e-3, 200);  // 1 s with tau = 2 * 1
  const Scalar peak = m.memory()[0];
  CHECK(peak == Approx(1 - std::exp(-0.5)).epsilon(1e-9));
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({0.0}))));
  run(m, 0, 5e-3, 200);  // 1 s with tau = 2 * 6
  CHECK(m.memory()[0] == Approx(peak * std::exp(-1.0 / 12.0)).epsilon(1e-9));
}

TEST_CASE("the STM step is exact for any dt: 0.5 ms and 5 ms ticks agree", "[learn][stm]") {
  StmMap fine(GridShape{1, 1, 0}, instant_activation());
  StmMap coarse(GridShape{1, 1, 0}, instant_activation());
  REQUIRE(hurdle_test::ok(fine.set_novelty(0, vec({1.0}))));
  REQUIRE(hurdle_test::ok(coarse.set_novelty(0, vec({1.0}))));
  run(fine, 0, 5e-4, 1000);
  run(coarse, 0, 5e-3, 100);
  // Both 0.5 s after a step: the exponential step is the closed form of a
  // constant-tau segment, so the tick size does not enter.
  CHECK(fine.memory()[0] == Approx(1 - std::exp(-0.5)).epsilon(1e-9));
  CHECK(coarse.memory()[0] == Approx(1 - std::exp(-0.5)).epsilon(1e-9));
}

TEST_CASE("the logistic of (3.26) cannot overflow", "[learn][stm]") {
  StmMap::Params p = instant_activation();
  p.stm_steepness = 1e9;
  StmMap m(GridShape{1, 1, 0}, p);
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({1e6}))));
  run(m, 0, 1e-3, 100);
  CHECK(std::isfinite(m.memory()[0]));
  CHECK(m.memory()[0] == Approx(1e6 * (1 - std::exp(-0.1))).epsilon(1e-9));
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({0.0}))));
  run(m, 0, 1e-3, 300);
  CHECK(std::isfinite(m.memory()[0]));
  CHECK(m.memory()[0] == Approx(1e6 * (1 - std::exp(-0.1)) * std::exp(-0.1)).epsilon(1e-9));
}

TEST_CASE("a tick thousands of times tau_stm puts the memory on the activation", "[learn][stm]") {
  // T_s = 1e-6 s: tau_stm <= 3e-6 s, so a 10 ms tick is y = dt / tau_stm
  // >= 3333 and e^{-y} = 0 in double: after every tick x_stm = x_act. The
  // activation is the exact linear step, x_act = 1 - e^{-n dt / tau_act}.
  StmMap::Params p;
  p.stm_time_scale = 1e-6;
  StmMap m(GridShape{2, 1, 0}, p);
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({1.0, 0.25}))));
  for (int n = 1; n <= 20; ++n) {
    REQUIRE(hurdle_test::ok(m.integrate(0, 0.01)));
    const Scalar rise = 1 - std::exp(-0.01 * n / 0.05);
    REQUIRE(m.activation()[0] == Approx(rise).epsilon(1e-12));
    REQUIRE(m.memory()[0] == Approx(rise).epsilon(1e-12));
    REQUIRE(m.memory()[1] == Approx(0.25 * rise).epsilon(1e-12));
  }
  // And down again: 0.2 s after o drops to 0, x_act = x_stm = a e^{-4}.
  const Scalar top = m.activation()[0];
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({0.0, 0.0}))));
  run(m, 0, 0.01, 20);
  CHECK(m.memory()[0] == Approx(top * std::exp(-4.0)).epsilon(1e-12));
  CHECK(m.memory()[1] == Approx(0.25 * top * std::exp(-4.0)).epsilon(1e-12));
}

TEST_CASE("hand-computed weight updates (3.28) and per-phase normalisation", "[learn][weights]") {
  StmMap::Params p;
  p.alpha_stm = 0.5;
  p.c = 0.1;
  p.cooldown = 0;
  StmMap m(GridShape{2, 3, 0}, p);
  // Memory, flat index j * 2 + i: phase 0 (0.4, 0.2), phase 1 (0, 0.5), phase 2 (0, 0).
  set_member(m, "memory", vec({0.4, 0.2, 0.0, 0.5, 0.0, 0.0}));

  // delta = +1 from w = 0: dw = x c alpha = 0.05 x -> (0.02, 0.01), (0, 0.025);
  // normalised (2, 1)/sqrt(5) and (0, 1); phase 2 stays 0 (all-zero: skipped).
  REQUIRE(m.learn(+1));
  const Vector& w = m.weights();
  CHECK(w[0] == Approx(2 / std::sqrt(5.0)));
  CHECK(w[1] == Approx(1 / std::sqrt(5.0)));
  CHECK(w[2] == 0.0);
  CHECK(w[3] == Approx(1.0));
  CHECK(w[4] == 0.0);
  CHECK(w[5] == 0.0);

  // delta = -1: w00 = 0.894427 - 0.4 (0.894427 + 0.1) 0.5 = 0.695542,
  // w10 = 0.447214 - 0.2 (0.447214 + 0.1) 0.5 = 0.392492, norm 0.798642
  // -> (0.870906, 0.491450); w11 = 1 - 0.5 (1.1) 0.5 = 0.725 -> 1.
  REQUIRE(m.learn(-1));
  CHECK(w[0] == Approx(0.870906).epsilon(1e-5));
  CHECK(w[1] == Approx(0.491450).epsilon(1e-5));
  CHECK(w[2] == 0.0);
  CHECK(w[3] == Approx(1.0));
  CHECK(w.segment(0, 2).norm() == Approx(1.0));

  // delta = -1 with phase 1's memory (1, 1): w01 = 0 - 1 (0 + 0.1) 0.5 = -0.05,
  // w11 = 1 - 1 (1.1) 0.5 = 0.45, norm 0.452769 -> (-0.110432, 0.993884);
  // phase 0: (0.676725, 0.432303) / 0.803022 = (0.842723, 0.538348).
  set_member(m, "memory", vec({0.4, 0.2, 1.0, 1.0, 0.0, 0.0}));
  REQUIRE(m.learn(-1));
  CHECK(w[0] == Approx(0.842723).epsilon(1e-5));
  CHECK(w[1] == Approx(0.538348).epsilon(1e-5));
  CHECK(w[2] == Approx(-0.110432).epsilon(1e-5));
  CHECK(w[3] == Approx(0.993884).epsilon(1e-5));
  CHECK(w[4] == 0.0);
  CHECK(w[5] == 0.0);
  // s_j = sum_i w_ij |x_stm_ij| (3.29): 0.842723 * 0.4 + 0.538348 * 0.2 = 0.444759.
  CHECK(m.synapse(0) == Approx(0.444759).epsilon(1e-5));
  CHECK(m.synapse(1) == Approx(-0.110432 + 0.993884).epsilon(1e-5));
  CHECK(m.synapse(2) == 0.0);

  // delta = +1 on the negative w01 = -0.110432: the step grows with |w|,
  // dw01 = 1 (0.110432 + 0.1) 0.5 = 0.105216 -> -0.005216, dw11 = (1.093884)
  // 0.5 -> 1.540826, norm 1.540835 -> (-0.003385, 0.999994); phase 0:
  // (1.031268, 0.602183) / 1.194210 = (0.863557, 0.504252).
  REQUIRE(m.learn(+1));
  CHECK(w[0] == Approx(0.863557).epsilon(1e-5));
  CHECK(w[1] == Approx(0.504252).epsilon(1e-5));
  CHECK(w[2] == Approx(-0.003385).epsilon(1e-3));
  CHECK(w[3] == Approx(0.999994).epsilon(1e-6));
}

TEST_CASE("a weight update past double's range keeps its direction (3.27-3.28)", "[learn][weights]") {
  // Memory (0.4, 0.2), w = 0, c = 0.1: dw = alpha 0.1 (0.4, 0.2) points along
  // (2, 1) whatever alpha is, so unit normalisation gives (2, 1) / sqrt(5).
  // With alpha = 1e300 the squares of dw (1e597) overflow and with
  // alpha = 1e-200 they underflow (1e-403); neither may lose the direction.
  for (const Scalar alpha : {1e300, 1e-200}) {
    StmMap::Params p;
    p.alpha_stm = alpha;
    p.cooldown = 0;
    StmMap m(GridShape{2, 1, 0}, p);
    set_member(m, "memory", vec({0.4, 0.2}));
    REQUIRE(m.learn(+1));
    CHECK(m.weights()[0] == Approx(2 / std::sqrt(5.0)).epsilon(1e-12));
    CHECK(m.weights()[1] == Approx(1 / std::sqrt(5.0)).epsilon(1e-12));
  }
  // alpha = 1e300 and memory (1e10, 1): dw0 = 1e300 1e10 0.1 = 1e309 is past
  // DBL_MAX itself; the unit vector along (1e10, 1) is (1 - 5e-21, 1e-10).
  StmMap::Params p;
  p.alpha_stm = 1e300;
  p.cooldown = 0;
  StmMap m(GridShape{2, 1, 0}, p);
  set_member(m, "memory", vec({1e10, 1.0}));
  REQUIRE(m.learn(-1));
  CHECK(m.weights()[0] == Approx(-1.0).epsilon(1e-15));
  CHECK(m.weights()[1] == Approx(-1e-10).epsilon(1e-12));
  // Once more, from w = (-1, -1e-10): dw = 1e300 (1e10 (1 + 0.1), 1 (1e-10 + 0.1)),
  // w + dw = (1.1e310, 1.000000001e299): along (1, 9.09090910e-12).
  REQUIRE(m.learn(+1));
  CHECK(m.weights()[0] == Approx(1.0).epsilon(1e-15));
  CHECK(m.weights()[1] == Approx((0.1 + 1e-10) / 1.1e10).epsilon(1e-12));
}

TEST_CASE("a weight norm range at DBL_MAX rescales without overflowing", "[learn][weights]") {
  // min = max weight norm = DBL_MAX: after a signal on memory (0.4, 0.2)
  // w_0 must be DBL_MAX (2, 1) / sqrt(5); the factor DBL_MAX / ||dw||
  // (||dw|| = 0.0224 with alpha 5, c 0.1: dw = 0.5 (0.4, 0.2)) is past DBL_MAX.
  const Scalar largest = std::numeric_limits<Scalar>::max();
  StmMap::Params p;
  p.min_weight_norm = p.max_weight_norm = largest;
  p.cooldown = 0;
  StmMap m(GridShape{2, 1, 0}, p);
  set_member(m, "memory", vec({0.4, 0.2}));
  REQUIRE(m.learn(+1));
  CHECK(m.weights()[0] == Approx(largest / std::sqrt(5.0) * 2).epsilon(1e-12));
  CHECK(m.weights()[1] == Approx(largest / std::sqrt(5.0)).epsilon(1e-12));
  // A second signal: dw_i = 5 m_i (|w_i| + c) = (2 w_0, w_1) to 1e-308, so
  // w + dw = (3 w_0, 2 w_1), along (6, 2): (3, 1) / sqrt(10) at norm DBL_MAX,
  // though w + dw itself (2.7 DBL_MAX) overflows.
  REQUIRE(m.learn(+1));
  CHECK(m.weights()[0] == Approx(largest / std::sqrt(10.0) * 3).epsilon(1e-12));
  CHECK(m.weights()[1] == Approx(largest / std::sqrt(10.0)).epsilon(1e-12));
}

TEST_CASE("s_j and bl saturate at DBL_MAX instead of overflowing (3.29-3.30)", "[learn][stm]") {
  // w = (0.6, 0.8), memories 1.5e308: s = 0.6 1.5e308 + 0.8 1.5e308 = 2.1e308
  // is past DBL_MAX = 1.797e308, so s saturates there, and one 1 ms tick
  // from bl = 0 with tau_bl = 0.2 s gives bl = DBL_MAX (1 - e^{-0.005}).
  const Scalar largest = std::numeric_limits<Scalar>::max();
  StmMap m(GridShape{2, 1, 0}, StmMap::Params{});
  set_member(m, "weights", vec({0.6, 0.8}));
  set_member(m, "memory", vec({1.5e308, 1.5e308}));
  CHECK(m.synapse(0) == largest);
  REQUIRE(hurdle_test::ok(m.integrate(0, 1e-3)));
  const Scalar e = std::exp(-0.005);
  CHECK(m.output() == Approx(largest * (1 - e)).epsilon(1e-12));
  // From bl = -DBL_MAX, bl - s = -2 DBL_MAX overflows; the step is still
  // s (1 - e) + bl e = DBL_MAX (1 - 2 e) = -0.990025 DBL_MAX.
  m.visit_state([&](const char* name, auto& member, auto&&...) {
    if constexpr (std::is_same_v<std::decay_t<decltype(member)>, Scalar>) {
      if (std::string(name) == "bl") member = -largest;
    }
  });
  set_member(m, "memory", vec({1.5e308, 1.5e308}));
  REQUIRE(hurdle_test::ok(m.integrate(0, 1e-3)));
  CHECK(m.output() == Approx(largest * (1 - 2 * e)).epsilon(1e-12));
}

TEST_CASE("weight norm range: the floor keeps one-shot learning - the cap lets repeated signals grow w_j",
          "[learn][weights]") {
  StmMap::Params p;
  p.alpha_stm = 0.5;
  p.c = 0.1;
  p.cooldown = 0;
  p.max_weight_norm = 2;
  StmMap m(GridShape{2, 1, 0}, p);
  set_member(m, "memory", vec({0.4, 0.2}));
  const Vector& w = m.weights();

  // +1 from w = 0: dw = x c alpha = (0.02, 0.01), norm 0.0224 < 1: raised
  // to the floor, (2, 1) / sqrt(5), exactly as with unit normalisation.
  REQUIRE(m.learn(+1));
  CHECK(w[0] == Approx(2 / std::sqrt(5.0)));
  CHECK(w[1] == Approx(1 / std::sqrt(5.0)));
  // +1 again: w0 = 0.894427 + 0.4 (0.994427) 0.5 = 1.093313, w1 = 0.447214 +
  // 0.2 (0.547214) 0.5 = 0.501935, norm 1.203026 in [1, 2]: kept, the
  // response to this memory grows (unit norm would rescale it back to 1).
  REQUIRE(m.learn(+1));
  CHECK(w[0] == Approx(1.093313).epsilon(1e-5));
  CHECK(w[1] == Approx(0.501935).epsilon(1e-5));
  CHECK(m.synapse(0) == Approx(1.093313 * 0.4 + 0.501935 * 0.2).epsilon(1e-5));
  // Two more: norms 1.445734, 1.736069; the fifth would reach 2.1346 and is
  // capped at 2, (1.883348, 0.673052) (worked by hand from (3.28)).
  REQUIRE(m.learn(+1));
  CHECK(w.norm() == Approx(1.445734).epsilon(1e-5));
  REQUIRE(m.learn(+1));
  CHECK(w.norm() == Approx(1.736069).epsilon(1e-5));
  REQUIRE(m.learn(+1));
  CHECK(w.norm() == Approx(2.0));
  CHECK(w[0] == Approx(1.883348).epsilon(1e-5));
  CHECK(w[1] == Approx(0.673052).epsilon(1e-5));
  // -1 signals shrink it again: 1.601601, 1.282271, 1.026146, then 0.820546, below the
  // floor and raised back to norm 1.
  REQUIRE(m.learn(-1));
  CHECK(w.norm() == Approx(1.601601).epsilon(1e-5));
  for (int k = 0; k < 3; ++k) REQUIRE(m.learn(-1));
  CHECK(w.norm() == Approx(1.0));
  CHECK(w[0] > 0);
  CHECK(w[1] > 0);
}

TEST_CASE("weight norm range: min > 1 scales the first signal up - bad ranges are refused", "[learn][weights]") {
  StmMap::Params p;
  p.min_weight_norm = 3;
  p.max_weight_norm = 3;
  p.cooldown = 0;
  StmMap m(GridShape{2, 1, 0}, p);
  set_member(m, "memory", vec({0.3, 0.4}));
  REQUIRE(m.learn(-1));
  // Any first signal is parallel to the memory: -(0.3, 0.4) / 0.5 * 3.
  CHECK(m.weights()[0] == Approx(-1.8));
  CHECK(m.weights()[1] == Approx(-2.4));
  CHECK(m.synapse(0) == Approx(-1.8 * 0.3 - 2.4 * 0.4));

  StmMap::Params bad;
  bad.max_weight_norm = 0.5;
  CHECK(mentions(config_message(bad), "max_weight_norm", ">= min_weight_norm"));
  bad = StmMap::Params{};
  bad.min_weight_norm = 0;
  CHECK(mentions(config_message(bad), "min_weight_norm", "> 0"));
  bad = StmMap::Params{};
  bad.max_weight_norm = std::numeric_limits<Scalar>::infinity();
  CHECK(mentions(config_message(bad), "max_weight_norm", "finite"));
}

TEST_CASE("end to end: a held pattern is learned and bl converges to s_j with tau_bl (3.30)", "[learn][bl]") {
  StmMap::Params p;
  p.tau_act = 0.01;
  p.tau_bl = 0.2;
  p.cooldown = 0;
  for (const Scalar dt : {5e-4, 5e-3}) {
    CAPTURE(dt);
    StmMap m(GridShape{2, 2, 0}, p);
    REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({0.3, -0.4}))));
    REQUIRE(hurdle_test::ok(m.set_novelty(1, vec({0.0, 0.0}))));
    // 60 s: activation and memory settle on (0.3, 0.4) (tau_stm -> 2 s near
    // equilibrium, so the gap is below 0.4 e^{-30}).
    run(m, 0, dt, static_cast<int>(std::lround(60.0 / dt)));
    CHECK(m.memory()[0] == Approx(0.3).epsilon(1e-10));
    CHECK(m.memory()[1] == Approx(0.4).epsilon(1e-10));
    CHECK(m.output() == 0.0);  // no weights yet: s = 0

    // From w = 0, delta = +1 gives w_0 = (0.3, 0.4) / 0.5 = (0.6, 0.8), so
    // s_0 = 0.6 * 0.3 + 0.8 * 0.4 = 0.5; phase 1 has no memory and stays 0.
    REQUIRE(m.learn(+1));
    CHECK(m.weights()[0] == Approx(0.6).epsilon(1e-9));
    CHECK(m.weights()[1] == Approx(0.8).epsilon(1e-9));
    CHECK(m.synapse(0) == Approx(0.5).epsilon(1e-9));
    CHECK(m.synapse(1) == 0.0);
    // bl(t) = s (1 - e^{-t / tau_bl}).
    run(m, 0, dt, static_cast<int>(std::lround(0.2 / dt)));
    CHECK(m.output() == Approx(0.5 * (1 - std::exp(-1.0))).epsilon(1e-8));  // 0.316060
    run(m, 0, dt, static_cast<int>(std::lround(0.8 / dt)));
    const Scalar bl1 = m.output();
    CHECK(bl1 == Approx(0.5 * (1 - std::exp(-5.0))).epsilon(1e-8));  // 0.496631
    // In phase 1, s_1 = 0: bl decays as bl1 e^{-t / tau_bl}.
    run(m, 1, dt, static_cast<int>(std::lround(0.4 / dt)));
    CHECK(m.output() == Approx(bl1 * std::exp(-2.0)).epsilon(1e-8));
  }
}

TEST_CASE("Readout::stride: bl follows every phase's memories summed, whatever the phase", "[learn][bl]") {
  // Phase sums by hand: 0.6 * 0.1 + 0.8 * 0.2 = 0.22, 1 * 0.3 + 0 * 0.4 =
  // 0.3, 0 (no weights): 0.52 over the stride.
  for (const Readout readout : {Readout::phase, Readout::stride}) {
    StmMap::Params p;
    p.readout = readout;
    p.tau_bl = 0.2;
    StmMap m(GridShape{2, 3, 0}, p);
    set_member(m, "weights", vec({0.6, 0.8, 1.0, 0.0, 0.0, 0.0}));
    set_member(m, "memory", vec({0.1, 0.2, 0.3, 0.4, 0.5, 0.5}));
    const bool stride = readout == Readout::stride;
    CHECK(m.synapse(0) == Approx(stride ? 0.52 : 0.22).epsilon(1e-12));
    CHECK(m.synapse(1) == Approx(stride ? 0.52 : 0.3).epsilon(1e-12));
    CHECK(m.synapse(2) == Approx(stride ? 0.52 : 0.0).margin(1e-15));
    CHECK(m.phase_synapse(2) == 0.0);
    // One 1 ms tick in phase 2 moves bl from 0 by s (1 - e^{-dt / tau_bl})
    // (the memory's decay within the tick is second order: < 1e-3 relative).
    REQUIRE(hurdle_test::ok(m.integrate(2, 1e-3)));
    CHECK(m.output() == Approx((stride ? 0.52 : 0.0) * (1 - std::exp(-1e-3 / 0.2))).epsilon(1e-3).margin(1e-15));
  }
}

TEST_CASE("SignalSign::response: a signal grows the present response, whichever its delta", "[learn][weights]") {
  // w_0 = (0.6, 0.8), x_stm = (0.3, 0.4): response 0.5 > 0. By hand, with
  // alpha 5, c 0.1 and the norm free in [1, 8] (Eq. 3.28):
  //   +1: (0.6 + 5 0.3 0.7, 0.8 + 5 0.4 0.9) = (1.65, 2.6), norm 3.08, kept;
  //   -1: (0.6 - 1.05, 0.8 - 1.8) = (-0.45, -1.0), norm 1.10, kept.
  StmMap::Params p;
  p.max_weight_norm = 8;
  for (const SignalSign sign : {SignalSign::touch, SignalSign::response}) {
    CAPTURE(static_cast<int>(sign));
    p.signal_sign = sign;
    StmMap m(GridShape{2, 1, 0}, p);
    set_member(m, "weights", vec({0.6, 0.8}));
    set_member(m, "memory", vec({0.3, 0.4}));
    REQUIRE(m.learn(-1));
    const bool grown = sign == SignalSign::response;
    CHECK(m.weights()[0] == Approx(grown ? 1.65 : -0.45).epsilon(1e-12));
    CHECK(m.weights()[1] == Approx(grown ? 2.6 : -1.0).epsilon(1e-12));
  }
  // No response yet (w = 0): the signal's own delta, -c alpha x = (-0.15,
  // -0.2), rescaled to the floor's unit norm: (-0.6, -0.8).
  p.signal_sign = SignalSign::response;
  StmMap fresh(GridShape{2, 1, 0}, p);
  set_member(fresh, "memory", vec({0.3, 0.4}));
  REQUIRE(fresh.learn(-1));
  CHECK(fresh.weights()[0] == Approx(-0.6).epsilon(1e-12));
  CHECK(fresh.weights()[1] == Approx(-0.8).epsilon(1e-12));
}

TEST_CASE("WeightUpdate::projection moves the present response by g response_step, up to max_response",
          "[learn][weights][projection]") {
  // Two phases of two sensors, phase readout (k = n_p = 2). Memory m = (0.3,
  // 0.4 | 0, 0): ||m||^2 = 0.25; floor 0.05 adds 0.0025. By hand:
  //   r = w . m / 2 = 0; +1 with g 2, step 0.01: r' = 0.02,
  //   w += 0.02 * 2 / 0.2525 * m = 0.158416 m = (0.047525, 0.063366 | 0, 0),
  //   so r = 0.158416 * 0.25 / 2 = 0.019802 (0.02 * 0.25 / 0.2525).
  StmMap::Params p;
  p.weight_update = WeightUpdate::projection;
  p.response_step = 0.01;
  p.max_response = 0.05;
  p.cooldown = 0;
  StmMap m(GridShape{2, 2, 0}, p);
  set_member(m, "memory", vec({0.3, 0.4, 0, 0}));
  set_member(m, "weights", vec({0, 0, 0.7, -0.2}));
  REQUIRE(m.learn(+1, 2));
  const Scalar f = 0.02 * 2 / 0.2525;
  CHECK(m.weights()[0] == Approx(0.3 * f).epsilon(1e-12));
  CHECK(m.weights()[1] == Approx(0.4 * f).epsilon(1e-12));
  // Cells without memory keep their weights: another pattern's learning stays.
  CHECK(m.weights()[2] == 0.7);
  CHECK(m.weights()[3] == -0.2);
  const auto response = [&] { return m.weights().dot(m.memory()) / 2; };
  CHECK(response() == Approx(0.02 * 0.25 / 0.2525).epsilon(1e-12));

  SECTION("repeated signals stop at max_response; asking for more changes nothing") {
    // Each +1 with g 2 adds 0.019802 until r' would pass 0.05: then r' = 0.05
    // exactly (the floor shrinks that last step too: 0.05 - r times 0.25 / 0.2525).
    for (int n = 0; n < 3; ++n) REQUIRE(m.learn(+1, 2));
    CHECK(response() < 0.05);
    CHECK(response() > 0.049);
    for (int n = 0; n < 20; ++n) REQUIRE(m.learn(+1, 2));
    CHECK(response() == Approx(0.05).epsilon(1e-6));
    const Vector saturated = m.weights();
    set_member(m, "weights", Vector(saturated + Vector::Unit(4, 0) * 0.2));  // r = 0.08 > R
    const Vector beyond = m.weights();
    REQUIRE(m.learn(+1, 2));
    CHECK(m.weights() == beyond);  // a signal asking for more of a saturated response: no change
    REQUIRE(m.learn(-1, 1));       // the other way it moves: 0.08 - 0.01 0.25 / 0.2525
    CHECK(response() == Approx(0.08 - 0.01 * 0.25 / 0.2525).epsilon(1e-9));
  }
  SECTION("Readout::stride: k = 1, the response is w . m itself") {
    p.readout = Readout::stride;
    StmMap s(GridShape{2, 2, 0}, p);
    set_member(s, "memory", vec({0.3, 0.4, 0, 0}));
    REQUIRE(s.learn(-1, 1));
    CHECK(s.weights().dot(s.memory()) == Approx(-0.01 * 0.25 / 0.2525).epsilon(1e-12));
  }
  SECTION("the norm cap still bounds each phase") {
    p.min_weight_norm = 0.01;  // the floor does not act under projection; it must not exceed the cap
    p.max_weight_norm = 0.05;
    p.max_response = 1;
    StmMap c(GridShape{2, 2, 0}, p);
    set_member(c, "memory", vec({0.3, 0.4, 0, 0}));
    REQUIRE(c.learn(+1, 2));  // f m has norm 0.158416 * 0.5 = 0.079 > 0.05
    CHECK(c.weights().head(2).norm() == Approx(0.05).epsilon(1e-12));
    CHECK(c.weights()[1] / c.weights()[0] == Approx(0.4 / 0.3).epsilon(1e-12));
  }
  SECTION("no memory: accepted, nothing to change") {
    StmMap e(GridShape{2, 2, 0}, p);
    REQUIRE(e.learn(+1, 1));
    CHECK(e.weights().isZero(0.0));
  }
}

TEST_CASE("WeightUpdate::projection: patterns that share a cell learn opposite changes", "[learn][weights][projection]") {
  // A = (1, 1, 0) / 10 wants +0.02, B = (0, 1, 1) / 10 wants -0.02 (stride
  // readout, floor 0). Alternating projections (Kaczmarz) converge to the
  // weights that give both exactly, since A and B are independent; Eq. 3.28
  // with the unit norm cannot: its response to each is bounded by ||m|| and
  // the signals keep turning the one w.
  StmMap::Params p;
  p.weight_update = WeightUpdate::projection;
  p.readout = Readout::stride;
  p.response_step = 0.01;
  p.projection_floor = 0;
  p.cooldown = 0;
  StmMap m(GridShape{3, 1, 0}, p);
  const Vector a = vec({0.1, 0.1, 0}), b = vec({0, 0.1, 0.1});
  const auto response = [&](const Vector& x) { return m.weights().dot(x); };
  for (int n = 0; n < 60; ++n) {
    for (const auto& [x, wanted] : {std::pair{a, 0.02}, std::pair{b, -0.02}}) {
      set_member(m, "memory", x);
      const Scalar error = wanted - response(x);
      // The scenario's graded signal: the sign and size of what is left.
      if (std::abs(error) > 1e-12) REQUIRE(m.learn(error > 0 ? +1 : -1, std::min(std::abs(error) / 0.01, 2.0)));
    }
  }
  CHECK(response(a) == Approx(0.02).epsilon(1e-6));
  CHECK(response(b) == Approx(-0.02).epsilon(1e-6));
  // From w = 0 the steps stay in span(a, b): w = 2 a - 2 b = (0.2, 0, -0.2)
  // solves a.a = 0.02, a.b = 0.01: 0.02 alpha + 0.01 beta = 0.02, 0.01 alpha + 0.02 beta = -0.02.
  CHECK(m.weights()[0] == Approx(0.2).epsilon(1e-5));
  CHECK(m.weights()[1] == Approx(0.0).margin(1e-6));
  CHECK(m.weights()[2] == Approx(-0.2).epsilon(1e-5));
}

TEST_CASE("forget clears activations, memories and held novelty - weights and bl stay", "[learn][forget]") {
  StmMap::Params p;
  p.cooldown = 0;
  StmMap m(GridShape{2, 2, 0}, p);
  REQUIRE(hurdle_test::ok(m.set_novelty(0, vec({0.3, 0.4}))));
  run(m, 0, 1e-3, 2000);
  REQUIRE(m.learn(+1));
  run(m, 0, 1e-3, 200);
  const Vector w = m.weights();
  const Scalar bl = m.output();
  REQUIRE(bl > 0.0);
  REQUIRE(m.memory().maxCoeff() > 0.1);
  m.forget();
  CHECK(m.activation().isZero(0.0));
  CHECK(m.memory().isZero(0.0));
  CHECK(m.held_novelty().isZero(0.0));
  CHECK(m.weights() == w);
  CHECK(m.output() == bl);
  // Nothing is held, so nothing comes back: bl decays to s = 0 with tau_bl.
  run(m, 0, 1e-3, 200);
  CHECK(m.memory().isZero(0.0));
  CHECK(m.output() == Approx(bl * std::exp(-0.2 / p.tau_bl)).epsilon(1e-9));
  // A new detection is taken up as before.
  REQUIRE(hurdle_test::ok(m.set_novelty(1, vec({0.5, 0.0}))));
  run(m, 1, 1e-3, 100);
  CHECK(m.memory()[2] > 0.0);
}

TEST_CASE("delta = -1 from zero weights gives a negative bl (a shorter stride)", "[learn][bl]") {
  StmMap::Params p;
  p.tau_bl = 0.1;
  StmMap m(GridShape{2, 1, 0}, p);
  set_member(m, "memory", vec({0.6, 0.8}));
  set_member(m, "activation", vec({0.6, 0.8}));
  set_member(m, "held_novelty", vec({0.6, 0.8}));  // an equilibrium: nothing moves
  REQUIRE(m.learn(-1));
  CHECK(m.weights()[0] == Approx(-0.6));
  CHECK(m.weights()[1] == Approx(-0.8));
  run(m, 0, 1e-3, 1000);  // 10 tau_bl
  CHECK(m.output() == Approx(-1.0 * (1 - std::exp(-10.0))).epsilon(1e-9));
  CHECK(m.memory()[0] == 0.6);
}

TEST_CASE("the cool-down ignores a repeated signal - delta not +-1 is ignored", "[learn][cooldown]") {
  StmMap::Params p;
  p.cooldown = 0.5;
  StmMap m(GridShape{2, 1, 0}, p);
  set_member(m, "memory", vec({0.3, 0.4}));

  for (int bad : {0, 2, -2, 7}) {
    CAPTURE(bad);
    CHECK_FALSE(m.learn(bad));
    CHECK(m.weights().isZero(0));
    CHECK(m.cooldown_left() == 0.0);  // an ignored signal starts no cool-down
  }

  REQUIRE(m.learn(+1));
  const Vector after_first = m.weights();
  CHECK(m.cooldown_left() == 0.5);
  CHECK_FALSE(m.learn(+1));
  CHECK_FALSE(m.learn(-1));
  CHECK(m.weights() == after_first);
  run(m, 0, 0.01, 30);  // 0.3 s: 0.2 s of cool-down left
  CHECK(m.cooldown_left() == Approx(0.2));
  CHECK_FALSE(m.learn(-1));
  CHECK(m.weights() == after_first);
  run(m, 0, 0.01, 30);  // 0.6 s in all
  CHECK(m.cooldown_left() == 0.0);
  CHECK(m.learn(-1));
  CHECK(m.weights() != after_first);
}

TEST_CASE("a graded signal scales Eq. 3.28's step - a strength not finite > 0 is refused", "[learn][graded]") {
  // A free norm, so that the size of w is the update's: from w = 0,
  // dw_i = delta g alpha c x_i (Eq. 3.28), alpha 5, c 0.1.
  StmMap::Params p;
  p.min_weight_norm = 1e-9;
  p.max_weight_norm = 1e9;
  p.cooldown = 0;
  StmMap m(GridShape{2, 1, 0}, p);
  set_member(m, "memory", vec({0.3, 0.4}));
  const Scalar inf = std::numeric_limits<Scalar>::infinity();
  for (Scalar bad : {0.0, -1.0, std::numeric_limits<Scalar>::quiet_NaN(), inf, 1e308}) {
    CAPTURE(bad);  // 1e308: g alpha_stm overflows
    CHECK_FALSE(m.learn(+1, bad));
    CHECK(m.weights().isZero(0));
  }
  REQUIRE(m.learn(+1, 2.0));
  CHECK(m.weights()[0] == Approx(2 * 5 * 0.3 * 0.1));  // 0.3
  CHECK(m.weights()[1] == Approx(2 * 5 * 0.4 * 0.1));  // 0.4
  // Then -1 at strength 0.5: w_i - 0.5 5 x_i (|w_i| + 0.1).
  REQUIRE(m.learn(-1, 0.5));
  CHECK(m.weights()[0] == Approx(0.3 - 2.5 * 0.3 * 0.4).margin(1e-15));  // 0
  CHECK(m.weights()[1] == Approx(0.4 - 2.5 * 0.4 * 0.5));                // -0.1
  // Strength 1 is the ungraded signal.
  StmMap a(GridShape{2, 1, 0}, p), b(GridShape{2, 1, 0}, p);
  set_member(a, "memory", vec({0.3, 0.4}));
  set_member(b, "memory", vec({0.3, 0.4}));
  REQUIRE(a.learn(-1));
  REQUIRE(b.learn(-1, 1.0));
  CHECK(a.weights() == b.weights());
}

TEST_CASE("invalid inputs are refused and change nothing", "[learn]") {
  StmMap m(GridShape{2, 2, 0}, StmMap::Params{});
  REQUIRE(hurdle_test::ok(m.set_novelty(1, vec({0.1, 0.2}))));
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  CHECK(m.set_novelty(-1, vec({1, 1})) == Status::bad_phase);
  CHECK(m.set_novelty(2, vec({1, 1})) == Status::bad_phase);
  CHECK(m.set_novelty(1, vec({1})) == Status::bad_size);
  CHECK(m.set_novelty(1, vec({1, nan})) == Status::bad_value);
  CHECK(m.held_novelty() == vec({0, 0, 0.1, 0.2}));

  CHECK(m.integrate(0, 0.0) == Status::bad_dt);
  CHECK(m.integrate(0, -1e-3) == Status::bad_dt);
  CHECK(m.integrate(0, nan) == Status::bad_dt);
  CHECK(m.integrate(0, std::numeric_limits<Scalar>::infinity()) == Status::bad_dt);
  CHECK(m.integrate(2, 1e-3) == Status::bad_phase);
  CHECK(m.activation().isZero(0));
  REQUIRE(hurdle_test::ok(m.integrate(1, 1e-3)));
  CHECK_FALSE(m.activation().isZero(0));
}

TEST_CASE("visit_state names the whole state", "[learn]") {
  const StmMap m(GridShape{2, 3, 0}, StmMap::Params{});
  std::string names;
  Index vector_sizes = 0;
  m.visit_state([&](const char* name, const auto& member, auto&&...) {
    names += std::string(name) + ",";
    if constexpr (std::is_same_v<std::decay_t<decltype(member)>, Vector>) vector_sizes += member.size();
  });
  CHECK(names == "weights,activation,memory,held_novelty,bl,cooldown_left,");
  CHECK(vector_sizes == 4 * 6);
}

namespace {
// A LearningMap look-alike without memory().
struct MissingMemory {
  static constexpr const char* name = "MissingMemory";
  struct Params : hurdle::NoParams {};
  MissingMemory(const GridShape&, const Params&) {}
  bool set_novelty(Index, hurdle::ConstVectorView) noexcept { return true; }
  bool integrate(Index, Scalar) noexcept { return true; }
  bool learn(int) noexcept { return true; }
  Scalar output() const noexcept { return 0; }
  const Vector& weights() const noexcept { return v; }
  const Vector& activation() const noexcept { return v; }
  template <class V>
  void visit_state(V&&) {}
  Vector v;
};
// Complete, but its integrate may throw: not usable in the real-time loop.
struct ThrowingIntegrate : MissingMemory {
  using MissingMemory::MissingMemory;
  bool integrate(Index, Scalar) { return true; }
  const Vector& memory() const noexcept { return v; }
};
// Complete and noexcept: the positive control for the fakes above.
struct CompleteFake : MissingMemory {
  using MissingMemory::MissingMemory;
  const Vector& memory() const noexcept { return v; }
};
}  // namespace

TEST_CASE("StmMap models LearningMap - look-alikes missing a member do not", "[learn][concept]") {
  static_assert(hurdle::is_learning_map_v<StmMap>);
  static_assert(hurdle::is_learning_map_v<CompleteFake>);
  static_assert(!hurdle::is_learning_map_v<MissingMemory>);
  static_assert(!hurdle::is_learning_map_v<ThrowingIntegrate>);
  static_assert(!hurdle::is_learning_map_v<int>);
#if HURDLE_HAS_CONCEPTS
  static_assert(hurdle::LearningMap<StmMap>);
  static_assert(!hurdle::LearningMap<MissingMemory>);
#endif
  SUCCEED();
}

TEST_CASE("ConfigError names the parameter and its bound", "[learn]") {
  CHECK(config_message(StmMap::Params{}).empty());
  CHECK(mentions(config_message(StmMap::Params{}, GridShape{0, 2, 0}), "sensors"));
  CHECK(mentions(config_message(StmMap::Params{}, GridShape{2, 0, 0}), "phases"));
  struct Case {
    Scalar StmMap::Params::*member;
    Scalar value;
    const char* name;
    const char* bound;
  };
  const Case cases[] = {
      {&StmMap::Params::tau_act, 0, "tau_act", "> 0"},
      {&StmMap::Params::tau_act, std::numeric_limits<Scalar>::infinity(), "tau_act", "finite"},
      {&StmMap::Params::tau_bl, -1, "tau_bl", "> 0"},
      {&StmMap::Params::stm_time_scale, 0, "stm_time_scale", "> 0"},
      {&StmMap::Params::stm_tau_rise, 0, "stm_tau_rise", "> 0"},
      {&StmMap::Params::stm_tau_decay, 0.5, "stm_tau_decay", ">= stm_tau_rise"},
      {&StmMap::Params::stm_steepness, 0, "stm_steepness", "> 0"},
      {&StmMap::Params::alpha_stm, 0, "alpha_stm", "> 0"},
      {&StmMap::Params::c, -0.1, "c ", "> 0"},
      {&StmMap::Params::cooldown, -1, "cooldown", ">= 0"},
      {&StmMap::Params::cooldown, std::numeric_limits<Scalar>::quiet_NaN(), "cooldown", "finite"},
      {&StmMap::Params::memory_floor, -1e-9, "memory_floor", ">= 0"},
  };
  for (const Case& k : cases) {
    StmMap::Params p;
    p.*k.member = k.value;
    const std::string message = config_message(p);
    CAPTURE(message);
    CHECK(mentions(message, k.name, k.bound));
  }
  StmMap::Params zero_cooldown;
  zero_cooldown.cooldown = 0;
  CHECK(config_message(zero_cooldown).empty());
}

TEST_CASE("set_novelty - integrate and learn never allocate", "[learn]") {
  StmMap::Params p;
  p.cooldown = 0.05;
  SECTION("Eq. 3.28") {}
  SECTION("WeightUpdate::projection") { p.weight_update = WeightUpdate::projection; }
  StmMap m(GridShape{5, 40, 0}, p);
  Vector o = Vector::Zero(5);
  const int before = hurdle_test::eigen_assert_failures;
  Eigen::internal::set_is_malloc_allowed(false);
  int learned = 0;
  for (int t = 0; t < 20000; ++t) {
    const Index j = (t / 25) % 40;
    if (t % 25 == 0) {
      o[j % 5] = (j % 3 == 0) ? 0.7 : 0.0;
      learned += m.set_novelty(j, o) == hurdle::Status::ok ? 0 : 1000;  // 1000 would flag a refusal
    }
    if (m.integrate(j, 1e-3) != hurdle::Status::ok) learned += 1000;
    if (t % 3000 == 2999) learned += m.learn(t % 2 ? 1 : -1) ? 1 : 0;
  }
  Eigen::internal::set_is_malloc_allowed(true);
  CHECK(hurdle_test::eigen_assert_failures == before);
  CHECK(learned == 6);
  CHECK(m.weights().allFinite());
  CHECK(std::isfinite(m.output()));
}

namespace {

/// integrate(), set_novelty() and learn() as they were first written: one
/// cell at a time, tau_stm of (3.26) from the logistic and e^{-dt/tau} from
/// libm, every branch explicit. The reference the fast integrate must match.
struct ReferenceMap {
  StmMap::Params p;
  GridShape shape;
  Vector held, act, stm, w;
  Scalar bl = 0;
  Scalar cooldown_left = 0;

  ReferenceMap(const GridShape& s, const StmMap::Params& params)
      : p(params),
        shape(s),
        held(Vector::Zero(s.cells())),
        act(Vector::Zero(s.cells())),
        stm(Vector::Zero(s.cells())),
        w(Vector::Zero(s.cells())) {}

  void set_novelty(Index j, const Vector& o) { held.segment(j * shape.sensors, shape.sensors) = o.cwiseAbs(); }

  void integrate(Index j, Scalar dt) {
    const Index n_s = shape.sensors;
    const Scalar s = w.segment(j * n_s, n_s).dot(stm.segment(j * n_s, n_s).cwiseAbs());
    const Scalar rise = p.stm_time_scale * p.stm_tau_rise;
    const Scalar span = p.stm_time_scale * (p.stm_tau_decay - p.stm_tau_rise);
    for (Index n = 0; n < shape.cells(); ++n) {
      const Scalar o = held[n];
      Scalar x_act = act[n];
      Scalar x_stm = stm[n];
      if (o == 0 && x_act == 0 && x_stm == 0) continue;
      x_act = o + (x_act - o) * std::exp(-dt / p.tau_act);
      const Scalar gap = x_act - x_stm;
      if (gap != 0) {
        const Scalar z = std::exp(-p.stm_steepness * std::abs(gap));
        const Scalar logistic = gap >= 0 ? z / (1 + z) : 1 / (1 + z);
        x_stm = x_act + (x_stm - x_act) * std::exp(-dt / (rise + span * logistic));
      }
      act[n] = std::abs(x_act) < p.memory_floor ? 0.0 : x_act;
      stm[n] = std::abs(x_stm) < p.memory_floor ? 0.0 : x_stm;
    }
    bl = s + (bl - s) * std::exp(-dt / p.tau_bl);
    cooldown_left = cooldown_left > dt ? cooldown_left - dt : 0.0;
  }

  void learn(int delta) {
    if (cooldown_left > 0) return;
    w.array() += delta * p.alpha_stm * stm.array() * (w.array().abs() + p.c);
    for (Index j = 0; j < shape.phases; ++j) {
      auto wj = w.segment(j * shape.sensors, shape.sensors);
      const Scalar norm = wj.norm();
      if (norm > 0 && norm < p.min_weight_norm) wj *= p.min_weight_norm / norm;
      if (norm > p.max_weight_norm) wj *= p.max_weight_norm / norm;
    }
    cooldown_left = p.cooldown;
  }
};

Scalar max_abs_diff(const Vector& a, const Vector& b) { return (a - b).cwiseAbs().maxCoeff(); }

}  // namespace

TEST_CASE("integrate matches the straightforward per-cell formula - every dt regime and size", "[learn][stm]") {
  // 0.5, 1 and 5 ms take the series of e^{-y}, 20 and 50 ms the
  // exponential; 7 x 3 = 21 cells make odd numbers of live cells.
  const GridShape shapes[] = {{10, 16, 0}, {5, 40, 0}, {7, 3, 0}};
  const Scalar dts[] = {5e-4, 1e-3, 5e-3, 2e-2, 5e-2};
  std::mt19937 rng(6);
  std::uniform_real_distribution<Scalar> unit(0.0, 1.0);
  for (const GridShape& shape : shapes) {
    for (const Scalar dt : dts) {
      StmMap::Params p;
      p.max_weight_norm = 3;  // weights grow, so bl and s_j are not bounded by 1
      p.cooldown = 0.5;
      StmMap m(shape, p);
      ReferenceMap ref(shape, p);
      Scalar worst_cell = 0;
      Scalar worst_w = 0;
      Scalar worst_bl = 0;
      const auto ticks = static_cast<int>(120.0 / dt);
      const int ticks_per_phase = std::max(1, static_cast<int>(0.0625 / dt));
      for (int t = 0; t < ticks; ++t) {
        const Index j = (t / ticks_per_phase) % shape.phases;
        if (t % ticks_per_phase == 0) {
          // Novelty on a few cells in bursts, 0 elsewhere, so cells rise,
          // decay, saturate (|d| > 40 while o = 0.9) and come to rest.
          Vector o = Vector::Zero(shape.sensors);
          for (Index i = 0; i < shape.sensors; ++i) {
            const Scalar u = unit(rng);
            if (u < 0.15) o[i] = u < 0.05 ? 0.9 : 0.3 * unit(rng);
          }
          if (((t / ticks_per_phase) / shape.phases) % 6 >= 3) o.setZero();  // strides of rest
          REQUIRE(hurdle_test::ok(m.set_novelty(j, o)));
          ref.set_novelty(j, o);
        }
        REQUIRE(hurdle_test::ok(m.integrate(j, dt)));
        ref.integrate(j, dt);
        if (unit(rng) < dt / 2) {
          const int delta = unit(rng) < 0.5 ? 1 : -1;
          (void)m.learn(delta);
          ref.learn(delta);
        }
        worst_cell = std::max({worst_cell, max_abs_diff(m.activation(), ref.act), max_abs_diff(m.memory(), ref.stm)});
        worst_w = std::max(worst_w, max_abs_diff(m.weights(), ref.w));
        worst_bl = std::max(worst_bl, std::abs(m.output() - ref.bl));
      }
      INFO("cells " << shape.cells() << ", dt " << dt << ": cells " << worst_cell << ", w " << worst_w << ", bl "
                    << worst_bl);
      // Rounding only: the series against libm's exp, the logistic's
      // denominator multiplied out.
      CHECK(worst_cell < 1e-14);
      CHECK(worst_w < 1e-12);
      CHECK(worst_bl < 1e-13);
      CHECK(m.weights().cwiseAbs().maxCoeff() > 0.1);  // the signals did reach the weights
    }
  }
}

TEST_CASE("every accepted extreme parameter keeps the whole map finite", "[learn][config]") {
  // Each Scalar parameter in turn at a value from the far ends of double's
  // range; a construction that is refused is the right answer, one that is
  // accepted must keep every state member finite through detections of 1
  // and 1e300, ticks of 0.5 ms to 50 ms and learning signals of both signs.
  // (The fuzzer found stm_time_scale = 1e-6 and alpha_stm = 1e300 breaking
  // it; this sweeps their neighbours deterministically.)
  const Scalar values[] = {std::numeric_limits<Scalar>::denorm_min(), 1e-300, 1e-6, 1e6, 1e300,
                           std::numeric_limits<Scalar>::max()};
  Scalar StmMap::Params::*const fields[] = {
      &StmMap::Params::tau_act,         &StmMap::Params::tau_bl,          &StmMap::Params::stm_time_scale,
      &StmMap::Params::stm_tau_rise,    &StmMap::Params::stm_tau_decay,   &StmMap::Params::stm_steepness,
      &StmMap::Params::alpha_stm,       &StmMap::Params::c,               &StmMap::Params::min_weight_norm,
      &StmMap::Params::max_weight_norm, &StmMap::Params::cooldown,        &StmMap::Params::memory_floor};
  int accepted = 0;
  for (std::size_t f = 0; f < std::size(fields); ++f) {
    for (const Scalar value : values) {
      StmMap::Params p;
      p.*fields[f] = value;
      std::optional<StmMap> made;
      try {
        made.emplace(GridShape{3, 4, 0}, p);
      } catch (const hurdle::ConfigError&) {
        continue;
      }
      ++accepted;
      StmMap& m = *made;
      bool finite = true;
      const auto check = [&](const char*, const auto& member, auto&&...) {
        if constexpr (std::is_same_v<std::decay_t<decltype(member)>, Vector>) {
          finite = finite && member.allFinite();
        } else if constexpr (std::is_floating_point_v<std::decay_t<decltype(member)>>) {
          finite = finite && std::isfinite(member);
        }
      };
      for (int n = 0; n < 400 && finite; ++n) {
        const Index j = n % 4;
        const Scalar o = n % 50 < 25 ? 1.0 : 1e300;
        REQUIRE(hurdle_test::ok(m.set_novelty(j, vec({o, 0.5 * o, n % 3 == 0 ? o : 0.0}))));
        REQUIRE(hurdle_test::ok(m.integrate(j, n % 7 == 0 ? 0.05 : 5e-4 * (1 + n % 5))));
        if (n % 40 == 39) (void)m.learn(n % 80 == 39 ? +1 : -1);
        m.visit_state(check);
      }
      INFO("parameter " << f << " = " << value);
      CHECK(finite);
    }
  }
  INFO(accepted << " of 72 accepted");
  CHECK(accepted > 40);  // most of them are legal values
}
