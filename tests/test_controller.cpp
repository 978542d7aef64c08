// SPDX-License-Identifier: MIT
// The controller: compile-time composition, tick status handling, and the
// closed loop on a kinematic stand-in robot (tests/support/kinematic_robot.hpp):
// learning signals stop for one start distance and for several, and what is
// learned at d holds at d +- one stride length.
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "hurdle/controller.hpp"
#include "hurdle/novelty/confidence_gain.hpp"
#include "hurdle/predict/newton.hpp"
#include "hurdle/predict/nlms.hpp"
#include "hurdle/predict/rls.hpp"
#include "support/catch.hpp"
#include "support/fake_policies.hpp"
#include "support/kinematic_robot.hpp"

using namespace hurdle;

// Every member of the default and of the other shipped combinations compiles.
template class hurdle::Controller<>;
template class hurdle::Controller<Newton, ConfidenceRate, GaussianGain>;
template class hurdle::Controller<Nlms, ConfidenceRate, GaussianGain>;
template class hurdle::Controller<Rls, ConfidenceRate, GaussianGain>;
template class hurdle::Controller<Lms, ConstantRate, GaussianGain>;
template class hurdle::Controller<Lms, ConfidenceRate, ConfidenceGain>;
template class hurdle::Controller<Newton, ConfidenceRate, ConfidenceGain>;
template class hurdle::DetectionStage<Rls, ConfidenceRate, ConfidenceGain>;
// ConfidenceGain reads beta, which ConstantRate does not have: DetectionStage
// refuses that pair at compile time (detection.hpp).
static_assert(hurdle::gain_needs_confidence_v<ConfidenceGain> && !hurdle::rate_has_confidence_v<ConstantRate>);
static_assert(!hurdle::gain_needs_confidence_v<GaussianGain> && hurdle::rate_has_confidence_v<ConfidenceRate>);

namespace {

struct NotAMap {
  struct Params {};
};

template <class T, class = void>
struct can_compose : std::false_type {};
template <class T>
struct can_compose<T, std::void_t<decltype(sizeof(T))>> : std::true_type {};

using Loop = hurdle_test::ClosedLoop<Controller<>>;

struct Run {
  std::vector<int> signals;  // per trial
  int trials_to_learn() const {
    // Trials until the last signal (0 if there never was one).
    int last = -1;
    for (std::size_t t = 0; t < signals.size(); ++t)
      if (signals[t] != 0) last = static_cast<int>(t);
    return last + 1;
  }
  int signals_in(std::size_t from, std::size_t to) const {
    int n = 0;
    for (std::size_t t = from; t < to && t < signals.size(); ++t) n += signals[t] != 0 ? 1 : 0;
    return n;
  }
};

Controller<>::Params loop_params() {
  Controller<>::Params p;  // Bioloid grid 10 x 16 x 8, dissertation's policies
  return p;
}

void print(const char* label, Scalar d, const Run& r) {
  std::printf("%-26s d = %.3f m: ", label, d);
  for (int s : r.signals) std::printf("%c", s == 0 ? '.' : (s > 0 ? '+' : '-'));
  std::printf("  (last signal at trial %d)\n", r.trials_to_learn());
}

}  // namespace

TEST_CASE("Controller composes only models of the concepts", "[controller][concept]") {
  STATIC_REQUIRE(is_learning_map_v<StmMap>);
  STATIC_REQUIRE_FALSE(is_learning_map_v<NotAMap>);
  STATIC_REQUIRE(is_pattern_generator_v<HopfCpg>);
  STATIC_REQUIRE_FALSE(is_pattern_generator_v<StmMap>);
  STATIC_REQUIRE(std::is_same_v<Controller<>::Predictor, Lms>);
  STATIC_REQUIRE(std::is_same_v<Controller<>::Rate, ConfidenceRate>);
  STATIC_REQUIRE(std::is_same_v<Controller<>::Gain, GaussianGain>);
  STATIC_REQUIRE(std::is_same_v<Controller<>::Map, StmMap>);
  STATIC_REQUIRE(std::is_same_v<Controller<>::Cpg, HopfCpg>);
}

TEST_CASE("Tick rejects bad dt and sizes - counts bad samples - and keeps walking", "[controller][status]") {
  Controller<> c(loop_params());
  Vector f = Vector::Zero(8), r = Vector::Constant(10, 300.0), q = Vector::Zero(8);
  TickInput in;
  REQUIRE(c.tick(f, r, in, q).status == TickStatus::ok);
  const Vector held = q;
  in.dt = 0.0;
  CHECK(c.tick(f, r, in, q).status == TickStatus::bad_dt);
  CHECK(q == held);
  in.dt = -1e-3;
  CHECK(c.tick(f, r, in, q).status == TickStatus::bad_dt);
  in.dt = std::numeric_limits<Scalar>::quiet_NaN();
  CHECK(c.tick(f, r, in, q).status == TickStatus::bad_dt);
  in.dt = 1.0;  // > max_dt = 0.05 s
  CHECK(c.tick(f, r, in, q).status == TickStatus::bad_dt);
  CHECK(c.bad_ticks() == 4);
  in.dt = 1e-3;
  Vector short_ranges = Vector::Zero(9);
  CHECK(c.tick(f, short_ranges, in, q).status == TickStatus::bad_size);
  r(3) = std::numeric_limits<Scalar>::infinity();
  const Scalar phase_before = c.cpg().stride_phase();
  CHECK(c.tick(f, r, in, q).status == TickStatus::rejected_sample);
  CHECK(c.rejected_samples() == 1);
  CHECK(c.cpg().stride_phase() != phase_before);  // the CPG still ran
  CHECK(c.ticks() == 2);
}

namespace {
/// The ConfigError that constructing a C from p throws, its message; "" if none.
template <class C>
std::string config_error(const typename C::Params& p) {
  try {
    C c(p);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("Config errors name the controller's parameter", "[controller][config]") {
  Controller<>::Params p = loop_params();
  p.stride_gain = -1.0;
  CHECK(config_error<Controller<>>(p).find("stride_gain") != std::string::npos);
}

TEST_CASE("Closed loop: signals stop for one start distance - and the learning holds at d +- L",
          "[controller][closed_loop]") {
  Controller<> c(loop_params());
  hurdle_test::KinematicRobot robot;
  Loop loop(c, robot);
  loop.walk(40.0);  // flat ground first: the model learns what to expect
  const Scalar stride = loop.stride_length();
  REQUIRE(stride == hurdle_test::Approx(0.07).epsilon(0.01));
  const Scalar d = 0.33;
  Run fixed;
  for (int t = 0; t < 20; ++t) fixed.signals.push_back(loop.trial(d).signal);
  print("one distance", d, fixed);
  CHECK(fixed.signals_in(0, 20) >= 1);  // it had something to learn
  CHECK(fixed.trials_to_learn() <= 8);
  CHECK(fixed.signals_in(10, 20) == 0);

  // One stride further or nearer gives the same activation pattern one
  // stride earlier or later: nothing new to learn.
  Run shifted;
  for (int t = 0; t < 8; ++t) shifted.signals.push_back(loop.trial(d + stride).signal);
  for (int t = 0; t < 8; ++t) shifted.signals.push_back(loop.trial(d - stride).signal);
  print("then d + L, then d - L", d, shifted);
  CHECK(shifted.signals_in(0, 16) <= 1);
  CHECK(loop.failed_ticks() == 0);
}

TEST_CASE("Closed loop: signals stop for each of several start distances", "[controller][closed_loop]") {
  int learned = 0, needed_learning = 0;
  for (Scalar d : {0.33, 0.34, 0.35, 0.36, 0.37}) {
    Controller<> c(loop_params());
    hurdle_test::KinematicRobot robot;
    Loop loop(c, robot);
    loop.walk(40.0);
    Run run;
    for (int t = 0; t < 20; ++t) run.signals.push_back(loop.trial(d).signal);
    print("fresh controller", d, run);
    needed_learning += run.signals_in(0, 1);
    learned += run.signals_in(10, 20) == 0 ? 1 : 0;
    CHECK(run.trials_to_learn() <= 10);
  }
  CHECK(needed_learning >= 3);  // most start distances fail before learning
  CHECK(learned == 5);
}

TEST_CASE("Closed loop: one controller learns three alternating start distances", "[controller][closed_loop]") {
  Controller<> c(loop_params());
  hurdle_test::KinematicRobot robot;
  Loop loop(c, robot);
  loop.walk(40.0);
  const Scalar distances[3] = {0.33, 0.35, 0.36};
  Run run;
  for (int t = 0; t < 60; ++t) run.signals.push_back(loop.trial(distances[t % 3]).signal);
  print("alternating 0.33/0.35/0.36", 0.0, run);
  // Patterns that share cells need more trials (the dissertation's Fig. 5.26).
  CHECK(run.signals_in(40, 60) == 0);
  CHECK(loop.failed_ticks() == 0);
}

TEST_CASE("The reflex can arm from the robot's own detections - without a distance", "[controller][reflex]") {
  Controller<>::Params p = loop_params();
  p.reflex_trigger = ReflexTrigger::detection;
  hurdle_test::KinematicRobot robot;
  robot.rays_meet_face = true;
  // Ray i meets the ground a_i = 6.8 + 3.3 i cm ahead of the paw (the
  // sensors' origin: b = 0) at a slant of hypot(a_i, h) m, read as 1000 per m.
  p.obstacle.reach.resize(10);
  for (Index i = 0; i < 10; ++i) {
    const Scalar ahead = robot.first_ray_ahead + robot.ray_spacing * static_cast<Scalar>(i);
    p.obstacle.reach(i) = ahead / std::hypot(ahead, robot.sensor_height) / 1000.0;
  }
  Controller<> c(p);
  Loop loop(c, robot);
  loop.walk(40.0);
  // Each ray first reads the obstacle's face at its own distance, then its
  // top beyond it; the tracker takes each ray's first detection, so the
  // reflex arms as the dissertation's rule would from the true distance:
  // the lift-off is within k L = 1.3 L of the obstacle, and before the paw
  // reaches it.
  const Scalar k_L = p.reflex.distance_factor * robot.stride_at_base_amplitude;
  int fired = 0;
  for (int t = 0; t < 5; ++t) {
    const auto out = loop.trial(0.33);
    fired += out.reflex_fired ? 1 : 0;
    if (out.reflex_fired) {
      CHECK(out.takeoff_gap > 0.0);
      CHECK(out.takeoff_gap <= k_L);
    }
  }
  CHECK(fired == 5);
  CHECK(c.reflex().fired_count() == 5);
}

namespace {
/// A PatternGenerator that records what the controller asks of it: a 1 s
/// stride of 1000 ticks, the right fore leg in swing for ticks 750..999.
class SpyCpg {
 public:
  static constexpr const char* name = "SpyCpg";
  struct Params : hurdle::NoParams {};
  explicit SpyCpg(const Params&) {}
  void step(Scalar) noexcept { ++ticks_; }
  Scalar stride_phase() const noexcept { return static_cast<Scalar>(ticks_ % 1000) / 1000.0; }
  bool in_swing(Index leg) const noexcept { return leg == kRightFore && ticks_ % 1000 >= 750; }
  void joint_targets(VectorView q) const noexcept { q.setZero(); }
  void set_stride_modulation(Scalar a) noexcept { modulation = a; }
  void set_leg_boost(Index leg, Scalar hip, Scalar knee) noexcept {
    boost_leg = leg;
    hip_boost = hip;
    knee_boost = knee;
  }
  template <class V>
  void visit_state(V&&) const noexcept {}
  Scalar modulation = 0, hip_boost = 0, knee_boost = 0;
  Index boost_leg = -1;

 private:
  long ticks_ = 0;
};

/// The map's output bl of c set to `value`, as a state loader would.
template <class Ctrl>
void set_bl(Ctrl& c, Scalar value) {
  auto set = [value](const char* name, auto& member, auto&&...) {
    if constexpr (std::is_same_v<std::decay_t<decltype(member)>, Scalar>) {
      if (std::string(name) == "map.bl") member = value;
    }
  };
  c.visit_state(set);
}

/// The boosted leg's total hip amplitude change (modulation + boost) on every
/// tick of the reflex swing, with the map's output bl held at a known value.
std::vector<Scalar> reflex_hip_change(bool ignores_modulation, Scalar max_modulation = 1e300) {
  using Spied = Controller<Lms, ConfidenceRate, GaussianGain, StmMap, SpyCpg>;
  Spied::Params p;
  p.reflex.hip_boost = 0.3;
  p.reflex.knee_boost = 0.5;
  p.stride_gain = 2.0;
  p.reflex_ignores_modulation = ignores_modulation;
  p.max_stride_modulation = max_modulation;
  p.map.tau_bl = 1e9;  // bl stays where it is put for the few seconds of this test
  Spied c(p);
  // k_bl bl = 2 * (-0.04) = -0.08 rad.
  set_bl(c, -0.04);
  Vector f = Vector::Zero(8), r = Vector::Constant(10, 300.0), q = Vector::Zero(8);
  TickInput in;
  in.stride_length = 0.1;
  std::vector<Scalar> change;
  for (int t = 0; t < 2000; ++t) {
    in.obstacle_distance = 0.05;  // inside 1.3 L: armed at once, boosts the first full swing
    REQUIRE(c.tick(f, r, in, q).status == TickStatus::ok);
    if (c.reflex().active()) {
      CHECK(c.cpg().boost_leg == kRightFore);
      CHECK(c.cpg().knee_boost == 0.5);
      change.push_back(c.cpg().modulation + c.cpg().hip_boost);
    }
  }
  return change;
}

/// Every activation and STM cell of c's map set to `value`, as a state loader would.
template <class Ctrl>
void set_every_memory(Ctrl& c, Scalar value) {
  auto set = [value](const char* name, auto& member, auto&&...) {
    if constexpr (std::is_same_v<std::decay_t<decltype(member)>, Vector>) {
      if (std::string(name) == "map.memory" || std::string(name) == "map.activation") member.setConstant(value);
    }
  };
  c.visit_state(set);
}

/// max |x_stm| over the map after each of 2000 ticks of the spy CPG, with
/// every memory set to 0.5 at the start and the reflex armed at once.
std::vector<Scalar> memory_through_a_step_over(bool forget_after_reflex) {
  using Spied = Controller<Lms, ConfidenceRate, GaussianGain, StmMap, SpyCpg>;
  Spied::Params p;
  p.reflex.hip_hold = 0.1;
  p.forget_after_reflex = forget_after_reflex;
  Spied c(p);
  set_every_memory(c, 0.5);
  Vector f = Vector::Zero(8), r = Vector::Constant(10, 300.0), q = Vector::Zero(8);
  TickInput in;
  in.stride_length = 0.1;
  in.obstacle_distance = 0.05;
  std::vector<Scalar> largest;
  for (int t = 0; t < 2000; ++t) {
    REQUIRE(c.tick(f, r, in, q).status == TickStatus::ok);
    largest.push_back(c.map().memory().maxCoeff());
  }
  return largest;
}
}  // namespace

namespace {
struct LiftOff {
  long signals_before = 0, signals_after = 0;  // learning_signals() before and on the lift-off tick
  Vector memory, weights;                      // the map's on the lift-off tick
  Scalar distance = 0;                         // lift_off_distance() then
  Controller<Lms, ConfidenceRate, GaussianGain, StmMap, SpyCpg> controller;
};

/// Ticks the spy CPG (stride 0.1 m) with the obstacle `distance` m ahead
/// until the reflex lifts off (tick 750: armed at once), every memory 0.5
/// at the start, the map's norm free (its size is the update's).
LiftOff lift_off_at(Scalar distance, bool lift_off_learning, Scalar max_strength = 4) {
  using Spied = Controller<Lms, ConfidenceRate, GaussianGain, StmMap, SpyCpg>;
  Spied::Params p;
  p.lift_off_learning = lift_off_learning;
  p.max_signal_strength = max_strength;
  p.map.min_weight_norm = 1e-9;
  p.map.max_weight_norm = 1e9;
  LiftOff out{0, 0, Vector(), Vector(), 0, Spied(p)};
  Spied& c = out.controller;
  set_every_memory(c, 0.5);
  Vector f = Vector::Zero(8), r = Vector::Constant(10, 300.0), q = Vector::Zero(8);
  TickInput in;
  in.stride_length = 0.1;
  in.obstacle_distance = distance;
  for (int t = 0; t < 1000 && !c.reflex().active(); ++t) {
    out.signals_before = c.learning_signals();
    REQUIRE(c.tick(f, r, in, q).status == TickStatus::ok);
  }
  REQUIRE(c.reflex().active());
  out.signals_after = c.learning_signals();
  out.memory = c.map().memory();
  out.weights = c.map().weights();
  out.distance = c.lift_off_distance();
  return out;
}
}  // namespace

TEST_CASE("lift_off_learning: a lift-off off its target is a signal, graded by its distance from it",
          "[controller][reflex][graded]") {
  // 0.05 m at a 0.1 m stride: 0.5 L, 0.27 L short of the target 0.77 L,
  // beyond the tolerance 0.18 L: a -1 ("shorten") of strength 0.27 / 0.18
  // = 1.5 on the lift-off tick; from w = 0 that is w = -1.5 alpha c x_stm
  // (Eq. 3.28, alpha 5, c 0.1).
  const LiftOff off = lift_off_at(0.05, true);
  CHECK(off.distance == Approx(0.5));
  CHECK(off.signals_before == 0);
  CHECK(off.signals_after == 1);
  REQUIRE(off.memory.minCoeff() > 0.3);
  for (Index k = 0; k < off.weights.size(); ++k) CHECK(off.weights[k] == Approx(-1.5 * 5 * 0.1 * off.memory[k]));
  // The dissertation's: the lift-off is no signal.
  const LiftOff plain = lift_off_at(0.05, false);
  CHECK(plain.distance == Approx(0.5));
  CHECK(plain.signals_after == 0);
  CHECK(plain.weights.isZero(0));
  // 1.25 L: 0.48 L too far, a +1 of strength 2.67, capped at 2.
  const LiftOff far = lift_off_at(0.125, true, 2.0);
  CHECK(far.signals_after == 1);
  for (Index k = 0; k < far.weights.size(); ++k) CHECK(far.weights[k] == Approx(2.0 * 5 * 0.1 * far.memory[k]));
}

TEST_CASE("lift_off_learning: a lift-off within the tolerance is no signal, and grades the touch after it",
          "[controller][reflex][graded]") {
  // 0.07 m: 0.7 L, 0.07 L from the target, within 0.18 L.
  LiftOff near = lift_off_at(0.07, true);
  CHECK(near.signals_after == 0);
  CHECK(near.weights.isZero(0));
  // A touch then has the strength 0.07 / 0.18 and the lift-off's sign: too
  // near, -1, whichever side was touched.
  const Vector memory = near.controller.map().memory();
  REQUIRE(near.controller.learning_signal(+1));
  const Vector w = near.controller.map().weights();
  for (Index k = 0; k < w.size(); ++k) CHECK(w[k] == Approx(-0.07 / 0.18 * 5 * 0.1 * memory[k]));
  // Without lift_off_learning a touch is strength 1.
  LiftOff plain = lift_off_at(0.07, false);
  const Vector plain_memory = plain.controller.map().memory();
  REQUIRE(plain.controller.learning_signal(+1));
  const Vector pw = plain.controller.map().weights();
  for (Index k = 0; k < pw.size(); ++k) CHECK(pw[k] == Approx(5 * 0.1 * plain_memory[k]));
}

TEST_CASE("forget_after_reflex: the map's memories are cleared on the tick the step-over's hold ends",
          "[controller][reflex][forget]") {
  // The spy's swing is ticks 749-998 (0-based), touchdown at 999; the hip
  // hold of 0.1 s runs 100 ticks more, so the step-over ends at tick
  // 1098-1100 (the hold's countdown rounds). The memory, 0.5 at the start,
  // decays with tau_stm <= 3 s: above 0.5 e^{-1.1 / 2} = 0.29 until then.
  const auto kept = memory_through_a_step_over(false);
  const auto cleared = memory_through_a_step_over(true);
  for (int t = 0; t < 1098; ++t) {
    CAPTURE(t);
    CHECK(cleared[t] == kept[t]);
    CHECK(cleared[t] > 0.29);
  }
  for (int t = 1101; t < 2000; ++t) {
    CAPTURE(t);
    CHECK(cleared[t] == 0.0);
    CHECK(kept[t] > 0.2);  // 0.5 e^{-2 / 2}: the dissertation's map only decays
  }
}

TEST_CASE("reflex_ignores_modulation: the reflex swing's hip amplitude is A + k_rs whatever bl is",
          "[controller][reflex]") {
  // The spy's first swing starts at tick 750 (1-based tick 750 is in swing
  // after the controller's step): 250 ticks of boost.
  const auto fixed = reflex_hip_change(true);
  REQUIRE(fixed.size() == 250);
  for (Scalar v : fixed) CHECK(v == hurdle_test::Approx(0.3).margin(1e-12));
  // The dissertation's composition: A + k_bl bl + k_rs = A - 0.08 + 0.3.
  const auto added = reflex_hip_change(false);
  REQUIRE(added.size() == 250);
  for (Scalar v : added) CHECK(v == hurdle_test::Approx(0.3 - 0.08).margin(1e-9));
  // max_stride_modulation 0.05 clamps k_bl bl = -0.08 to -0.05.
  const auto clamped = reflex_hip_change(false, 0.05);
  REQUIRE(clamped.size() == 250);
  for (Scalar v : clamped) CHECK(v == hurdle_test::Approx(0.3 - 0.05).margin(1e-12));
}

namespace {
/// Late learning signals of one controller facing start distances drawn from
/// 7 evenly spaced positions over one stride (the dissertation's Fig. 5.28
/// set-up on the kinematic stand-in): signals in the last 50 of 150 trials.
int late_signals_seven_positions(Scalar max_weight_norm, unsigned seed) {
  Controller<>::Params p = loop_params();
  p.map.max_weight_norm = max_weight_norm;
  Controller<> c(p);
  hurdle_test::KinematicRobot robot;
  robot.rng.seed(seed);
  Loop loop(c, robot);
  loop.walk(40.0);
  const Scalar stride = loop.stride_length();
  std::mt19937 pick(seed);
  std::uniform_int_distribution<int> position(0, 6);
  int late = 0;
  for (int t = 0; t < 150; ++t) {
    const Scalar d = 0.33 + stride * static_cast<Scalar>(position(pick)) / 7.0;
    const int signal = loop.trial(d).signal;
    if (t >= 100 && signal != 0) ++late;
  }
  CHECK(loop.failed_ticks() == 0);
  return late;
}
}  // namespace

TEST_CASE("Closed loop: seven start positions - a growing weight norm cuts the late signals",
          "[controller][closed_loop]") {
  // With the unit norm each pattern's response is bounded by its memory's
  // norm, so positions that need a large stride change keep failing; with
  // max_weight_norm = 4 repeated failures grow the response. Neither gets
  // every position right (noise keeps learned positions near the clean
  // window's edge), so the claim is relative: fewer than half the late
  // signals, summed over three seeds.
  int unit = 0, grown = 0;
  for (unsigned seed : {1u, 2u, 3u}) {
    unit += late_signals_seven_positions(1.0, seed);
    grown += late_signals_seven_positions(4.0, seed);
  }
  std::printf("seven positions, signals in the last 50 of 150 trials (3 seeds): unit norm %d, norm <= 4 %d\n", unit,
              grown);
  CHECK(unit >= 45);  // unlearned: at least 0.3 of the 150 late trials fail
  CHECK(2 * grown < unit);
}

namespace {
namespace {
/// SpyCpg with the nominal hip amplitude and the period that
/// lift_off_in_effective_strides reads.
class SizedSpyCpg : public SpyCpg {
 public:
  static constexpr const char* name = "SizedSpyCpg";
  struct Params : hurdle::NoParams {
    Eigen::Vector4d hip_amplitude = Eigen::Vector4d::Constant(0.16);
  };
  explicit SizedSpyCpg(const Params&) : SpyCpg(SpyCpg::Params{}) {}
  Scalar period() const noexcept { return 1.0; }
};
}  // namespace

TEST_CASE("lift_off_in_effective_strides: the lift-off in strides of the modulated gait", "[controller][reflex][graded]") {
  using Sized = Controller<Lms, ConfidenceRate, GaussianGain, StmMap, SizedSpyCpg>;
  Sized::Params p;
  p.lift_off_learning = true;
  p.lift_off_in_effective_strides = true;
  Sized c(p);
  Vector f = Vector::Zero(8), r = Vector::Constant(10, 300.0), q = Vector::Zero(8);
  TickInput in;
  in.stride_length = 0.1;
  in.obstacle_distance = 0.07;
  for (int t = 0; t < 1000 && !c.reflex().active(); ++t) {
    set_bl(c, 0.02);  // with zero weights, each tick's Eq. 3.30 takes bl to 0.02 e^(-dt / tau_bl)
    REQUIRE(c.tick(f, r, in, q).status == TickStatus::ok);
  }
  REQUIRE(c.reflex().active());
  // m = k_bl bl = 2 * 0.02 e^(-0.001 / 0.2) on every tick; its mean over the
  // period T = 1 s after n ticks is m (1 - (1 - dt / T)^n), and the lift-off
  // 0.07 m is 0.7 L of the nominal 0.1 m stride, 0.7 A / (A + mean) of the
  // modulated one (A = 0.16 rad). The reflex arms at once and lifts off on
  // the swing's first tick, n = 751: mean 0.0210, 0.6187 strides.
  const Scalar m = 2 * 0.02 * std::exp(-0.001 / 0.2);
  const auto n = static_cast<Scalar>(c.ticks());
  const Scalar mean = m * (1 - std::pow(1 - 0.001, n));
  CHECK(c.lift_off_distance() == Approx(0.7 * 0.16 / (0.16 + mean)));
  CHECK(c.lift_off_distance() == Approx(0.6187).margin(0.002));
  // Without it the same lift-off is 0.7 strides.
  p.lift_off_in_effective_strides = false;
  Sized plain(p);
  for (int t = 0; t < 1000 && !plain.reflex().active(); ++t) {
    set_bl(plain, 0.02);
    REQUIRE(plain.tick(f, r, in, q).status == TickStatus::ok);
  }
  CHECK(plain.lift_off_distance() == Approx(0.7));
}

TEST_CASE("lift_off_in_effective_strides: the tracker's odometry walks the modulated stride", "[controller][tracker]") {
  using Sized = Controller<Lms, ConfidenceRate, GaussianGain, StmMap, SizedSpyCpg>;
  const auto walked_after = [](bool effective) {
    Sized::Params p;
    p.lift_off_learning = true;
    p.lift_off_in_effective_strides = effective;
    p.obstacle.reach = Vector::Constant(10, 0.5);  // tracks; no obstacle is ever seen
    Sized c(p);
    Vector f = Vector::Zero(8), r = Vector::Constant(10, 300.0), q = Vector::Zero(8);
    TickInput in;
    in.stride_length = 0.1;
    for (int t = 0; t < 2000; ++t) {
      set_bl(c, 0.02);
      REQUIRE(c.tick(f, r, in, q).status == TickStatus::ok);
    }
    Scalar walked = -1;
    auto read = [&walked](const char* name, auto& member, auto&&...) {
      if constexpr (std::is_same_v<std::decay_t<decltype(member)>, Scalar>) {
        const std::string n(name);
        if (n.size() > 7 && n.compare(n.size() - 7, 7, ".walked") == 0) walked = member;
      }
    };
    c.visit_state(read);
    return walked;
  };
  // The spy's phase steps 1/1000 a tick and the profile is uniform: the
  // 1999 advances after the first walk 0.1 m / 1000 each, times
  // (A + mean) / A under the flag, the mean before tick t being
  // m (1 - 0.999^(t-1)) with m = 2 * 0.02 e^(-0.001 / 0.2), A = 0.16.
  CHECK(walked_after(false) == Approx(1999 * 1e-4));
  const Scalar m = 2 * 0.02 * std::exp(-0.001 / 0.2);
  const Scalar sum_of_means = m * (1999 - 0.999 * (1 - std::pow(0.999, 1999)) / 0.001);
  CHECK(walked_after(true) == Approx(1e-4 * (1999 + sum_of_means / 0.16)));
}

TEST_CASE("lift_off_in_effective_strides needs a CPG with a hip amplitude and a period", "[controller][config]") {
  using Spied = Controller<Lms, ConfidenceRate, GaussianGain, StmMap, SpyCpg>;
  Spied::Params p;
  p.lift_off_learning = true;
  p.lift_off_in_effective_strides = true;
  CHECK(config_error<Spied>(p).find("lift_off_in_effective_strides") != std::string::npos);
}

/// The controller around fake detection policies and a recording map:
/// only the composition is under test.
using Faked = Controller<hurdle_test::FakePredictor, hurdle_test::FakeRate, hurdle_test::FakeGain,
                         hurdle_test::FakeMap>;

Faked::Params faked_params() {
  Faked::Params p;
  p.shape = GridShape{3, 4, 2};
  p.detection.threshold = 0.1;
  p.detection.predictor.expected = 0.5;
  p.raw.range_scaling = StrideDivider::RangeScaling::configured_max;
  p.raw.range_max = Vector::Constant(3, 300.0);
  return p;
}
}  // namespace

TEST_CASE("lift_off_learning needs a map that takes a signal's strength", "[controller][config]") {
  Faked::Params p = faked_params();
  p.lift_off_learning = true;
  CHECK(config_error<Faked>(p).find("lift_off_learning") != std::string::npos);
}

TEST_CASE("forget_after_reflex needs a map that can forget", "[controller][config]") {
  Faked::Params p = faked_params();
  p.forget_after_reflex = true;
  CHECK(config_error<Faked>(p).find("forget_after_reflex") != std::string::npos);
}

TEST_CASE("with fake policies: each completed phase's signed detections reach the map once, the tick's bin is "
          "integrated",
          "[controller]") {
  Faked c(faked_params());
  Vector f = Vector::Zero(2), q = Vector::Zero(8);
  // Normalised ranges are range / 300: d = (1, 0.5, 1) - 0.5 = (0.5, 0, 0.5).
  const Vector r = (Vector(3) << 300.0, 150.0, 300.0).finished();
  std::vector<Index> bins;
  long completed = 0;
  for (int t = 0; t < 3000; ++t) {
    bins.push_back(c.current_phase());
    const TickResult res = c.tick(f, r, TickInput{}, q);
    REQUIRE(res.status == TickStatus::ok);
    completed += res.phase_completed ? 1 : 0;
  }
  const auto& map = c.map();
  REQUIRE(map.integrated.size() == bins.size());
  CHECK(map.integrated == bins);  // the bin of the stride phase before each tick's step
  REQUIRE(static_cast<long>(map.novelties.size()) == completed);
  CHECK(completed > 8);
  for (const auto& n : map.novelties) {
    CHECK(n.o(0) == 0.5);  // g d, signed, above th: passed on as it is
    CHECK(n.o(1) == 0.0);
    CHECK(n.o(2) == 0.5);
  }
  CHECK(c.detection().predictor().learned == completed);
}

TEST_CASE("set_gait tells the rate schedule and the gain rule of a new target gait only", "[controller][gait]") {
  Faked c(faked_params());
  const int& changes = c.detection().rate().gait_changes;
  const int& gain_changes = c.detection().gain().gait_changes;
  CHECK(c.set_gait(Gait::walk()) == Status::ok);  // the CPG's default: no change
  CHECK(changes == 0);
  CHECK(c.set_gait(Gait::trot()) == Status::ok);
  CHECK(changes == 1);
  CHECK(c.cpg().target_gait() == Gait::trot());
  CHECK(c.set_gait(Gait::trot()) == Status::ok);
  CHECK(changes == 1);
  CHECK(c.set_gait(Gait{1.5, 0.5}) == Status::bad_value);  // duty factor outside (0, 1): refused
  CHECK(changes == 1);
  CHECK(c.cpg().target_gait() == Gait::trot());
  CHECK(c.set_gait(Gait::walk()) == Status::ok);
  CHECK(changes == 2);
  CHECK(gain_changes == changes);
}

TEST_CASE("with fake policies: a bad sample is counted once and reaches no layer but the CPG", "[controller]") {
  Faked c(faked_params());
  Vector f = Vector::Zero(2), q = Vector::Zero(8);
  const Vector good = Vector::Constant(3, 300.0);
  const Vector bad = (Vector(3) << 300.0, std::numeric_limits<Scalar>::quiet_NaN(), 300.0).finished();
  const Vector far = Vector::Constant(3, 2e6);  // beyond max_range
  int n_bad = 0, n_far = 0;
  for (int t = 0; t < 2000; ++t) {
    const bool is_bad = t % 97 == 5, is_far = t % 89 == 7;
    const TickResult res = c.tick(f, is_bad ? bad : (is_far ? far : good), TickInput{}, q);
    if (is_bad) {
      ++n_bad;
      CHECK(res.status == TickStatus::rejected_sample);
    } else if (is_far) {
      ++n_far;
      CHECK(res.status == TickStatus::out_of_range);
    }
  }
  CHECK(c.rejected_samples() == n_bad);
  CHECK(c.out_of_range_samples() == n_far);
  CHECK(c.raw().rejected_samples() == 0);  // never handed to the raw layer
  CHECK(c.raw().range_max().maxCoeff() == 300.0);
  CHECK(c.map().integrated.size() == 2000u);  // the map and CPG still run every tick
}

// ObstacleTracker: every expected value below is worked out by hand from the
// class comment's definitions (walked distance L per stride; a detection at
// a_i r_i ahead with variance (sigma_r a_i r_i)^2 + sigma_0^2; distance =
// p - s + b), with the inverse-variance mean written out, not the gain form.
namespace {

ObstacleTracker::Params tracker_params() {
  ObstacleTracker::Params p;
  p.reach = (Vector(3) << 0.001, 0.002, 0.0).finished();  // sensor 2 is not tracked
  p.paw_offset = 0.03;
  p.relative_noise = 0.05;
  p.noise_floor = 0.003;
  p.drift = 0.0;
  p.gate = 3;
  p.min_detections = 1;
  return p;
}

template <class F>
std::string config_error_of(F&& make) {
  try {
    make();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError)";
}

// One phase of ticks with the given raw ranges, then its detections.
void phase(ObstacleTracker& t, const Vector& ranges, const Vector& o) {
  REQUIRE(t.take_ranges(ranges) == Status::ok);
  REQUIRE(t.phase_completed(o) == Status::ok);
}

}  // namespace

TEST_CASE("ObstacleTracker: a detection's distance, walked off at L per stride", "[controller][tracker]") {
  ObstacleTracker t(3, tracker_params());
  REQUIRE(std::isnan(t.distance()));
  REQUIRE(t.advance(0.0, 0.07) == Status::ok);
  // Two ticks of ranges: the phase's mean is (100 + 200) / 2 = 150 units.
  REQUIRE(t.take_ranges((Vector(3) << 100, 500, 500).finished()) == Status::ok);
  phase(t, (Vector(3) << 200, 500, 500).finished(), (Vector(3) << -0.5, 0, -1).finished());
  // Sensor 0: 0.001 m/unit x 150 = 0.15 m ahead of the sensors, the paw 0.03 behind them.
  CHECK(t.distance() == hurdle_test::Approx(0.18).margin(1e-12));
  CHECK(t.detections() == 1);
  // A quarter stride of 0.07 m, then 0.6 more across the stride's wrap: 0.85 x 0.07 walked.
  REQUIRE(t.advance(0.25, 0.07) == Status::ok);
  CHECK(t.distance() == hurdle_test::Approx(0.18 - 0.0175).margin(1e-12));
  REQUIRE(t.advance(0.85, 0.07) == Status::ok);
  REQUIRE(t.advance(0.1, 0.07) == Status::ok);
  CHECK(t.distance() == hurdle_test::Approx(0.18 - 0.07 * 1.1).margin(1e-12));
  // Positive detections (farther than predicted) and untracked sensors are no measurement.
  phase(t, (Vector(3) << 10, 10, 10).finished(), (Vector(3) << 0.9, 0, -1).finished());
  CHECK(t.detections() == 1);
}

TEST_CASE("ObstacleTracker: consistent detections are averaged by their variances, a far one starts anew",
          "[controller][tracker]") {
  ObstacleTracker t(3, tracker_params());
  REQUIRE(t.advance(0.0, 0.07) == Status::ok);
  phase(t, (Vector(3) << 150, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());  // 0.15 m
  phase(t, (Vector(3) << 0, 80, 0).finished(), (Vector(3) << 0, -1, 0).finished());   // 0.16 m
  const double r1 = 0.05 * 0.15 * 0.05 * 0.15 + 0.003 * 0.003;
  const double r2 = 0.05 * 0.16 * 0.05 * 0.16 + 0.003 * 0.003;
  const double mean = (0.15 / r1 + 0.16 / r2) / (1 / r1 + 1 / r2);
  CHECK(t.detections() == 2);
  CHECK(t.distance() == hurdle_test::Approx(mean + 0.03).epsilon(1e-12));
  CHECK(t.deviation() == hurdle_test::Approx(std::sqrt(1 / (1 / r1 + 1 / r2))).epsilon(1e-12));
  // 0.40 m is ~20 standard deviations away: a new obstacle, on its own.
  phase(t, (Vector(3) << 400, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());
  CHECK(t.detections() == 1);
  CHECK(t.distance() == hurdle_test::Approx(0.43).margin(1e-12));
}

TEST_CASE("ObstacleTracker: unknown until min_detections, forgotten a stride past the paw, drift widens",
          "[controller][tracker]") {
  ObstacleTracker::Params p = tracker_params();
  p.min_detections = 2;
  p.drift = 0.001;
  ObstacleTracker t(3, p);
  REQUIRE(t.advance(0.0, 0.1) == Status::ok);
  phase(t, (Vector(3) << 150, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());
  CHECK(std::isnan(t.distance()));
  phase(t, (Vector(3) << 0, 75, 0).finished(), (Vector(3) << 0, -1, 0).finished());  // 0.002 x 75: 0.15 m too
  REQUIRE(t.distance() == hurdle_test::Approx(0.18).margin(1e-12));
  const double r = 0.05 * 0.15 * 0.05 * 0.15 + 0.003 * 0.003;
  REQUIRE(t.deviation() == hurdle_test::Approx(std::sqrt(r / 2)).epsilon(1e-12));
  // Half a stride of 0.1 m adds 0.001 x 0.05 to the variance.
  REQUIRE(t.advance(0.5, 0.1) == Status::ok);
  CHECK(t.deviation() == hurdle_test::Approx(std::sqrt(r / 2 + 0.00005)).epsilon(1e-12));
  CHECK(t.distance() == hurdle_test::Approx(0.13).margin(1e-12));
  // 0.2 more walked: -0.07, less than a stride behind the paw, still kept; 0.04 more and it is gone.
  for (int k = 0; k < 2; ++k) {
    REQUIRE(t.advance(0.0, 0.1) == Status::ok);
    REQUIRE(t.advance(0.5, 0.1) == Status::ok);
  }
  CHECK(t.distance() == hurdle_test::Approx(-0.07).margin(1e-12));
  REQUIRE(t.advance(0.9, 0.1) == Status::ok);
  CHECK(std::isnan(t.distance()));
  CHECK(t.detections() == 0);
}

TEST_CASE("ObstacleTracker: a sensor's later detections of the obstacle (its top) confirm it but do not move it",
          "[controller][tracker]") {
  for (const bool first_only : {true, false}) {
    ObstacleTracker::Params p = tracker_params();
    p.first_detection_per_sensor = first_only;
    ObstacleTracker t(3, p);
    REQUIRE(t.advance(0.0, 0.07) == Status::ok);
    phase(t, (Vector(3) << 150, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());  // 0.15 m, the face
    phase(t, (Vector(3) << 156, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());  // 0.156 m, the top
    const double r1 = 0.05 * 0.15 * 0.05 * 0.15 + 0.003 * 0.003;
    const double r2 = 0.05 * 0.156 * 0.05 * 0.156 + 0.003 * 0.003;
    const double both = (0.15 / r1 + 0.156 / r2) / (1 / r1 + 1 / r2);
    CHECK(t.detections() == 2);  // the top confirms the obstacle either way
    CHECK(t.distance() == hurdle_test::Approx((first_only ? 0.15 : both) + 0.03).epsilon(1e-12));
    // Another sensor's first detection is measured either way.
    phase(t, (Vector(3) << 0, 80, 0).finished(), (Vector(3) << 0, -1, 0).finished());  // 0.16 m
    const double r3 = 0.05 * 0.16 * 0.05 * 0.16 + 0.003 * 0.003;
    const double with_third = first_only ? (0.15 / r1 + 0.16 / r3) / (1 / r1 + 1 / r3)
                                         : (0.15 / r1 + 0.156 / r2 + 0.16 / r3) / (1 / r1 + 1 / r2 + 1 / r3);
    CHECK(t.detections() == 3);
    CHECK(t.distance() == hurdle_test::Approx(with_third + 0.03).epsilon(1e-12));
    // Sensor 0 far outside the gate (0.40 m): a new obstacle, measured (min_detections 1).
    phase(t, (Vector(3) << 400, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());
    CHECK(t.detections() == 1);
    CHECK(t.distance() == hurdle_test::Approx(0.43).margin(1e-12));
    // In the new track sensor 0 has been seen and sensor 1 not.
    phase(t, (Vector(3) << 404, 200, 0).finished(), (Vector(3) << -1, -1, 0).finished());
    const double ra = 0.05 * 0.40 * 0.05 * 0.40 + 0.003 * 0.003;
    const double rb = 0.05 * 0.404 * 0.05 * 0.404 + 0.003 * 0.003;
    const double new_track = first_only ? (0.40 / ra + 0.40 / ra) / (2 / ra)
                                        : (0.40 / ra + 0.404 / rb + 0.40 / ra) / (2 / ra + 1 / rb);
    CHECK(t.detections() == 3);
    CHECK(t.distance() == hurdle_test::Approx(new_track + 0.03).epsilon(1e-12));
  }
}

TEST_CASE("ObstacleTracker: a detection inconsistent with the track and its candidate starts a new candidate",
          "[controller][tracker]") {
  ObstacleTracker::Params p = tracker_params();
  p.min_detections = 2;
  ObstacleTracker t(3, p);
  REQUIRE(t.advance(0.0, 0.07) == Status::ok);
  phase(t, (Vector(3) << 150, 75, 0).finished(), (Vector(3) << -1, -1, 0).finished());  // 0.15 m twice: known
  REQUIRE(t.distance() == hurdle_test::Approx(0.18).margin(1e-12));
  phase(t, (Vector(3) << 400, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());  // a candidate at 0.40 m
  CHECK(t.distance() == hurdle_test::Approx(0.18).margin(1e-12));
  // 0.60 m fits neither: it replaces the candidate, and its second sighting
  // (another sensor, 0.002 x 300) confirms it as the obstacle.
  phase(t, (Vector(3) << 600, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());
  CHECK(t.distance() == hurdle_test::Approx(0.18).margin(1e-12));
  phase(t, (Vector(3) << 0, 300, 0).finished(), (Vector(3) << 0, -1, 0).finished());
  CHECK(t.detections() == 2);
  CHECK(t.distance() == hurdle_test::Approx(0.63).margin(1e-12));
}

TEST_CASE("ObstacleTracker: bad input is refused with nothing changed", "[controller][tracker]") {
  ObstacleTracker t(3, tracker_params());
  REQUIRE(t.advance(0.0, 0.07) == Status::ok);
  CHECK(t.take_ranges(Vector::Ones(2)) == Status::bad_size);
  CHECK(t.phase_completed(Vector::Constant(4, -1)) == Status::bad_size);
  CHECK(t.detections() == 0);
  CHECK(t.advance(1.0, 0.07) == Status::bad_value);
  CHECK(t.advance(0.5, 0.0) == Status::bad_value);
  CHECK(t.advance(std::nan(""), 0.07) == Status::bad_value);
  CHECK(t.set_paw_offset(std::numeric_limits<double>::infinity()) == Status::bad_value);
  CHECK(t.paw_offset() == 0.03);
  // Nothing walked by the refused calls: a detection now reads as taken.
  phase(t, (Vector(3) << 150, 0, 0).finished(), (Vector(3) << -1, 0, 0).finished());
  CHECK(t.distance() == hurdle_test::Approx(0.18).margin(1e-12));
  ObstacleTracker::Params wrong = tracker_params();
  wrong.reach = Vector::Ones(2);
  CHECK(config_error_of([&] { ObstacleTracker(3, wrong); }).find("reach.size()") != std::string::npos);
  wrong.reach = (Vector(3) << 0.001, -0.001, 0).finished();
  CHECK(config_error_of([&] { ObstacleTracker(3, wrong); }).find("reach (a)[i] must be >= 0") != std::string::npos);
}

TEST_CASE("nominal_step_over: no stride modulation from the reflex's lift-off until the step-over ends",
          "[controller][reflex]") {
  // bl held at -0.04 with k_bl 2: k_bl bl = -0.08 rad on every tick but those
  // that begin with the reflex swinging or holding, where it is 0. The
  // modulation is set before the reflex's update, so the lift-off tick
  // itself still has it and the tick the hold ends has none.
  for (const bool nominal : {false, true}) {
    using Spied = Controller<Lms, ConfidenceRate, GaussianGain, StmMap, SpyCpg>;
    Spied::Params p;
    p.stride_gain = 2.0;
    p.reflex.hip_hold = 0.1;
    p.nominal_step_over = nominal;
    p.map.tau_bl = 1e9;
    Spied c(p);
    set_bl(c, -0.04);
    Vector f = Vector::Zero(8), r = Vector::Constant(10, 300.0), q = Vector::Zero(8);
    TickInput in;
    in.stride_length = 0.1;
    in.obstacle_distance = 0.05;  // armed at once
    int stepping_ticks = 0;
    for (int t = 0; t < 2000; ++t) {
      const bool stepping = c.reflex().active() || c.reflex().holding();
      REQUIRE(c.tick(f, r, in, q).status == TickStatus::ok);
      CAPTURE(nominal, t);
      CHECK(c.cpg().modulation == hurdle_test::Approx(nominal && stepping ? 0.0 : -0.08).margin(1e-12));
      stepping_ticks += stepping ? 1 : 0;
    }
    CHECK(stepping_ticks >= 350);  // the 250-tick swing and the 100-tick hold
  }
}
