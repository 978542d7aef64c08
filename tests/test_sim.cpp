// SPDX-License-Identifier: MIT
/// @file
/// The ODE quadruped example: sensors, walking, and a short learn-fixed whose learning signals must stop.
#include "support/catch.hpp"

#if defined(HURDLE_SIM_AVAILABLE)

#include <cmath>
#include <cstdint>
#include <map>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "quadruped/robot_file.hpp"
#include "quadruped/scenario.hpp"
#include "quadruped/trial.hpp"
#include "quadruped/world.hpp"

using hurdle_test::Approx;
using namespace quadruped;

namespace {

/// No learning signal, and every trial cleared, in the last `quiet` trials:
/// what the learning test asserts and what the baseline must fail.
[[maybe_unused]] bool signals_stopped(const Outcome& r, int quiet) {
  const int n = static_cast<int>(r.trials.size());
  if (n <= quiet) return false;
  for (int k = n - quiet; k < n; ++k) {
    if (r.trials[k].learning_signals != 0 || !r.trials[k].cleared || r.trials[k].fallen) return false;
  }
  return true;
}


Options quiet_options() {
  Options o;
  apply_robot(o, "bioloid");
  o.progress = false;
  return o;
}

}  // namespace

TEST_CASE("Table 4.2 lookup: values and relative noise interpolated linearly", "[sim][sensors]") {
  RangeLookup t;
  double v = 0, n = 0;
  t.at(0.0, v, n);
  CHECK(v == Approx(100));
  CHECK(n == Approx(0));
  t.at(0.1, v, n);
  CHECK(v == Approx(100));
  CHECK(n == Approx(0.01));
  t.at(0.3, v, n);
  CHECK(v == Approx(300));
  CHECK(n == Approx(0.055));
  t.at(0.7, v, n);
  CHECK(v == Approx(700));
  CHECK(n == Approx(0.15));
  t.at(1.5, v, n);  // beyond the table the last row holds
  CHECK(v == Approx(900));
  CHECK(n == Approx(0.2));
}

TEST_CASE("standing robot: chest rays scan the floor ahead, hip angle > 0 swings forward", "[sim][robot]") {
  Options o = quiet_options();
  World w(o.world, o.robot, o.range, 1);
  std::array<double, 8> q{};
  for (int leg = 0; leg < kLegs; ++leg) {
    q[leg] = is_fore(leg) ? 0.3 : 0.2;  // fore legs forward, straight; hind legs in the stance posture
    q[4 + leg] = is_fore(leg) ? 0.0 : 0.4;
  }
  w.robot().set_targets(q);
  for (int k = 0; k < 1500; ++k) w.step();
  double paw[3];
  w.robot().paw_position(kRightFore, paw);
  dVector3 hip;
  dBodyGetRelPointPos(w.robot().torso(), w.robot().hip_point(kRightFore)[0], 0, 0, hip);
  CHECK(paw[0] - hip[0] > 0.03);  // ~ 0.155 sin 0.3 = 0.046 m ahead of the hip
  CHECK(w.robot().hip_angle(kRightFore) == Approx(0.3).margin(0.01));
  CHECK(w.touch()[kRightFore].base_ground);
  // No obstacle: every ray hits the floor, at h / cos(angle) from the mount.
  const double h = w.range().origin()[2];
  CHECK(h == Approx(0.164).margin(0.008));
  for (int i = 0; i < w.range().count(); ++i) {
    const double a = (22.5 + 5.0 * i) * M_PI / 180.0;
    CHECK(w.range().distance()[i] == Approx(h / std::cos(a)).margin(0.02));
  }
  // An obstacle in front shortens the rays that reach it, and only those.
  w.place_obstacle(w.range().origin()[0] + 0.2, w.range().origin()[1]);
  w.step();
  int shorter = 0;
  for (int i = 0; i < w.range().count(); ++i) {
    const double a = (22.5 + 5.0 * i) * M_PI / 180.0;
    if (w.range().distance()[i] < h / std::cos(a) - 0.005) ++shorter;
  }
  CHECK(shorter >= 1);
  CHECK(shorter <= 4);
}

/// Sum of the masses of the robot's bodies, kg.
static double total_mass(const Robot& r) {
  double m = 0;
  for (dBodyID b : r.bodies()) {
    dMass bm;
    dBodyGetMass(b, &bm);
    m += bm.mass;
  }
  return m;
}

TEST_CASE("robot files: the Bioloid's body as its URDF gives it", "[sim][robot]") {
  Options o = quiet_options();
  World w(o.world, o.robot, o.range, 1);
  // torso 1.0 kg + 4 legs x (thigh 0.08 + shank 0.05); 9 bodies.
  CHECK(total_mass(w.robot()) == Approx(1.52));
  CHECK(w.robot().bodies().size() == 9u);
  // hip to paw bottom: thigh 0.075 + shank 0.080 + paw radius 0.010.
  CHECK(w.robot().leg_length() == Approx(0.165));
  CHECK(w.robot().paw_radius() == Approx(0.010));
  CHECK(o.range.count == 10);
  CHECK(o.learner.features == 8);
  CHECK(o.learner.phases == 16);
}

TEST_CASE("robot files: the AIBO of chapter 4.1", "[sim][robot][aibo]") {
  Options o;
  apply_robot(o, "aibo");
  o.progress = false;
  CHECK(o.range.count == 5);
  CHECK(o.learner.phases == 40);
  CHECK(o.learner.features == 10);  // 4 hip swings, 4 base touches, pitch, roll
  World w(o.world, o.robot, o.range, 1);
  // torso 1.05 kg + 4 legs x (shoulder 0.02 + thigh 0.09 + shank 0.04) = 1.65 kg (ERS-7); 13 bodies.
  CHECK(total_mass(w.robot()) == Approx(1.65));
  CHECK(w.robot().bodies().size() == 13u);
  CpgBrain brain(o.gait, o.trial.reflex_k);
  Corridor<CpgBrain> corridor(w, brain, o.trial);
  for (int k = 0; k < 200; ++k) corridor.tick();  // settles from the zero pose, still nearly level
  // Level body: (0 deg + 45) / 90.
  CHECK(corridor.frame().feature_count == 10);
  CHECK(corridor.frame().features[8] == Approx(0.5).margin(0.03));
  CHECK(corridor.frame().features[9] == Approx(0.5).margin(0.03));
  // The five rays at 30, 40, ..., 70 deg off the vertical meet the floor at h / cos(angle).
  const double h = w.range().origin()[2];
  for (int i = 0; i < 5; ++i) {
    const double a = (30.0 + 10.0 * i) * M_PI / 180.0;
    CHECK(w.range().distance()[i] == Approx(h / std::cos(a)).margin(0.02));
  }
}

TEST_CASE("walk: the CPG walks the robot straight without falling", "[sim][walk]") {
  Options o = quiet_options();
  o.scenario = "walk";
  o.strides = 15;
  std::ostringstream out, err;
  const Outcome r = run_scenario(o, out, err);
  INFO(out.str());
  CHECK(r.success);  // not fallen, heading drift < 10 deg
  CHECK(r.stride_length > 0.05);
  CHECK(r.stride_length < 0.09);
}

/// Signals in the last `quiet` trials of a run.
[[maybe_unused]] int late_signals(const Outcome& r, int quiet) {
  int n = 0;
  for (std::size_t k = r.trials.size() > static_cast<std::size_t>(quiet) ? r.trials.size() - quiet : 0;
       k < r.trials.size(); ++k)
    n += r.trials[k].learning_signals;
  return n;
}

// The closed loop runs in the C++17 build only; the C++20 build compiles
// the same code, and a second run of it would double the suite's time.
#if __cplusplus < 202002L
TEST_CASE("learn-fixed: a lift-off off target is the controller's own signal, and --no-learning has none",
          "[sim][learn]") {
  // From 4.3 L the untrained reflex lifts off ~8.5 cm (1.25 L) ahead, beyond
  // the target's 0.77 + 0.18 L (docs/learning.md §17): the first trial's
  // lift-off is a signal. Without learning the controller gives none.
  Options o = quiet_options();
  o.scenario = "learn-fixed";
  o.trials = 2;
  o.distance = 4.3;
  o.seed = 1;
  std::ostringstream out, err;
  const Outcome learning = run_scenario(o, out, err);
  REQUIRE(learning.trials.size() == 2);
  CHECK(learning.trials[0].reflex_start_distance / learning.stride_length > 0.95);
  CHECK(learning.trials[0].own_signals == 1);
  o.learn = false;
  const Outcome baseline = run_scenario(o, out, err);
  REQUIRE(baseline.trials.size() == 2);
  for (const TrialResult& t : baseline.trials) CHECK(t.own_signals == 0);
}

TEST_CASE("learn-fixed: learned in at least 17 of 20 runs over a stride, 4 seeds", "[sim][learn]") {
  // Five start distances spread over one stride, so the obstacle meets the
  // gait in five different phases, and four seeds, each of which also draws
  // the world's variations (friction, servo gain, obstacle, start and
  // heading per trial). Learned: no signal and every trial cleared in the
  // last 6 of 12 trials. The goal is >= 95 % over a stride in a campaign
  // (docs/learning.md). By this criterion, read off the first 12 trials of
  // the default's campaign (docs/learning.md §17, 20 seeds) at these five
  // starts, a run fails 2 % of the time (2 of 100), and single runs flip
  // with an ulp: at p = 0.02, 4 or more of 20 fail with probability 0.06 %,
  // while a rate of 50 % passes with probability 0.13 %.
  // Without learning the same starts must leave something to learn, and
  // learning must at least halve the late signals.
  const double distances[] = {4.1, 4.3, 4.5, 4.7, 4.9};
  const std::uint64_t seeds[] = {1, 2, 3, 4};
  constexpr int kTrials = 12, kQuiet = 6;
  int late = 0, late_trials = 0, base_late = 0, base_trials = 0, fell = 0, learned = 0, runs = 0;
  std::ostringstream log;
  for (const double d : distances) {
    for (const std::uint64_t seed : seeds) {
      Options o = quiet_options();
      o.scenario = "learn-fixed";
      o.trials = kTrials;
      o.distance = d;
      o.seed = seed;
      std::ostringstream out, err;
      const Outcome r = run_scenario(o, out, err);
      ++runs;
      late += late_signals(r, kQuiet);
      late_trials += kQuiet;
      learned += signals_stopped(r, kQuiet) ? 1 : 0;
      fell += (!r.trials.empty() && r.trials.back().fallen) ? 1 : 0;
      log << d << "L seed " << seed << ": " << r.verdict << '\n';
      if (seed == seeds[0]) {
        o.learn = false;  // the same trials, signals recorded but not learned
        const Outcome b = run_scenario(o, out, err);
        base_late += late_signals(b, kQuiet);
        base_trials += kQuiet;
        fell += (!b.trials.empty() && b.trials.back().fallen) ? 1 : 0;
        log << d << "L seed " << seed << " without learning: " << b.verdict << '\n';
      }
    }
  }
  INFO(log.str() << "learned " << learned << " of " << runs << "; late signals " << late << " of " << late_trials
                 << " trials with learning, " << base_late << " of " << base_trials << " without");
  CHECK(fell == 0);
  CHECK(learned >= 17);
  REQUIRE(base_late > 0);  // there is something to learn from these starts
  CHECK(static_cast<double>(late) / late_trials <= 0.5 * static_cast<double>(base_late) / base_trials);
}

TEST_CASE("gait-switch: restarting the confidence at a gait change readapts LMS faster, 2 seeds",
          "[sim][detection][gait]") {
  // Strides to readapt after the trot and after the walk, LMS with the
  // confidence rate. Restarted (the default), beta climbs from 0 by at most
  // 0.2 + 0.8 beta an iteration (Eq. 3.18), so mu >= 0.5 eta for the first
  // three strides: about half static eta's speed at worst. The
  // dissertation's beta stays near its fixed point 0.4-0.6 (mu <= 0.6 eta)
  // once the errors have filled Eq. 3.19's window, and starts at ~0.9.
  // Strides to readapt per switch of each stage, from one run.
  auto readapt = [](double kept, std::uint64_t seed) {
    Options o = quiet_options();
    o.scenario = "gait-switch";
    o.seed = seed;
    o.learner.kept_at_gait_change = kept;
    std::ostringstream out, err;
    const Outcome r = run_scenario(o, out, err);
    const auto j = nlohmann::json::parse(r.json);
    REQUIRE_FALSE(j.at("fell").get<bool>());
    std::map<std::string, nlohmann::json> by_stage;
    for (const auto& c : j.at("configs")) by_stage[c.at("name").get<std::string>()] = c.at("readapt_strides");
    return by_stage;
  };
  for (const std::uint64_t seed : {1, 2}) {
    auto with_restart = readapt(0.0, seed);
    const auto restarted = with_restart["lms-adaptive"];
    const auto fast = with_restart["lms-static"];
    const auto dissertation = readapt(1.0, seed)["lms-adaptive"];
    INFO("seed " << seed << ": restarted " << restarted << ", kept " << dissertation << ", static " << fast);
    for (int s = 1; s <= 2; ++s) {  // the trot and the walk after it
      REQUIRE(restarted[s].is_number());
      REQUIRE(fast[s].is_number());
      CHECK(restarted[s].get<int>() <= 2 * fast[s].get<int>() + 1);
      CHECK((dissertation[s].is_null() || restarted[s].get<int>() < dissertation[s].get<int>()));
    }
  }
}
#endif

#else

TEST_CASE("sim: the ODE quadruped example was not built (no ODE)", "[sim]") { SUCCEED("skipped"); }

#endif
