// SPDX-License-Identifier: MIT
/// @file
/// Tests of the Hopf CPG, the gait table and the step-over reflex against numbers from the equations.
#include <hurdle/cpg/gait.hpp>
#include <hurdle/cpg/detail/rk4.hpp>
#include <hurdle/cpg/hopf_cpg.hpp>
#include <hurdle/cpg/hopf_network.hpp>
#include <hurdle/cpg/reflex.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <string>
#include <type_traits>
#include <vector>

#include "support/status.hpp"
#include "support/catch.hpp"

#include "support/counting_new.hpp"  // counts every global allocation: the update loop makes none

namespace {

using hurdle::Gait;
using hurdle::Status;
using hurdle::HopfCpg;
using hurdle::Index;
using hurdle::Scalar;
using hurdle::StepOverReflex;
using Vector4 = HopfCpg::Vector4;

constexpr Scalar kPi = 3.14159265358979323846;

Scalar wrap01(Scalar u) { return u - std::floor(u); }
/// Distance on the unit circle of stride fractions.
Scalar circular_distance(Scalar a, Scalar b) {
  const Scalar d = wrap01(a - b);
  return std::min(d, 1 - d);
}

/// Touchdown (z crosses 0 upwards) and lift-off (downwards) times of every
/// leg, linearly interpolated inside the tick, plus swing bookkeeping.
struct Record {
  std::vector<Scalar> touchdown[4];
  std::vector<Scalar> liftoff[4];
  int max_swinging = 0;
  /// Lengths (s) of the episodes in which two or more legs swing at once.
  std::vector<Scalar> overlap_episodes;
};

Record run(HopfCpg& cpg, Scalar dt, Scalar duration) {
  Record rec;
  const long ticks = std::lround(duration / dt);
  Vector4 z_prev = cpg.z();
  const Scalar t0 = cpg.time();
  Scalar overlap = 0;
  for (long n = 0; n < ticks; ++n) {
    REQUIRE(hurdle_test::ok(cpg.step(dt)));
    int swinging = 0;
    for (Index l = 0; l < 4; ++l) {
      const Scalar z0 = z_prev(l);
      const Scalar z1 = cpg.z()(l);
      const Scalar t = t0 + (static_cast<Scalar>(n) + z0 / (z0 - z1)) * dt;
      if (z0 <= 0 && z1 > 0) rec.touchdown[l].push_back(t);
      if (z0 >= 0 && z1 < 0) rec.liftoff[l].push_back(t);
      if (cpg.in_swing(l)) ++swinging;
    }
    rec.max_swinging = std::max(rec.max_swinging, swinging);
    if (swinging >= 2) {
      overlap += dt;
    } else if (overlap > 0) {
      rec.overlap_episodes.push_back(overlap);
      overlap = 0;
    }
    z_prev = cpg.z();
  }
  return rec;
}

/// Mean period of a leg from its touchdowns.
Scalar period_of(const Record& rec, Index leg) {
  const auto& td = rec.touchdown[leg];
  REQUIRE(td.size() >= 3);
  return (td.back() - td.front()) / static_cast<Scalar>(td.size() - 1);
}

/// Mean stance time (touchdown to the next lift-off) over the period.
Scalar stance_fraction_of(const Record& rec, Index leg) {
  Scalar sum = 0;
  int count = 0;
  for (Scalar t : rec.touchdown[leg]) {
    auto next = std::upper_bound(rec.liftoff[leg].begin(), rec.liftoff[leg].end(), t);
    if (next == rec.liftoff[leg].end()) break;
    sum += *next - t;
    ++count;
  }
  REQUIRE(count >= 2);
  return sum / count / period_of(rec, leg);
}

/// Mean delay of leg's touchdowns behind the left fore's, as a stride fraction.
Scalar lag_behind_left_fore(const Record& rec, Index leg) {
  const Scalar period = period_of(rec, 0);
  // Average on the circle so a lag near 0 ≡ 1 does not average to 0.5.
  Scalar c = 0;
  Scalar s = 0;
  for (Scalar t : rec.touchdown[0]) {
    auto next = std::lower_bound(rec.touchdown[leg].begin(), rec.touchdown[leg].end(), t - 1e-9);
    if (next == rec.touchdown[leg].end()) break;
    const Scalar lag = (*next - t) / period;
    c += std::cos(2 * kPi * lag);
    s += std::sin(2 * kPi * lag);
  }
  return wrap01(std::atan2(s, c) / (2 * kPi));
}

/// Writes the oscillator state through the non-const visit_state.
struct StateWriter {
  Vector4 x, z;
  int written = 0;
  template <class T>
  void operator()(const char* name, T& member, hurdle::StateRule = hurdle::StateRule::finite) {
    if constexpr (std::is_same_v<T, Vector4>) {
      if (std::string(name) == "x") member = x, ++written;
      if (std::string(name) == "z") member = z, ++written;
    }
  }
};

/// Puts the four oscillators far from the designed pattern (radius 0.5, angles unrelated to ψ).
void scramble(HopfCpg& cpg) {
  StateWriter w;
  const Scalar angle[4] = {0.3, 2.0, 4.0, 5.5};
  for (Index l = 0; l < 4; ++l) {
    w.x(l) = 0.5 * std::cos(angle[l]);
    w.z(l) = 0.5 * std::sin(angle[l]);
  }
  cpg.visit_state(w);
  REQUIRE(w.written == 2);
}

HopfCpg::Params params_for(const Gait& g) {
  HopfCpg::Params p;
  p.gait = g;
  return p;
}

template <class F>
void expect_config_error(F&& make, const std::string& name) {
  try {
    make();
    FAIL("expected hurdle::ConfigError naming " << name);
  } catch (const hurdle::ConfigError& e) {
    INFO(e.what());
    CHECK(std::string(e.what()).find(name) != std::string::npos);
  }
}

// ---- compile-time contract -------------------------------------------------

static_assert(hurdle::is_pattern_generator_v<HopfCpg>, "HopfCpg models PatternGenerator");

/// Everything a PatternGenerator needs except set_leg_boost.
struct NoBoost {
  static constexpr const char* name = "NoBoost";
  struct Params : hurdle::NoParams {};
  explicit NoBoost(const Params&) {}
  void step(Scalar) noexcept {}
  Scalar stride_phase() const noexcept { return 0; }
  bool in_swing(Index) const noexcept { return false; }
  void joint_targets(hurdle::VectorView) const noexcept {}
  void set_stride_modulation(Scalar) noexcept {}
  template <class V>
  void visit_state(V&&) {}
};
static_assert(!hurdle::is_pattern_generator_v<NoBoost>, "a CPG without set_leg_boost is rejected");

/// Complete, but step() may throw: the update loop must be noexcept.
struct ThrowingStep : NoBoost {
  using NoBoost::NoBoost;
  void step(Scalar) {}
  void set_leg_boost(Index, Scalar, Scalar) noexcept {}
};
static_assert(!hurdle::is_pattern_generator_v<ThrowingStep>, "a CPG whose step() is not noexcept is rejected");

/// The same with a noexcept step(): accepted, so the two checks above fail for the stated reasons.
struct Complete : NoBoost {
  using NoBoost::NoBoost;
  void set_leg_boost(Index, Scalar, Scalar) noexcept {}
};
static_assert(hurdle::is_pattern_generator_v<Complete>, "a complete fake CPG is accepted");

#if HURDLE_HAS_CONCEPTS
static_assert(hurdle::PatternGenerator<HopfCpg>);
static_assert(!hurdle::PatternGenerator<NoBoost>);
#endif

}  // namespace

// ---- gaits -----------------------------------------------------------------

TEST_CASE("gait presets are the dissertation's and user gaits are validated", "[cpg][gait]") {
  STATIC_REQUIRE(Gait::walk() == Gait{0.75, 0.75});
  STATIC_REQUIRE(Gait::slow_walk() == Gait{0.8, 0.75});
  STATIC_REQUIRE(Gait::trot() == Gait{0.5, 0.5});
  CHECK(Gait::make(0.6, 0.3) == Gait{0.6, 0.3});
  CHECK(Gait::make(0.6, 0.0).valid());
  expect_config_error([] { (void)Gait::make(0.0, 0.5); }, "duty_factor");
  expect_config_error([] { (void)Gait::make(1.0, 0.5); }, "duty_factor");
  expect_config_error([] { (void)Gait::make(std::nan(""), 0.5); }, "duty_factor");
  expect_config_error([] { (void)Gait::make(0.5, 1.0); }, "phase_relation");
  expect_config_error([] { (void)Gait::make(0.5, -0.1); }, "phase_relation");
  CHECK_FALSE((Gait{0.5, 1.0}).valid());
}

// ---- the oscillator network ------------------------------------------------

TEST_CASE("uncoupled oscillator: stance and swing last what the frequency switch integrates to", "[cpg][hopf]") {
  // With k = 0 every leg is one oscillator on the unit circle, θ' = ω(θ),
  // so stance (θ in (0, π)) lasts ∫_0^π dθ / ω(θ): compute that integral here
  // by the midpoint rule, independently of the library's integrator.
  const Scalar T = 1.0;
  const Scalar beta = 0.75;
  const Scalar b = 50;
  auto sigma = [](Scalar u) { return 1 / (1 + std::exp(-u)); };
  auto stance_integral = [&](auto seconds_per_radian) {
    const int n = 200000;
    Scalar sum = 0;
    for (int m = 0; m < n; ++m) sum += seconds_per_radian((m + 0.5) * kPi / n);
    return sum * kPi / n;
  };

  SECTION("arithmetic switch, the equation as written") {
    const Scalar w_sw = kPi / ((1 - beta) * T);
    const Scalar w_st = kPi / (beta * T);
    auto spr = [&](Scalar th) { return 1 / (w_sw + (w_st - w_sw) * sigma(b * std::sin(th))); };
    const Scalar stance = stance_integral(spr);
    const Scalar swing = stance_integral([&](Scalar th) { return spr(th + kPi); });
    HopfCpg::Params p = params_for(Gait::walk());
    p.coupling = 0;
    p.frequency_switch = hurdle::FrequencySwitch::kArithmetic;
    HopfCpg cpg(p);
    const Record rec = run(cpg, 1e-3, 6 * T);
    for (Index l = 0; l < 4; ++l) {
      CHECK(period_of(rec, l) == hurdle_test::Approx(stance + swing).epsilon(2e-4));
      CHECK(stance_fraction_of(rec, l) == hurdle_test::Approx(stance / (stance + swing)).epsilon(5e-4));
    }
    // The blend straddles z = 0, so stance runs short: the reason kTimeExact exists.
    CHECK(stance / (stance + swing) < beta - 0.003);
  }
  SECTION("time-exact switch lands on beta_d T and (1 - beta_d) T") {
    HopfCpg::Params p = params_for(Gait::walk());
    p.coupling = 0;
    HopfCpg cpg(p);
    const Record rec = run(cpg, 1e-3, 6 * T);
    for (Index l = 0; l < 4; ++l) {
      CHECK(period_of(rec, l) == hurdle_test::Approx(T).epsilon(2e-4));
      CHECK(stance_fraction_of(rec, l) == hurdle_test::Approx(beta).epsilon(5e-4));
    }
  }
}

TEST_CASE("stance fraction equals the duty factor within 1 %", "[cpg][hopf]") {
  for (const Gait g : {Gait::walk(), Gait::slow_walk(), Gait::trot(), Gait{0.6, 0.3}}) {
    HopfCpg cpg(params_for(g));
    run(cpg, 1e-3, 5.0);
    const Record rec = run(cpg, 1e-3, 10.0);
    for (Index l = 0; l < 4; ++l) {
      INFO("duty " << g.duty_factor << " phase " << g.phase_relation << " leg " << l);
      CHECK(stance_fraction_of(rec, l) == hurdle_test::Approx(g.duty_factor).epsilon(0.01));
    }
  }
}

TEST_CASE("period equals T within 1 % and does not depend on dt", "[cpg][hopf]") {
  for (const Scalar T : {1.0, 0.6}) {
    Scalar periods[4];
    int m = 0;
    // 32 ms is Webots' default basicTimeStep, the dissertation's simulator.
    for (const Scalar dt : {0.5e-3, 1e-3, 5e-3, 32e-3}) {
      HopfCpg::Params p = params_for(Gait::walk());
      p.period = T;
      HopfCpg cpg(p);
      run(cpg, dt, 5 * T);
      const Record rec = run(cpg, dt, 30 * T);
      periods[m] = period_of(rec, hurdle::kRightFore);
      INFO("T " << T << " dt " << dt);
      CHECK(periods[m] == hurdle_test::Approx(T).epsilon(0.01));
      ++m;
    }
    // Sub-stepping makes dt = 5 and 32 ms integrate with 1 ms steps: same period to 0.05 %.
    CHECK(periods[0] == hurdle_test::Approx(periods[1]).epsilon(5e-4));
    CHECK(periods[2] == hurdle_test::Approx(periods[1]).epsilon(5e-4));
    CHECK(periods[3] == hurdle_test::Approx(periods[1]).epsilon(5e-4));
  }
}

TEST_CASE("coupling locks the touchdown lags to the gait's design from a scrambled start", "[cpg][hopf]") {
  struct Case {
    Gait gait;
    hurdle::WalkSequence sequence;
    Scalar lag[4];  // behind LF, stride fraction: lateral ψ_i, diagonal 1 − ψ_i
  };
  using hurdle::WalkSequence;
  const Case cases[] = {
      {Gait::walk(), WalkSequence::kLateral, {0, 0.5, 0.75, 0.25}},
      {Gait::walk(), WalkSequence::kDiagonal, {0, 0.5, 0.25, 0.75}},
      {Gait::slow_walk(), WalkSequence::kLateral, {0, 0.5, 0.75, 0.25}},
      {Gait::trot(), WalkSequence::kLateral, {0, 0.5, 0.5, 0}},
      {Gait{0.6, 0.3}, WalkSequence::kLateral, {0, 0.5, 0.3, 0.8}},
  };
  for (const Case& c : cases) {
    HopfCpg::Params p = params_for(c.gait);
    p.sequence = c.sequence;
    HopfCpg cpg(p);
    scramble(cpg);
    run(cpg, 1e-3, 30.0);
    const Record rec = run(cpg, 1e-3, 6.0);
    for (Index l = 1; l < 4; ++l) {
      INFO("gait " << c.gait.duty_factor << "/" << c.gait.phase_relation << " sequence "
                   << (c.sequence == WalkSequence::kLateral ? "lateral" : "diagonal") << " leg " << l);
      CHECK(circular_distance(lag_behind_left_fore(rec, l), c.lag[l]) < 0.02);
      CHECK(circular_distance(cpg.touchdown_lag()(l), c.lag[l]) < 1e-12);
    }
  }
}

TEST_CASE("the DESIGN's constant-angle coupling also meets duty - period and lag tolerances", "[cpg][hopf]") {
  // θ_ij constant: the walk and slow walk (Z4-symmetric ψ) and the trot lock
  // to the exact lags; duty and period are off by the coupling's push, < 1 %.
  for (const Gait g : {Gait::walk(), Gait::slow_walk(), Gait::trot()}) {
    HopfCpg::Params p = params_for(g);
    p.coupling_form = hurdle::CouplingForm::kConstantAngle;
    HopfCpg cpg(p);
    scramble(cpg);
    run(cpg, 1e-3, 30.0);
    const Record rec = run(cpg, 1e-3, 8.0);
    const Scalar lag[4] = {0, 0.5, g.phase_relation, wrap01(g.phase_relation + 0.5)};
    for (Index l = 0; l < 4; ++l) {
      INFO("duty " << g.duty_factor << " leg " << l);
      CHECK(stance_fraction_of(rec, l) == hurdle_test::Approx(g.duty_factor).epsilon(0.01));
      CHECK(period_of(rec, l) == hurdle_test::Approx(p.period).epsilon(0.01));
      CHECK(circular_distance(lag_behind_left_fore(rec, l), lag[l]) < 0.02);
    }
  }
}

TEST_CASE("footfall order: lateral LF RH RF LH - diagonal LF LH RF RH", "[cpg][hopf]") {
  for (const auto seq : {hurdle::WalkSequence::kLateral, hurdle::WalkSequence::kDiagonal}) {
    HopfCpg::Params p = params_for(Gait::walk());
    p.sequence = seq;
    HopfCpg cpg(p);
    run(cpg, 1e-3, 3.0);
    const Record rec = run(cpg, 1e-3, 3.0);
    // Merge all touchdowns and read the order of the four legs after the first LF one.
    std::vector<std::pair<Scalar, Index>> events;
    for (Index l = 0; l < 4; ++l)
      for (Scalar t : rec.touchdown[l]) events.emplace_back(t, l);
    std::sort(events.begin(), events.end());
    auto first = std::find_if(events.begin(), events.end(), [](const auto& e) { return e.second == 0; });
    REQUIRE(std::distance(first, events.end()) >= 4);
    const std::vector<Index> order = {first[0].second, first[1].second, first[2].second, first[3].second};
    if (seq == hurdle::WalkSequence::kLateral) {
      CHECK(order == std::vector<Index>{hurdle::kLeftFore, hurdle::kRightHind, hurdle::kRightFore, hurdle::kLeftHind});
    } else {
      CHECK(order == std::vector<Index>{hurdle::kLeftFore, hurdle::kLeftHind, hurdle::kRightFore, hurdle::kRightHind});
    }
  }
}

TEST_CASE("trot: diagonal legs move in phase", "[cpg][hopf]") {
  HopfCpg cpg(params_for(Gait::trot()));
  scramble(cpg);
  run(cpg, 1e-3, 30.0);
  Scalar worst = 0;
  for (int n = 0; n < 3000; ++n) {
    REQUIRE(hurdle_test::ok(cpg.step(1e-3)));
    worst = std::max({worst, std::abs(cpg.z()(0) - cpg.z()(3)), std::abs(cpg.x()(0) - cpg.x()(3)),
                      std::abs(cpg.z()(1) - cpg.z()(2)), std::abs(cpg.x()(1) - cpg.x()(2))});
    CHECK(cpg.in_swing(hurdle::kLeftFore) == cpg.in_swing(hurdle::kRightHind));
    CHECK(cpg.in_swing(hurdle::kRightFore) == cpg.in_swing(hurdle::kLeftHind));
    CHECK(cpg.in_swing(hurdle::kLeftFore) != cpg.in_swing(hurdle::kRightFore));
  }
  CHECK(worst < 1e-3);
}

TEST_CASE("walk: at most one leg swings at a time", "[cpg][hopf]") {
  SECTION("walk, beta_d = 0.75: swings abut; a hand-over never overlaps by 1 % of a stride") {
    HopfCpg cpg(params_for(Gait::walk()));
    scramble(cpg);
    run(cpg, 1e-3, 30.0);
    const Record rec = run(cpg, 1e-3, 10.0);
    CHECK(rec.max_swinging <= 2);
    for (Scalar e : rec.overlap_episodes) CHECK(e < 0.01 * cpg.period());
  }
  SECTION("slow walk, beta_d = 0.8: never two legs in swing") {
    HopfCpg cpg(params_for(Gait::slow_walk()));
    scramble(cpg);
    run(cpg, 1e-3, 30.0);
    const Record rec = run(cpg, 1e-3, 10.0);
    CHECK(rec.max_swinging == 1);
  }
}

TEST_CASE("stride_phase is the time-uniform fraction of the right fore's stride", "[cpg][hopf]") {
  for (const Gait g : {Gait::walk(), Gait::trot()}) {
    HopfCpg cpg(params_for(g));
    run(cpg, 1e-3, 5.0);
    const Record rec = run(cpg, 1e-3, 5.0);
    const Scalar T = period_of(rec, hurdle::kRightFore);
    // Expected: time since the right fore's last touchdown over its period.
    Scalar last_td = rec.touchdown[hurdle::kRightFore].back();
    Scalar worst = 0;
    Scalar z_prev = cpg.z()(hurdle::kRightFore);
    for (int n = 1; n <= 2000; ++n) {
      REQUIRE(hurdle_test::ok(cpg.step(1e-3)));
      const Scalar z = cpg.z()(hurdle::kRightFore);
      if (z_prev <= 0 && z > 0) last_td = cpg.time() - 1e-3 + (z_prev / (z_prev - z)) * 1e-3;
      z_prev = z;
      const Scalar phase = cpg.stride_phase();
      REQUIRE(phase >= 0);
      REQUIRE(phase < 1);
      worst = std::max(worst, circular_distance(phase, (cpg.time() - last_td) / T));
      // Swing is exactly the part of the stride after β_d.
      if (std::abs(phase - g.duty_factor) > 0.02 && phase > 0.02 && phase < 0.98)
        CHECK(cpg.in_swing(hurdle::kRightFore) == (phase > g.duty_factor));
    }
    CHECK(worst < 0.005);  // measured 0.002 (b = 50)
  }
}

TEST_CASE("joint set-points follow q_hip = O + s A x and knee = O + A f(-z)", "[cpg][hopf]") {
  HopfCpg::Params p = params_for(Gait::walk());
  p.hip_amplitude << 0.3, 0.25, 0.35, 0.2;
  p.hip_offset << 0.1, -0.1, 0.05, 0.0;
  p.knee_amplitude << 0.5, 0.6, 0.4, 0.45;
  p.knee_offset << -0.2, -0.1, 0.3, 0.2;
  p.hip_sign << 1, 1, -1, -1;
  HopfCpg cpg(p);
  hurdle::Vector q(8);
  Scalar hip_at_touchdown[4] = {0, 0, 0, 0};
  Scalar hip_at_liftoff[4] = {0, 0, 0, 0};
  Scalar knee_peak[4] = {-9, -9, -9, -9};
  run(cpg, 1e-3, 3.0);
  Vector4 z_prev = cpg.z();
  for (int n = 0; n < 2000; ++n) {
    REQUIRE(hurdle_test::ok(cpg.step(1e-3)));
    REQUIRE(hurdle_test::ok(cpg.joint_targets(q)));
    for (Index l = 0; l < 4; ++l) {
      const Scalar x = cpg.x()(l);
      const Scalar z = cpg.z()(l);
      CHECK(q(l) == hurdle_test::Approx(p.hip_offset(l) + p.hip_sign(l) * p.hip_amplitude(l) * x).margin(1e-12));
      if (z >= 0) CHECK(q(4 + l) == p.knee_offset(l));  // held at its offset in stance
      if (z < 0) CHECK(q(4 + l) > p.knee_offset(l));    // flexes only in swing
      knee_peak[l] = std::max(knee_peak[l], q(4 + l));
      if (z_prev(l) <= 0 && z > 0) hip_at_touchdown[l] = q(l);
      if (z_prev(l) >= 0 && z < 0) hip_at_liftoff[l] = q(l);
    }
    z_prev = cpg.z();
  }
  for (Index l = 0; l < 4; ++l) {
    // Touchdown at x = 1, lift-off at x = −1: stance sweeps the hip by −2 s A.
    CHECK(hip_at_touchdown[l] == hurdle_test::Approx(p.hip_offset(l) + p.hip_sign(l) * p.hip_amplitude(l)).margin(2e-3));
    CHECK(hip_at_liftoff[l] == hurdle_test::Approx(p.hip_offset(l) - p.hip_sign(l) * p.hip_amplitude(l)).margin(2e-3));
    // Mid-swing z = −1 gives f(1) = 1: the knee peaks at O + A.
    CHECK(knee_peak[l] == hurdle_test::Approx(p.knee_offset(l) + p.knee_amplitude(l)).margin(2e-3));
  }
}

TEST_CASE("gait switch and amplitude step move no set-point more than the stated bound per tick", "[cpg][hopf]") {
  const Scalar dt = 1e-3;
  HopfCpg::Params p = params_for(Gait::walk());
  HopfCpg cpg(p);
  run(cpg, dt, 5.0);
  hurdle::Vector q(8);
  hurdle::Vector q_prev(8);
  REQUIRE(hurdle_test::ok(cpg.joint_targets(q_prev)));
  const Scalar k = p.coupling;
  const Scalar w_walk = kPi / ((1 - 0.75) * p.period);  // fastest ω of either gait: the walk's swing
  const Scalar tau = p.amplitude_time_constant;
  // Oscillator speed on the (near-)unit circle: ω_sw plus (N − 1) k of
  // coupling; 10 % headroom for the logistic and the time-exact rates.
  const Scalar v_max = 1.1 * w_walk + 3 * k;
  const Scalar knee_slope = 1 / (1 - p.knee_smoothing / 2);  // max f'
  Scalar worst_ratio = 0;
  auto check_tick = [&](Scalar hip_gap, Scalar knee_gap) {
    REQUIRE(hurdle_test::ok(cpg.step(dt)));
    REQUIRE(hurdle_test::ok(cpg.joint_targets(q)));
    for (Index l = 0; l < 4; ++l) {
      const Scalar hip_bound = dt * ((p.hip_amplitude(l) + hip_gap) * v_max + hip_gap / tau);
      const Scalar knee_bound = dt * ((p.knee_amplitude(l) + knee_gap) * knee_slope * v_max + knee_gap / tau);
      worst_ratio = std::max({worst_ratio, std::abs(q(l) - q_prev(l)) / hip_bound,
                              std::abs(q(4 + l) - q_prev(4 + l)) / knee_bound});
    }
    q_prev = q;
  };
  SECTION("walk to trot and back") {
    REQUIRE(cpg.set_gait(Gait::trot()) == Status::ok);
    for (int n = 0; n < 8000; ++n) check_tick(0, 0);
    CHECK(cpg.gait().duty_factor == hurdle_test::Approx(0.5).margin(1e-4));
    CHECK(cpg.gait().phase_relation == hurdle_test::Approx(0.5).margin(1e-4));
    // Now trotting: diagonal legs in phase.
    CHECK(std::abs(cpg.z()(0) - cpg.z()(3)) < 0.02);
    REQUIRE(cpg.set_gait(Gait::walk()) == Status::ok);
    for (int n = 0; n < 8000; ++n) check_tick(0, 0);
    CHECK(cpg.gait().duty_factor == hurdle_test::Approx(0.75).margin(1e-4));
    CHECK(cpg.gait().phase_relation == hurdle_test::Approx(0.75).margin(1e-4));
  }
  SECTION("amplitude steps: stride modulation and a leg boost") {
    const Scalar step_hip = 0.15;
    const Scalar step_knee = 0.4;
    REQUIRE(hurdle_test::ok(cpg.set_stride_modulation(step_hip)));
    REQUIRE(hurdle_test::ok(cpg.set_leg_boost(hurdle::kRightFore, step_hip, step_knee)));
    for (int n = 0; n < 1000; ++n) check_tick(2 * step_hip, step_knee);
    // And the steps are really applied (20 τ later): A = base + modulation (+ boost).
    CHECK(cpg.hip_amplitude()(hurdle::kLeftFore) == hurdle_test::Approx(p.hip_amplitude(0) + step_hip).epsilon(1e-6));
    CHECK(cpg.hip_amplitude()(hurdle::kRightFore) ==
          hurdle_test::Approx(p.hip_amplitude(1) + 2 * step_hip).epsilon(1e-6));
    CHECK(cpg.knee_amplitude()(hurdle::kRightFore) ==
          hurdle_test::Approx(p.knee_amplitude(1) + step_knee).epsilon(1e-6));
    REQUIRE(hurdle_test::ok(cpg.set_stride_modulation(0)));
    REQUIRE(hurdle_test::ok(cpg.set_leg_boost(hurdle::kRightFore, 0, 0)));
    for (int n = 0; n < 1000; ++n) check_tick(2 * step_hip, step_knee);
    CHECK(cpg.hip_amplitude()(hurdle::kRightFore) == hurdle_test::Approx(p.hip_amplitude(1)).epsilon(1e-6));
  }
  INFO("largest per-tick change / stated bound: " << worst_ratio);
  CHECK(worst_ratio <= 1.0);
  CHECK(worst_ratio > 0.2);  // the bound is not vacuous
}

TEST_CASE("an unfiltered amplitude step would break the bound: tau_a is what keeps it", "[cpg][hopf]") {
  // Same step with τ_a = 1 ms: the set-point follows within about one tick,
  // so its per-tick change is of the order of the step itself.
  HopfCpg::Params p = params_for(Gait::walk());
  p.amplitude_time_constant = 1e-4;
  HopfCpg cpg(p);
  run(cpg, 1e-3, 1.2);
  hurdle::Vector q0(8);
  hurdle::Vector q1(8);
  REQUIRE(hurdle_test::ok(cpg.joint_targets(q0)));
  REQUIRE(hurdle_test::ok(cpg.set_stride_modulation(0.15)));
  REQUIRE(hurdle_test::ok(cpg.step(1e-3)));
  REQUIRE(hurdle_test::ok(cpg.joint_targets(q1)));
  const Scalar jump = (q1.head(4) - q0.head(4)).cwiseAbs().maxCoeff();
  const Scalar filtered_bound = 1e-3 * (0.45 * (1.1 * 4 * kPi + 0.6) + 0.15 / 0.05);
  CHECK(jump > filtered_bound);
}

TEST_CASE("run-time setters validate and filter", "[cpg][hopf]") {
  HopfCpg cpg(params_for(Gait::walk()));
  CHECK(cpg.set_gait(Gait{1.0, 0.5}) == Status::bad_value);
  CHECK(cpg.set_gait(Gait{0.5, 1.5}) == Status::bad_value);
  CHECK(cpg.target_gait() == Gait::walk());
  CHECK(cpg.set_period(0) == Status::bad_value);
  CHECK(cpg.set_period(0.01) == Status::bad_value);  // max_substep 1 ms would exceed T/20
  CHECK(cpg.set_amplitudes(0, -0.1, 0.2) == Status::bad_value);
  CHECK(cpg.set_amplitudes(4, 0.1, 0.2) == Status::bad_phase);
  REQUIRE(cpg.set_period(0.8) == Status::ok);
  // First-order filter with τ_g = 0.5 s: after 0.5 s the period has moved 1 − e^{−1} of the way.
  for (int n = 0; n < 500; ++n) REQUIRE(hurdle_test::ok(cpg.step(1e-3)));
  CHECK(cpg.period() == hurdle_test::Approx(1.0 - 0.2 * (1 - std::exp(-1.0))).epsilon(1e-9));
  for (int n = 0; n < 10000; ++n) REQUIRE(hurdle_test::ok(cpg.step(1e-3)));
  const Record rec = run(cpg, 1e-3, 8.0);
  CHECK(period_of(rec, 1) == hurdle_test::Approx(0.8).epsilon(0.01));
  // Ignored inputs change nothing.
  const Vector4 x = cpg.x();
  CHECK(cpg.step(std::nan("")) == hurdle::Status::bad_dt);
  CHECK(cpg.step(-1) == hurdle::Status::bad_dt);
  CHECK(cpg.x() == x);
}

TEST_CASE("visit_state names the oscillator state and the filtered parameters", "[cpg][hopf]") {
  HopfCpg cpg(params_for(Gait::walk()));
  std::vector<std::string> names;
  int const_members = 0;
  const HopfCpg& ccpg = cpg;
  ccpg.visit_state([&](const char* name, auto& member, auto&&...) {
    names.emplace_back(name);
    if (std::is_const_v<std::remove_reference_t<decltype(member)>>) ++const_members;
  });
  for (const char* n : {"x", "z", "duty_factor", "phase_relation", "period", "hip_amplitude", "knee_amplitude"})
    CHECK(std::find(names.begin(), names.end(), n) != names.end());
  CHECK(const_members == static_cast<int>(names.size()));
}

TEST_CASE("HopfCpg rejects bad parameters naming them", "[cpg][hopf]") {
  auto with = [](auto edit) {
    return [edit] {
      HopfCpg::Params p;
      edit(p);
      HopfCpg cpg(p);
    };
  };
  expect_config_error(with([](HopfCpg::Params& p) { p.period = 0; }), "period");
  expect_config_error(with([](HopfCpg::Params& p) { p.gait.duty_factor = 1; }), "duty_factor");
  expect_config_error(with([](HopfCpg::Params& p) { p.gait.phase_relation = 1; }), "phase_relation");
  expect_config_error(with([](HopfCpg::Params& p) { p.alpha = 0; }), "alpha");
  expect_config_error(with([](HopfCpg::Params& p) { p.coupling = 2; }), "coupling");
  expect_config_error(with([](HopfCpg::Params& p) { p.coupling = -0.1; }), "coupling");
  expect_config_error(with([](HopfCpg::Params& p) { p.logistic_slope = 0.5; }), "logistic_slope");
  expect_config_error(with([](HopfCpg::Params& p) { p.max_substep = 0.1; }), "max_substep");
  expect_config_error(with([](HopfCpg::Params& p) { p.amplitude_time_constant = 0; }), "amplitude_time_constant");
  expect_config_error(with([](HopfCpg::Params& p) { p.gait_time_constant = -1; }), "gait_time_constant");
  expect_config_error(with([](HopfCpg::Params& p) { p.knee_smoothing = 0.6; }), "knee_smoothing");
  expect_config_error(with([](HopfCpg::Params& p) { p.reference_leg = 4; }), "reference_leg");
  expect_config_error(with([](HopfCpg::Params& p) { p.hip_amplitude(2) = -0.1; }), "hip_amplitude");
  expect_config_error(with([](HopfCpg::Params& p) { p.knee_amplitude(0) = std::nan(""); }), "knee_amplitude");
  expect_config_error(with([](HopfCpg::Params& p) { p.hip_sign(1) = 0; }), "hip_sign");
  expect_config_error(with([](HopfCpg::Params& p) { p.hip_offset(3) = INFINITY; }), "hip_offset");
  // A duty factor so close to 1 that the time-exact swing rate would not be positive for b = 1.
  expect_config_error(with([](HopfCpg::Params& p) {
                        p.logistic_slope = 1;
                        p.gait.duty_factor = 0.99;
                      }),
                      "duty_factor");
}

namespace {
/// The network's right-hand side as docs/cpg.md writes it, with atan2, sin
/// and the logistic's exp on every evaluation: the reference HopfNetwork's
/// cheaper form (series sin and atan from the sub-step's anchor, cached
/// rates) must match.
struct ReferenceNetwork {
  HopfCpg::Params p;
  Scalar leak = 0;

  explicit ReferenceNetwork(const HopfCpg::Params& params) : p(params) {
    constexpr int n = 16384;
    const Scalar h = (kPi / 2) / n;
    Scalar sum = logistic(0) + logistic(-p.logistic_slope);
    for (int m = 1; m < n; ++m) sum += (m % 2 ? 4 : 2) * logistic(-p.logistic_slope * std::sin(m * h));
    leak = 2 * sum * h / 3;
  }
  static Scalar logistic(Scalar u) {
    if (u >= 0) return 1 / (1 + std::exp(-u));
    const Scalar e = std::exp(u);
    return e / (1 + e);
  }
  static Scalar angle_of(Scalar x, Scalar z) {
    const Scalar a = std::atan2(z, x);
    return a < 0 ? a + 2 * kPi : a;
  }
  static Scalar phase_of_angle(Scalar a, Scalar duty) {
    const Scalar phase = a < kPi ? duty * a / kPi : duty + (1 - duty) * (a - kPi) / kPi;
    return phase < 1 ? phase : 0;
  }
  static Scalar angle_of_phase(Scalar phase, Scalar duty) {
    return phase < duty ? kPi * phase / duty : kPi + kPi * (phase - duty) / (1 - duty);
  }
  static Scalar wrap(Scalar u) {
    u -= std::floor(u);
    return u < 1 ? u : 0;
  }

  /// Right-hand side for the filtered duty factor, period and lags in effect.
  void derivative(const Vector4& x, const Vector4& z, Scalar duty, Scalar period, const Vector4& lag, Vector4& dx,
                  Vector4& dz) const {
    Scalar st_rate = 0;
    Scalar sw_rate = 0;
    if (p.frequency_switch == hurdle::FrequencySwitch::kArithmetic) {
      st_rate = kPi / (duty * period);
      sw_rate = kPi / ((1 - duty) * period);
    } else {
      const Scalar c = (2 * duty - 1) * period / (kPi - 2 * leak);
      const Scalar a = ((1 - duty) * period - c * leak) / kPi;
      st_rate = a + c;
      sw_rate = a;
    }
    const Scalar k = p.coupling;
    const bool consistent = p.coupling_form == hurdle::CouplingForm::kPhaseConsistent && k > 0;
    const bool tangential = p.radius_compensation == hurdle::RadiusCompensation::kTangentialCoupling;
    const Scalar mu = p.radius_compensation == hurdle::RadiusCompensation::kShiftedLimit ? 1 - 3 * k / p.alpha : 1;
    Vector4 angle, phase, radius;
    for (Index j = 0; j < 4; ++j) {
      angle(j) = angle_of(x(j), z(j));
      phase(j) = phase_of_angle(angle(j), duty);
      radius(j) = std::sqrt(x(j) * x(j) + z(j) * z(j));
    }
    for (Index i = 0; i < 4; ++i) {
      const Scalar r2 = x(i) * x(i) + z(i) * z(i);
      Scalar cx = 0, cz = 0, spin = 0;
      for (Index j = 0; j < 4; ++j) {
        if (j == i) continue;
        if (consistent) {
          const Scalar target = angle_of_phase(wrap(phase(j) - (lag(i) - lag(j))), duty);
          if (tangential) {
            spin += radius(j) * std::sin(target - angle(i));
          } else {
            cx += radius(j) * std::cos(target);
            cz += radius(j) * std::sin(target);
          }
        } else {
          const Scalar theta = -2 * kPi * (lag(i) - lag(j));
          cx += std::cos(theta) * x(j) - std::sin(theta) * z(j);
          cz += std::sin(theta) * x(j) + std::cos(theta) * z(j);
        }
      }
      if (consistent && tangential) {
        spin = radius(i) > 1e-6 ? k * spin / radius(i) : 0;
      } else if (tangential && r2 > 1e-12) {
        const Scalar radial = (cx * x(i) + cz * z(i)) / r2;
        cx -= radial * x(i);
        cz -= radial * z(i);
      }
      const Scalar st = logistic(p.logistic_slope * z(i));
      const Scalar omega = p.frequency_switch == hurdle::FrequencySwitch::kArithmetic
                               ? sw_rate + (st_rate - sw_rate) * st
                               : 1 / (sw_rate + (st_rate - sw_rate) * st);
      const Scalar grow = p.alpha * (mu - r2);
      dx(i) = grow * x(i) - (omega + spin) * z(i) + k * cx;
      dz(i) = grow * z(i) + (omega + spin) * x(i) + k * cz;
    }
  }

  // As a system for detail::rk4_step: no anchor, every angle from atan2.
  using State = hurdle::HopfNetwork::State;
  Scalar duty_in_effect = 0.75, period_in_effect = 1.0;
  Vector4 lag_in_effect = Vector4::Zero();
  int anchor(const State&) const { return 0; }
  void operator()(const State& q, int, State& dq) const {
    Vector4 dx, dz;
    derivative(q.col(0), q.col(1), duty_in_effect, period_in_effect, lag_in_effect, dx, dz);
    dq << dx, dz;
  }

  /// One tick of RK4 sub-steps from (x, z), as HopfCpg::step splits it.
  void step(Vector4& x, Vector4& z, Scalar dt) const {
    const auto n = static_cast<long>(std::ceil(dt / p.max_substep));
    const Scalar h = dt / static_cast<Scalar>(n);
    State q;
    q << x, z;
    for (long s = 0; s < n; ++s) hurdle::detail::rk4_step(*this, q, h);
    x = q.col(0);
    z = q.col(1);
  }
};

/// Largest angle between the legs' oscillator states (rad) and largest radius difference.
Scalar angle_gap(const Vector4& xa, const Vector4& za, const Vector4& xb, const Vector4& zb) {
  Scalar gap = 0;
  for (Index l = 0; l < 4; ++l) {
    gap = std::max(gap, std::abs(std::atan2(xa(l) * zb(l) - za(l) * xb(l), xa(l) * xb(l) + za(l) * zb(l))));
    gap = std::max(gap, std::abs(std::hypot(xa(l), za(l)) - std::hypot(xb(l), zb(l))));
  }
  return gap;
}
}  // namespace

TEST_CASE("HopfNetwork, the system alone, equals the atan2 and sin formula at every RK4 stage", "[cpg][hopf]") {
  struct Case {
    const char* name;
    HopfCpg::Params p;
    Scalar dt;
    bool scrambled;
  };
  std::vector<Case> cases;
  cases.push_back({"walk, defaults, 1 ms", HopfCpg::Params{}, 1e-3, false});
  cases.push_back({"walk, scrambled start (large phase errors, libm paths)", HopfCpg::Params{}, 1e-3, true});
  cases.push_back({"walk, 5 ms ticks of 5 sub-steps", HopfCpg::Params{}, 5e-3, true});
  cases.push_back({"slow walk, 0.5 ms", params_for(Gait::slow_walk()), 5e-4, false});
  {
    HopfCpg::Params p;
    p.max_substep = 0.01;  // stages 10 ms apart: beyond the atan series' bound at times
    cases.push_back({"walk, 10 ms sub-steps", p, 0.02, true});
  }
  {
    HopfCpg::Params p;
    p.frequency_switch = hurdle::FrequencySwitch::kArithmetic;
    p.radius_compensation = hurdle::RadiusCompensation::kShiftedLimit;
    p.coupling = 1.0;
    cases.push_back({"arithmetic switch, shifted limit, k = 1", p, 1e-3, true});
  }
  {
    HopfCpg::Params p;
    p.coupling_form = hurdle::CouplingForm::kConstantAngle;
    cases.push_back({"constant-angle coupling", p, 1e-3, true});
  }
  {
    HopfCpg::Params p;
    p.radius_compensation = hurdle::RadiusCompensation::kNone;
    cases.push_back({"phase-consistent without tangential projection", p, 1e-3, false});
  }
  {
    HopfCpg::Params p;
    p.logistic_slope = 1000;
    cases.push_back({"sharp switch, b = 1000", p, 1e-3, false});
  }
  for (const Case& c : cases) {
    INFO(c.name);
    HopfCpg cpg(c.p);
    if (c.scrambled) scramble(cpg);
    ReferenceNetwork ref(c.p);
    Scalar worst = 0;
    Scalar rate = 0;
    const long ticks = std::lround(20.0 / c.dt);
    const Scalar h = c.dt / std::ceil(c.dt / c.p.max_substep);
    for (long n = 0; n < ticks; ++n) {
      // A walk -> trot -> walk switch moves beta_d, phi and the lags every tick.
      if (n == ticks / 4) REQUIRE(cpg.set_gait(Gait::trot()) == Status::ok);
      if (n == ticks / 2) REQUIRE(cpg.set_gait(c.p.gait) == Status::ok);
      REQUIRE(hurdle_test::ok(cpg.step(c.dt)));
      ref.duty_in_effect = cpg.gait().duty_factor;
      ref.period_in_effect = cpg.period();
      ref.lag_in_effect = cpg.touchdown_lag();
      // The anchor state and an RK4 stage h/2 and h away from it, along f.
      hurdle::HopfNetwork::State q;
      q << cpg.x(), cpg.z();
      const auto anchor = cpg.network().anchor(q);
      hurdle::HopfNetwork::State dq, expected;
      for (const Scalar along : {0.0, h / 2, h}) {
        hurdle::HopfNetwork::State stage = q;
        if (along > 0) {
          ref(q, 0, expected);
          stage = q + along * expected;
        }
        cpg.network()(stage, anchor, dq);
        ref(stage, 0, expected);
        worst = std::max(worst, (dq - expected).cwiseAbs().maxCoeff());
        rate = std::max(rate, expected.cwiseAbs().maxCoeff());
      }
    }
    // Rounding only: the series are exact to rounding within their bounds.
    INFO("largest difference " << worst << " of derivatives up to " << rate);
    CHECK(worst < 1e-12 * rate);
  }
}

TEST_CASE("HopfCpg::step is RK4 sub-steps of the network: 20 s of the reference system stay within rounding", "[cpg][hopf]") {
  // Walk, scrambled start, two gait switches: what rounding grows to
  // through locking and the switches (measured <= 4e-14 rad).
  HopfCpg cpg(HopfCpg::Params{});
  scramble(cpg);
  ReferenceNetwork ref(cpg.params());
  Vector4 rx = cpg.x();
  Vector4 rz = cpg.z();
  Scalar drift = 0;
  for (long n = 0; n < 20000; ++n) {
    if (n == 5000) REQUIRE(cpg.set_gait(Gait::trot()) == Status::ok);
    if (n == 10000) REQUIRE(cpg.set_gait(Gait::walk()) == Status::ok);
    REQUIRE(hurdle_test::ok(cpg.step(1e-3)));
    ref.duty_in_effect = cpg.gait().duty_factor;
    ref.period_in_effect = cpg.period();
    ref.lag_in_effect = cpg.touchdown_lag();
    ref.step(rx, rz, 1e-3);
    drift = std::max(drift, angle_gap(rx, rz, cpg.x(), cpg.z()));
  }
  INFO("20 s drift " << drift << " rad");
  CHECK(drift < 1e-11);
}

TEST_CASE("detail::rk4_step is fourth order: a rotation's error falls 16x when h halves", "[cpg][hopf]") {
  // dq/dt = w J q per leg (x' = -w z, z' = w x): the exact solution turns
  // each (x, z) by w t.
  struct Rotation {
    using State = hurdle::HopfNetwork::State;
    Scalar w = 2.0;
    int anchor(const State&) const { return 0; }
    void operator()(const State& q, int, State& dq) const {
      dq.col(0) = -w * q.col(1);
      dq.col(1) = w * q.col(0);
    }
  };
  const Rotation f;
  const auto error_after = [&](Scalar h) {
    Rotation::State q;
    q << Vector4(1, 0.5, -0.3, 0), Vector4(0, 0.5, 0.8, -1);
    const Rotation::State start = q;
    const auto steps = static_cast<long>(std::lround(1.0 / h));
    for (long s = 0; s < steps; ++s) hurdle::detail::rk4_step(f, q, h);
    const Scalar c = std::cos(f.w), sn = std::sin(f.w);
    Rotation::State exact;
    exact.col(0) = c * start.col(0) - sn * start.col(1);
    exact.col(1) = sn * start.col(0) + c * start.col(1);
    return (q - exact).cwiseAbs().maxCoeff();
  };
  const Scalar coarse = error_after(0.02);
  const Scalar fine = error_after(0.01);
  INFO("errors " << coarse << " and " << fine);
  CHECK(coarse / fine == hurdle_test::Approx(16.0).epsilon(0.05));
}

TEST_CASE("step and joint_targets do not allocate", "[cpg][hopf]") {
  HopfCpg cpg(params_for(Gait::walk()));
  StepOverReflex reflex(StepOverReflex::Params{});
  hurdle::Vector q(8);
  (void)cpg.set_gait(Gait::trot());
  const long before = hurdle_test::allocations.load();
  for (int n = 0; n < 2000; ++n) {
    REQUIRE(hurdle_test::ok(cpg.step(n % 2 ? 1e-3 : 5e-3)));
    REQUIRE(hurdle_test::ok(cpg.joint_targets(q)));
    const hurdle::ReflexBoost b = reflex.update(1e-3, 0.05, 0.1, cpg.in_swing(hurdle::kRightFore));
    REQUIRE(hurdle_test::ok(cpg.set_leg_boost(reflex.leg(), b.hip, b.knee)));
    REQUIRE(hurdle_test::ok(cpg.set_stride_modulation(0.01 * (n % 7))));
  }
  CHECK(hurdle_test::allocations.load() == before);
}

// ---- the step-over reflex --------------------------------------------------

namespace {
/// A stepping leg that swings for ticks [30, 40) of every 40-tick stride.
bool synthetic_swing(long tick) { return tick % 40 >= 30; }
}  // namespace

TEST_CASE("reflex arms only inside k L", "[cpg][reflex]") {
  const Scalar L = 0.10;  // k L = 0.13
  auto armed_after = [&](Scalar distance, Scalar stride) {
    StepOverReflex r(StepOverReflex::Params{});
    (void)r.update(1e-3, distance, stride, false);
    return r.armed();
  };
  CHECK_FALSE(armed_after(0.131, L));
  CHECK_FALSE(armed_after(0.130, L));
  CHECK(armed_after(0.129, L));
  CHECK(armed_after(0.0, L));
  CHECK_FALSE(armed_after(std::nan(""), L));  // unknown distance
  CHECK_FALSE(armed_after(-0.01, L));         // obstacle already behind
  CHECK_FALSE(armed_after(0.05, 0.0));        // no usable stride length
  CHECK_FALSE(armed_after(0.05, std::nan("")));
  StepOverReflex::Params p;
  p.distance_factor = 2.0;
  StepOverReflex r(p);
  (void)r.update(1e-3, 0.19, L, false);
  CHECK(r.armed());
}

TEST_CASE("reflex boosts exactly the next full swing of its leg - then cools down", "[cpg][reflex]") {
  StepOverReflex::Params p;
  p.hip_boost = 0.2;
  p.knee_boost = 0.4;
  p.cooldown = 0.1;  // 100 ticks of 1 ms
  const Scalar dt = 1e-3;
  const Scalar L = 0.1;

  SECTION("armed in stance: the following swing, every tick of it, and nothing else") {
    StepOverReflex r(p);
    std::vector<long> boosted;
    for (long t = 0; t < 400; ++t) {
      // In range from tick 5 on, for the whole run.
      const Scalar d = t >= 5 ? 0.05 : 1.0;
      const hurdle::ReflexBoost b = r.update(dt, d, L, synthetic_swing(t));
      if (b.hip != 0 || b.knee != 0) {
        CHECK(b.hip == 0.2);
        CHECK(b.knee == 0.4);
        boosted.push_back(t);
      }
    }
    // First swing after arming: ticks 30..39. Cool-down 100 ticks from the
    // touchdown at 40 ends at tick 140, in stance; the next swing is 150..159.
    // Then touchdown at 160, cool-down to 260, next swing 270..279, and so on.
    std::vector<long> expected;
    for (long s : {30L, 150L, 270L, 390L})
      for (long t = s; t < s + 10 && t < 400; ++t) expected.push_back(t);
    CHECK(boosted == expected);
    CHECK(r.fired_count() == 4);
  }
  SECTION("armed mid-swing: that swing is let go, the next one is boosted") {
    StepOverReflex r(p);
    long first = -1;
    long count = 0;
    for (long t = 0; t < 100; ++t) {
      const Scalar d = t >= 34 ? 0.05 : std::nan("");
      const hurdle::ReflexBoost b = r.update(dt, d, L, synthetic_swing(t));
      if (t == 34) CHECK(r.armed());
      if (b.knee > 0) {
        if (first < 0) first = t;
        ++count;
      }
    }
    CHECK(first == 70);
    CHECK(count == 10);
  }
  SECTION("a leg already swinging at the first tick is not taken as a lift-off") {
    StepOverReflex r(p);
    (void)r.update(dt, 0.05, L, true);
    CHECK(r.armed());
    CHECK_FALSE(r.active());
    (void)r.update(dt, 0.05, L, true);
    CHECK_FALSE(r.active());
    (void)r.update(dt, 0.05, L, false);
    (void)r.update(dt, 0.05, L, true);
    CHECK(r.active());
  }
  SECTION("triggers inside the cool-down are ignored; after it they arm again") {
    StepOverReflex r(p);
    long t = 0;
    for (; t < 41; ++t) (void)r.update(dt, t == 0 ? 0.05 : std::nan(""), L, synthetic_swing(t));
    REQUIRE(r.fired_count() == 1);
    REQUIRE(r.state() == StepOverReflex::State::kIdle);
    CHECK(r.cooldown_left() == hurdle_test::Approx(0.1).margin(1e-12));
    CHECK_FALSE(r.arm_from_detection());
    (void)r.update(dt, 0.05, L, synthetic_swing(t++));
    CHECK_FALSE(r.armed());
    for (; t < 145; ++t) (void)r.update(dt, std::nan(""), L, synthetic_swing(t));
    CHECK(r.cooldown_left() == 0);
    CHECK(r.arm_from_detection());
    CHECK_FALSE(r.arm_from_detection());  // already armed
  }
}

TEST_CASE("reflex armed from the robot's detections - no distance known", "[cpg][reflex]") {
  StepOverReflex r(StepOverReflex::Params{});
  for (long t = 0; t < 20; ++t) (void)r.update(1e-3, std::nan(""), 0.1, synthetic_swing(t));
  CHECK_FALSE(r.armed());
  CHECK(r.arm_from_detection());
  long boosted = 0;
  for (long t = 20; t < 200; ++t) boosted += r.update(1e-3, std::nan(""), 0.1, synthetic_swing(t)).knee > 0;
  CHECK(boosted == 10);
  CHECK(r.fired_count() == 1);
}

TEST_CASE("reflex on the CPG: one high swing of the right fore - then back to normal", "[cpg][reflex][hopf]") {
  HopfCpg::Params cp = params_for(Gait::walk());
  HopfCpg cpg(cp);
  StepOverReflex::Params rp;
  rp.hip_boost = 0.2;
  rp.knee_boost = 0.4;
  rp.cooldown = 10.0;
  StepOverReflex reflex(rp);
  hurdle::Vector q(8);
  run(cpg, 1e-3, 2.0);
  // Knee peak of the right fore in each of its swings.
  std::vector<Scalar> peaks;
  std::vector<bool> was_boosted;
  bool in_swing = false;
  for (int n = 0; n < 5000; ++n) {
    REQUIRE(hurdle_test::ok(cpg.step(1e-3)));
    const bool swing = cpg.in_swing(hurdle::kRightFore);
    // The obstacle comes into range 1.5 s in and stays there.
    const Scalar d = n > 1500 ? 0.05 : 1.0;
    const hurdle::ReflexBoost b = reflex.update(1e-3, d, 0.1, swing);
    REQUIRE(hurdle_test::ok(cpg.set_leg_boost(reflex.leg(), b.hip, b.knee)));
    REQUIRE(hurdle_test::ok(cpg.joint_targets(q)));
    if (swing && !in_swing) {
      peaks.push_back(q(4 + 1));
      was_boosted.push_back(reflex.active());
    }
    if (swing) peaks.back() = std::max(peaks.back(), q(4 + 1));
    in_swing = swing;
  }
  REQUIRE(reflex.fired_count() == 1);
  const Scalar normal = cp.knee_offset(1) + cp.knee_amplitude(1);
  int high = 0;
  for (std::size_t s = 0; s < peaks.size(); ++s) {
    if (was_boosted[s]) {
      ++high;
      // Mid-swing is 0.125 s after lift-off: the τ_a = 50 ms filter has reached 1 − e^{−2.5} ≈ 92 %.
      CHECK(peaks[s] > normal + 0.85 * rp.knee_boost);
    } else if (s > 0 && was_boosted[s - 1]) {
      CHECK(peaks[s] < normal + 0.01);  // released: the filter has decayed over the 0.75 s stance
    }
  }
  CHECK(high == 1);
}

namespace {
/// One approach at one stride length per 40 ticks (L = 0.1, 1 ms ticks, the
/// swing in ticks [30, 40) as synthetic_swing), the paw at `first_lift_off`
/// + 3 L at the approach's first lift-off and moving L per stride; then 3 s
/// far from any obstacle, which outlasts the cool-down. Returns the paw's
/// distance at the boosted swing's lift-off, in stride lengths (NaN if none).
Scalar reflex_lift_off(StepOverReflex& r, Scalar first_lift_off) {
  const Scalar L = 0.1;
  Scalar boosted = std::nan("");
  for (long t = 0; t < 5 * 40; ++t) {
    // Ticks 0..29 stance, 30 the first lift-off; the paw advances uniformly.
    const Scalar d = (first_lift_off + 3) * L - L * static_cast<Scalar>(t - 30) / 40;
    const bool was_active = r.active();
    (void)r.update(1e-3, d >= 0 ? d : std::nan(""), L, synthetic_swing(t));
    if (r.active() && !was_active) boosted = d / L;
  }
  for (long t = 5 * 40; t < 5 * 40 + 3000; ++t) (void)r.update(1e-3, std::nan(""), L, synthetic_swing(t));
  return boosted;
}
}  // namespace

TEST_CASE("reflex arming hysteresis: an approach stays on the near side it took", "[cpg][reflex]") {
  // k = 1.3: the dissertation's rule boosts the first lift-off below 1.3 L,
  // so lift-offs at ... 2.35, 1.35, 0.35 L boost 0.35 L and lift-offs at
  // ... 2.25, 1.25, 0.25 L boost 1.25 L: a 0.1 L change of the approach
  // moves the boosted swing by a whole stride.
  StepOverReflex::Params p;
  p.cooldown = 0.5;
  SECTION("h = 0 is the fixed bound k L") {
    StepOverReflex r(p);
    CHECK(reflex_lift_off(r, 0.35) == hurdle_test::Approx(0.35).margin(1e-9));
    CHECK(reflex_lift_off(r, 0.25) == hurdle_test::Approx(1.25).margin(1e-9));
    CHECK(reflex_lift_off(r, 0.35) == hurdle_test::Approx(0.35).margin(1e-9));
    CHECK(r.arming_shift() == 0);
  }
  SECTION("h = 0.2: after a near-side lift-off the bound comes closer, by at most 0.2 L") {
    p.arming_hysteresis = 0.2;
    StepOverReflex r(p);
    // First approach: the fixed bound, lift-off 0.35 L; c = 0.35 - 0.8 = -0.45,
    // clamped to -0.2: the bound is now 1.1 L.
    CHECK(reflex_lift_off(r, 0.35) == hurdle_test::Approx(0.35).margin(1e-9));
    CHECK(r.arming_shift() == hurdle_test::Approx(-0.2).margin(1e-12));
    // 1.25 L is beyond 1.1 L: the approach stays on the near side, 0.25 L.
    CHECK(reflex_lift_off(r, 0.25) == hurdle_test::Approx(0.25).margin(1e-9));
    // A lift-off at 0.7 L sets c = 0.7 - 0.8 = -0.1, the bound 1.2 L.
    CHECK(reflex_lift_off(r, 0.7) == hurdle_test::Approx(0.7).margin(1e-9));
    CHECK(r.arming_shift() == hurdle_test::Approx(-0.1).margin(1e-9));
    // 1.25 L is beyond the bound 1.2 L: 0.25 L, and c = -0.2 again ...
    CHECK(reflex_lift_off(r, 0.25) == hurdle_test::Approx(0.25).margin(1e-9));
    // ... so at 1.05 L (below 1.1 L) the far swing is taken; c = 1.05 - 0.8
    // = 0.25 is clamped to 0: the bound is back at k L = 1.3 L, never beyond,
    // and 1.35 L is let go for 0.35 L.
    CHECK(reflex_lift_off(r, 0.05) == hurdle_test::Approx(1.05).margin(1e-9));
    CHECK(r.arming_shift() == 0);
    CHECK(reflex_lift_off(r, 0.35) == hurdle_test::Approx(0.35).margin(1e-9));
  }
  SECTION("an arming by detection leaves the bound where it was") {
    p.arming_hysteresis = 0.2;
    StepOverReflex r(p);
    CHECK(reflex_lift_off(r, 0.35) == hurdle_test::Approx(0.35).margin(1e-9));
    REQUIRE(r.arm_from_detection());
    for (long t = 0; t < 200; ++t) (void)r.update(1e-3, 0.05 * static_cast<Scalar>(t), 0.1, synthetic_swing(t));
    CHECK(r.fired_count() == 2);
    CHECK(r.arming_shift() == hurdle_test::Approx(-0.2).margin(1e-12));
  }
}

TEST_CASE("StepOverReflex rejects bad parameters naming them", "[cpg][reflex]") {
  auto with = [](auto edit) {
    return [edit] {
      StepOverReflex::Params p;
      edit(p);
      StepOverReflex r(p);
    };
  };
  expect_config_error(with([](StepOverReflex::Params& p) { p.leg = -1; }), "leg");
  expect_config_error(with([](StepOverReflex::Params& p) { p.distance_factor = 0; }), "distance_factor");
  expect_config_error(with([](StepOverReflex::Params& p) { p.hip_boost = -0.1; }), "hip_boost");
  expect_config_error(with([](StepOverReflex::Params& p) { p.knee_boost = std::nan(""); }), "knee_boost");
  expect_config_error(with([](StepOverReflex::Params& p) { p.cooldown = -1; }), "cooldown");
  expect_config_error(with([](StepOverReflex::Params& p) { p.arming_hysteresis = 0.5; }), "arming_hysteresis");
  expect_config_error(with([](StepOverReflex::Params& p) { p.arming_hysteresis = -0.1; }), "arming_hysteresis");
  expect_config_error(with([](StepOverReflex::Params& p) { p.arming_hysteresis = std::nan(""); }),
                      "arming_hysteresis");
}

TEST_CASE("reflex hip_hold: the hip boost outlasts the touchdown - the knee's does not", "[cpg][reflex]") {
  StepOverReflex::Params p;
  p.hip_boost = 0.3;
  p.knee_boost = 0.5;
  p.cooldown = 0.5;
  const Scalar dt = 1e-3;
  const Scalar L = 0.1;

  SECTION("held for hip_hold after the touchdown") {
    p.hip_hold = 0.0245;  // 25 ticks (not a whole number of them), shorter than the 30-tick stance
    StepOverReflex r(p);
    std::vector<long> knee, hip_only;
    for (long t = 0; t < 120; ++t) {
      const hurdle::ReflexBoost b = r.update(dt, t >= 5 ? 0.05 : 1.0, L, synthetic_swing(t));
      if (b.knee != 0) knee.push_back(t);
      if (b.hip != 0 && b.knee == 0) {
        CHECK(b.hip == 0.3);
        hip_only.push_back(t);
      }
    }
    // Swing 30..39 boosted in full; touchdown at 40, from where the hip alone
    // is held while 0.0245 s - k dt > 0: ticks 40..64 (25 ticks).
    std::vector<long> swing, hold;
    for (long t = 30; t < 40; ++t) swing.push_back(t);
    for (long t = 40; t < 65; ++t) hold.push_back(t);
    CHECK(knee == swing);
    CHECK(hip_only.size() == hold.size());
    CHECK(hip_only.front() == 40);
    CHECK(hip_only.back() == hold.back());
    CHECK(r.state() == StepOverReflex::State::kIdle);
    CHECK_FALSE(r.holding());
  }
  SECTION("a hold longer than the stance ends at the next lift-off") {
    p.hip_hold = 1.0;
    StepOverReflex r(p);
    long last_hip = -1;
    for (long t = 0; t < 110; ++t) {
      const hurdle::ReflexBoost b = r.update(dt, t >= 5 && t < 20 ? 0.05 : std::nan(""), L, synthetic_swing(t));
      if (b.hip != 0) last_hip = t;
    }
    // Stance 40..69, next lift-off at 70: the hold covers 40..69 only.
    CHECK(last_hip == 69);
    CHECK(r.fired_count() == 1);
  }
  SECTION("the default, 0, releases at the touchdown") {
    StepOverReflex r(p);
    long last_hip = -1;
    for (long t = 0; t < 120; ++t) {
      const hurdle::ReflexBoost b = r.update(dt, t >= 5 ? 0.05 : 1.0, L, synthetic_swing(t));
      if (b.hip != 0) last_hip = t;
    }
    CHECK(last_hip == 39);
  }
  SECTION("a negative or non-finite hold is refused") {
    p.hip_hold = -0.1;
    expect_config_error([&] { StepOverReflex r(p); }, "hip_hold");
    p.hip_hold = std::nan("");
    expect_config_error([&] { StepOverReflex r(p); }, "hip_hold");
  }
}

TEST_CASE("a period so long that the time-exact rates overflow is refused, not accepted as inf > 0", "[cpg][hopf]") {
  // With T = DBL_MAX and beta_d = 0.001, (1 - beta_d) T is within 0.1 % of
  // DBL_MAX and a = ((1 - beta_d) T - c eps) / pi adds c eps > 0 to it: a
  // overflows, and st = a + c, sw = a are inf. At T = 1 the same beta_d has
  // st < 0 (stance shorter than the switch's leak), so it is refused there
  // too. Found by the layers fuzzer: the CPG integrated inf rates to NaN.
  hurdle::HopfNetwork network(hurdle::HopfNetwork::Options{});
  Scalar st = 0, sw = 0;
  CHECK_FALSE(network.rates(0.001, 1.0, st, sw));
  CHECK_FALSE(network.rates(0.001, std::numeric_limits<Scalar>::max(), st, sw));
  CHECK(network.rates(0.5, std::numeric_limits<Scalar>::max(), st, sw));  // c = 0, a = T / (2 pi): finite
  CHECK(st == sw);
  CHECK(std::isfinite(st));
  HopfCpg cpg(HopfCpg::Params{});
  REQUIRE(cpg.set_period(std::numeric_limits<Scalar>::max()) == Status::ok);  // beta_d 0.75: finite rates
  CHECK(cpg.set_gait(Gait{0.001, 0.5}) == Status::bad_value);
  CHECK(cpg.target_gait().duty_factor == HopfCpg::Params{}.gait.duty_factor);
}
