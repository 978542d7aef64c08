// SPDX-License-Identifier: MIT
/// @file
/// hurdle_quadruped: runs a scenario of the ODE quadruped and prints a verdict.
#include <CLI/CLI.hpp>

#include <cmath>
#include <fstream>
#include <iostream>
#include <string>

#include "quadruped/scenario.hpp"

int main(int argc, char** argv) {
  quadruped::Options o;
  CLI::App app{"hurdle_quadruped: a Bioloid-sized ODE quadruped whose CPG learns, with hurdle, to step over an obstacle"};
  std::string names;
  for (const auto& n : quadruped::scenario_names()) names += (names.empty() ? "" : ", ") + n;
  app.add_option("scenario", o.scenario, "scenario to run: " + names)->capture_default_str();
  app.add_option("--trials", o.trials, "number of trials")->capture_default_str()->check(CLI::Range(1, 1000000));
  std::string distance = "4.6L";
  app.add_option("--distance", distance,
                 "start distance from the fore-right paw to the obstacle: metres (e.g. 0.4) or measured stride "
                 "lengths L with a trailing L (e.g. 4.6L; L is measured in the warm-up)")
      ->capture_default_str();
  // The seed is unsigned: without this "-5" would wrap around.
  const CLI::Validator digits_only(
      [](std::string& text) {
        return text.empty() || text.find_first_not_of("0123456789") != std::string::npos
                   ? std::string("must be a non-negative integer, got " + text)
                   : std::string();
      },
      "");
  app.add_option("--seed", o.seed, "seed of the range-sensor noise")->capture_default_str()->check(digits_only);
  app.add_option("--predictor", o.predictor, "forward model: lms, newton, nlms or rls")->capture_default_str();
  app.add_option("--gain", o.gain, "novelty gain rule: gaussian or confidence")->capture_default_str();
  // Above 0.02 s the robot falls; above the controller's max_dt (0.05 s) the
  // controller refuses every tick, the warm-up measures L = 0 and the first
  // trial never ends.
  app.add_option("--dt", o.world.dt, "physics and controller step, s")
      ->capture_default_str()
      ->check(CLI::Range(1e-4, 0.02));
  app.add_option("--strides", o.strides, "walk: strides to measure")->capture_default_str()->check(CLI::Range(1, 1000000));
  app.add_option("--aps", o.aps, "learn-many: evenly spaced start positions in [d + L, d + 2L)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--phases", o.learner.phases, "n_p, stride phases of the learner's grid")->capture_default_str();
  app.add_option("--period", o.gait.period, "stride period T, s")->capture_default_str();
  app.add_option("--hip-amplitude", o.gait.hip_amplitude, "CPG hip-swing amplitude, rad")->capture_default_str();
  app.add_option("--knee-amplitude", o.gait.knee_amplitude, "CPG knee flexion in swing, rad")->capture_default_str();
  app.add_option("--reflex-hip", o.gait.reflex_hip, "reflex extra hip amplitude k_rs, rad")->capture_default_str();
  app.add_option("--reflex-distance", o.trial.reflex_k,
                 "k: the reflex arms when the paw is nearer the obstacle than k L (the dissertation's 1.3)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 5.0));
  app.add_option("--gap-strides", o.trial.gap_strides,
                 "strides walked with no obstacle between trials (the memory of one trial fades in them)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  app.add_option("--reflex-knee", o.gait.reflex_knee, "reflex extra knee amplitude k_rk, rad")->capture_default_str();
  app.add_option("--stride-gain", o.learner.stride_gain, "k_bl, rad of hip amplitude per unit of bl")
      ->capture_default_str();
  app.add_option("--alpha-stm", o.learner.alpha_stm, "alpha_stm of Eq. 3.28, the size of one learning step")
      ->capture_default_str();
  app.add_option("--stm-c", o.learner.stm_c,
                 "c of Eq. 3.28: a weight's step is proportional to |w| + c, so a larger c lets new cells catch up "
                 "with established ones")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-weight-norm", o.learner.max_weight_norm,
                 "cap on each phase's weight norm ||w_j||; 1 is the dissertation's unit norm, more lets repeated "
                 "signals grow the response")
      ->capture_default_str();
  app.add_option("--tau-bl", o.learner.tau_bl,
                 "tau_bl of Eq. 3.30, s: how long bl keeps a phase's synapse s_j (0.2: a few phases)")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 100.0));
  app.add_option("--stm-time-scale", o.learner.stm_time_scale,
                 "T_s of Eq. 3.26, s: stretches the STM cells' rise and decay times")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 100.0));
  app.add_option("--max-modulation", o.learner.max_stride_modulation,
                 "bound on the stride modulation k_bl bl, rad (default: none)")
      ->check(CLI::Range(1e-6, 10.0));
  app.add_option("--threshold", o.learner.threshold, "detection threshold (Eq. 3.21), normalised units")
      ->capture_default_str();
  app.add_flag("--no-learning{false}", o.learn, "baseline: record the learning signals but do not learn");
  app.add_option("--reflex-hip-hold", o.gait.reflex_hip_hold,
                 "s the reflex hip boost outlasts the CPG's touchdown (0: released at touchdown, the library's "
                 "default)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 5.0));
  app.add_flag("--reflex-with-modulation{false}", o.gait.reflex_ignores_modulation,
               "the reflex swing's hip amplitude includes the stride modulation (the library's default)");
  app.add_option("--servo-speed", o.robot.servo_max_speed, "servo speed limit, rad/s")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--servo-gain", o.robot.servo_gain, "servo gain K, 1/s")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--friction", o.world.friction, "Coulomb friction of the paws")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_flag("--knee-in-front{false}", o.robot.fore_paw_flexes_forward,
               "fore knees flex the paw backward-up (knee in front) instead of forward-up");
  app.add_option("--obstacle-height", o.world.obstacle_height, "m")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1.0));
  app.add_option("--obstacle-depth", o.world.obstacle_depth, "m, along the path")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1.0));
  app.add_option("--noise", o.range.lookup.noise_scale, "factor on Table 4.2's range noise (0 = none)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--out", o.out_dir, "directory for CSV logs");
  app.add_option("--json", o.json_file, "file for the JSON summary");
  app.add_option("--load", o.load_file,
                 "trial scenarios: start from this learned state (a hurdle state file written by --save with the "
                 "same options)");
  app.add_option("--save", o.save_file, "trial scenarios: write the learned state to this file after the last trial");
  app.add_flag("--no-heading-reset{false}", o.trial.heading_reset, "do not reset the heading at each trial start");
  bool quiet = false;
  app.add_flag("-q,--quiet", quiet, "no progress on stderr");
  std::string own;
  for (const auto& d : quadruped::scenario_defaults("learn-many")) own += " " + d.flag + " " + d.value;
  app.footer("learn-many uses its own settings unless they are given:" + own +
             " (it says which on stderr); every other scenario uses the defaults shown.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; a bad option exits 2, as a bad configuration does below.
    return app.exit(e) == 0 ? 0 : 2;
  }
  o.progress = !quiet;
  std::string chosen;
  for (const auto& d : quadruped::scenario_defaults(o.scenario)) {
    if (app.count(d.flag) > 0) continue;
    app.get_option(d.flag)->add_result(d.value)->run_callback();
    chosen += " " + d.flag + " " + d.value;
  }
  if (!chosen.empty() && o.progress) std::cerr << o.scenario << " uses its own settings:" << chosen << '\n';
  // With the knee in front, the fore legs' stance posture mirrors the hind legs'.
  if (!o.robot.fore_paw_flexes_forward) o.gait.fore_hip_offset = -o.gait.fore_hip_offset;
  {
    // Metres, or stride lengths with a trailing L; the whole text must be the number.
    const bool in_strides = !distance.empty() && (distance.back() == 'L' || distance.back() == 'l');
    const std::string number = in_strides ? distance.substr(0, distance.size() - 1) : distance;
    std::size_t used = 0;
    double value = 0;
    try {
      value = std::stod(number, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (number.empty() || used != number.size() || !(value > 0) || !std::isfinite(value)) {
      std::cerr << "hurdle_quadruped: --distance '" << distance
                << "' is not a positive number of metres (e.g. 0.4) or of stride lengths (e.g. 4.6L)\n";
      return 2;
    }
    o.distance = value;
    o.distance_in_strides = in_strides;
  }
  try {
    const quadruped::Outcome r = quadruped::run_scenario(o, std::cout, std::cerr);
    if (!o.json_file.empty()) {
      std::ofstream f(o.json_file);
      f << r.json << '\n';
      if (!f) throw std::runtime_error("cannot write " + o.json_file);
    }
    std::cout << r.verdict << std::endl;
    return r.success ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "hurdle_quadruped: " << e.what() << '\n';
    return 2;
  }
}
