// SPDX-License-Identifier: MIT
/// @file
/// The single-run command line of hurdle_quadruped (cli/run_cli.hpp).
#include "cli/run_cli.hpp"

#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <stdexcept>

#include "cli/output_paths.hpp"
#include "quadruped/robot_file.hpp"
#include "hurdle_build_info.hpp"

namespace quadruped::cli {
namespace {

std::string joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

/// "0.5" -> 0.5, "16" -> 16, "true" -> true; anything else stays text.
nlohmann::json typed(const std::string& text) {
  if (text == "true") return true;
  if (text == "false") return false;
  if (!text.empty()) {
    char* end = nullptr;
    errno = 0;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() + text.size() && errno == 0 && std::isfinite(v)) {
      if (text.find_first_of(".eE") == std::string::npos && std::abs(v) < 9e15) return static_cast<long long>(v);
      return v;
    }
  }
  return text;
}

/// Where the pose log is and how to watch it.
void print_replay_hint(const std::string& poses, std::ostream& out) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(poses, ec);
  const std::string abs = std::filesystem::absolute(poses, ec).string();
  out << "poses: " << poses << " (" << (ec ? 0.0 : static_cast<double>(bytes) / 1e6) << " MB)\n";
#ifdef HURDLE_REPLAY_DIR
  out << "replay: node " << HURDLE_REPLAY_DIR << "/serve.mjs " << abs << "   (then open the address it prints)\n"
      << "    or open " << HURDLE_REPLAY_DIR << "/page/index.html in a browser and pick the file\n"
      << "  mp4: node " << HURDLE_REPLAY_DIR << "/export_mp4.mjs " << abs << " replay.mp4 [--trial N]\n";
#else
  out << "replay: the replay page was not built (it needs node and npm; examples/ode_quadruped/README.md, "
         "\"3D replay\")\n";
#endif
}

}  // namespace

const std::vector<std::string>& output_flags() {
  static const std::vector<std::string> flags{"--out", "--json", "--save", "--poses", "--poses-rate", "--quiet"};
  return flags;
}

std::unique_ptr<CLI::App> make_run_app(RunCommand& c) {
  Options& o = c.options;
  auto app = std::make_unique<CLI::App>(
      "hurdle_quadruped: a Bioloid-sized ODE quadruped whose CPG learns, with hurdle, to step over an obstacle.\n"
      "  hurdle_quadruped SCENARIO [options]         one run\n"
      "  hurdle_quadruped sweep SCENARIO [options]   a campaign over a grid of options and seeds (sweep --help)");
  app->add_option("scenario", o.scenario, "scenario to run")
      ->capture_default_str()
      ->check(CLI::IsMember(scenario_names()));
  // First among the options: the robot file's settings are the defaults the options below may change.
  const auto load_robot = [&o](const std::string& r) {
    try {
      apply_robot(o, r);
    } catch (const RobotFileError& e) {
      throw CLI::ValidationError(e.what());
    }
  };
  app->add_option_function<std::string>("--robot", load_robot,
                                        "robot: bioloid, aibo, or the path of a robot side file (docs/robot-files.md)")
      ->default_str("bioloid")
      ->force_callback();
  app->add_option("--trials", o.trials, "number of trials")->capture_default_str()->check(CLI::Range(1, 1000000));
  app->add_option("--distance", c.distance,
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
  app->add_option("--seed", o.seed, "seed of the range-sensor noise")->capture_default_str()->check(digits_only);
  app->add_option("--predictor", o.predictor, "forward model")
      ->capture_default_str()
      ->check(CLI::IsMember({"lms", "newton", "nlms", "rls"}));
  app->add_option("--gain", o.gain, "novelty gain rule")
      ->capture_default_str()
      ->check(CLI::IsMember({"gaussian", "confidence"}));
  // Above 0.02 s the robot falls; above the controller's max_dt (0.05 s) the
  // controller refuses every tick and the first trial never ends.
  app->add_option("--dt", o.world.dt, "physics and controller step, s")
      ->capture_default_str()
      ->check(CLI::Range(1e-4, 0.02));
  app->add_option("--quickstep-iterations", o.world.quickstep_iterations,
                 "iterations of ODE's quick-step solver per physics step")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app->add_option("--strides", o.strides, "walk: strides to measure")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000000));
  app->add_option("--aps", o.aps, "learn-many: evenly spaced start positions in [d + L, d + 2L)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  // More phases than ticks in a stride leave phases without samples.
  app->add_option("--phases", o.learner.phases, "n_p, stride phases of the learner's grid")
      ->capture_default_str()
      ->check(CLI::Range(2, 1000));
  app->add_option("--period", o.gait.period, "stride period T, s")->capture_default_str()->check(CLI::Range(0.1, 10.0));
  app->add_option("--hip-amplitude", o.gait.hip_amplitude, "CPG hip-swing amplitude, rad")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--knee-amplitude", o.gait.knee_amplitude, "CPG knee flexion in swing, rad")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 2.0));
  app->add_option("--reflex-hip", o.gait.reflex_hip, "reflex extra hip amplitude k_rs, rad")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.5));
  app->add_option("--reflex-distance", o.trial.reflex_k,
                  "k: the reflex arms when the paw is nearer the obstacle than k L (the dissertation's 1.3)")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 5.0));
  app->add_option("--gap-strides", o.trial.gap_strides,
                  "strides walked with no obstacle between trials (the memory of one trial fades in them)")
      ->capture_default_str()
      ->check(CLI::Range(0, 100));
  app->add_option("--reflex-knee", o.gait.reflex_knee, "reflex extra knee amplitude k_rk, rad")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 2.0));
  app->add_option("--stride-gain", o.learner.stride_gain, "k_bl, rad of hip amplitude per unit of bl")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--alpha-stm", o.learner.alpha_stm, "alpha_stm of Eq. 3.28, the size of one learning step")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1000.0));
  app->add_option("--stm-c", o.learner.stm_c,
                  "c of Eq. 3.28: a weight's step is proportional to |w| + c, so a larger c lets new cells catch up "
                  "with established ones")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 100.0));
  app->add_option("--min-weight-norm", o.learner.min_weight_norm,
                  "floor on each nonzero phase weight norm ||w_j||; 1 is the dissertation's unit norm, less lets a "
                  "signal of the other sign shrink the response (must not exceed --max-weight-norm)")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1000.0));
  app->add_option("--max-weight-norm", o.learner.max_weight_norm,
                  "cap on each phase's weight norm ||w_j||; 1 is the dissertation's unit norm, more lets repeated "
                  "signals grow the response")
      ->capture_default_str()
      ->check(CLI::Range(1.0, 1000.0));
  app->add_option("--tau-bl", o.learner.tau_bl,
                  "tau_bl of Eq. 3.30, s: how long bl keeps a phase's synapse s_j (0.2: a few phases)")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 100.0));
  app->add_option("--stm-time-scale", o.learner.stm_time_scale,
                  "T_s of Eq. 3.26, s: stretches the STM cells' rise and decay times")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 100.0));
  app->add_option("--stm-tau-rise", o.learner.stm_tau_rise,
                  "r of Eq. 3.26: tau_stm / T_s while x_act > x_stm, how fast a memory rises (the dissertation's 1)")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 3.0));
  app->add_option("--max-modulation", o.learner.max_stride_modulation,
                  "bound on the stride modulation k_bl bl, rad (10: none in practice)")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 10.0));
  app->add_option("--threshold", o.learner.threshold, "detection threshold (Eq. 3.21), normalised units")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  app->add_option("--kept-at-gait-change", o.learner.kept_at_gait_change,
                  "share of each cell's confidence beta kept when the gait changes: 0 restarts it, so the learning "
                  "rate is eta at once (the library's default); 1 is the dissertation (docs/departures.md)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  app->add_option("--factor-at-gait-change", o.learner.factor_at_gait_change,
                  "F of the one gain step (Eq. 3.22) the Gaussian gain takes in every cell when the gait changes: "
                  "-0.5, a surprise everywhere, is the library's default; 0 is none, the dissertation")
      ->capture_default_str()
      ->check(CLI::Range(-0.5, 0.5));
  app->add_flag("--no-learning{false}", o.learn, "baseline: record the touches' learning signals but do not learn (nor give lift-off signals)");
  app->add_option("--reflex-hip-hold", o.gait.reflex_hip_hold,
                  "s the reflex hip boost outlasts the CPG's touchdown (0: released at touchdown, the library's "
                  "default)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 5.0));
  app->add_option("--reflex-hysteresis", o.gait.reflex_hysteresis,
                  "h, stride lengths: after a near-side lift-off the reflex's arming bound (k + c) L comes "
                  "closer, -h <= c <= 0 (0: the dissertation's fixed k L; docs/departures.md)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 0.49));
  app->add_flag("--reflex-with-modulation{false}", o.gait.reflex_ignores_modulation,
                "the reflex swing's hip amplitude includes the stride modulation (the library's default)");
  app->add_option("--servo-speed", o.robot.servo_max_speed, "servo speed limit, rad/s")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 1000.0));
  app->add_option("--servo-gain", o.robot.servo_gain, "servo gain K, 1/s")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 10000.0));
  app->add_option("--friction", o.world.friction, "Coulomb friction of the paws")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  app->add_flag("--knee-in-front{false}", o.robot.fore_paw_flexes_forward,
                "fore knees flex the paw backward-up (knee in front) instead of forward-up");
  app->add_option("--obstacle-height", o.world.obstacle_height, "m")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1.0));
  app->add_option("--obstacle-depth", o.world.obstacle_depth, "m, along the path")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1.0));
  app->add_option("--obstacle-width", o.world.obstacle_width,
                  "m, across the path, centred on the right paws' track at the trial's start")
      ->capture_default_str()
      ->check(CLI::Range(1e-3, 1.0));
  app->add_option("--noise", o.range.lookup.noise_scale, "factor on Table 4.2's range noise (0 = none)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 100.0));
  app->add_option("--reflex-trigger", o.learner.reflex_trigger,
                  "what arms the step-over reflex: distance (the simulator's true distance, the dissertation's), "
                  "detection (the distance the robot's own detections give, tracked over its strides: "
                  "hurdle::ObstacleTracker; no distance is passed) or both")
      ->capture_default_str()
      ->check(CLI::IsMember({"distance", "detection", "both"}));
  app->add_option("--readout", o.learner.readout,
                  "what the map's output bl follows: phase (s_j of Eq. 3.29, the phase the stride is in) or stride "
                  "(every phase's memories summed, at every tick; docs/learning.md §16)")
      ->capture_default_str()
      ->check(CLI::IsMember({"phase", "stride"}));
  app->add_option("--signal-sign", o.learner.signal_sign,
                  "the sign a learning signal applies with: touch (its own, Eq. 3.28) or response (the present "
                  "response's, where there is one: every touch grows it; docs/learning.md §16)")
      ->capture_default_str()
      ->check(CLI::IsMember({"touch", "response"}));
  app->add_option("--weight-update", o.learner.weight_update,
                  "how a learning signal changes the map's weights: dissertation (Eq. 3.28, then each phase's norm) "
                  "or projection (the present memory's response moves by --response-step per unit of strength, "
                  "up to the stride modulation's bound; docs/learning.md §26)")
      ->capture_default_str()
      ->check(CLI::IsMember({"dissertation", "projection"}));
  app->add_option("--response-step", o.learner.response_step,
                  "projection: the response's change per unit of signal strength, units of bl")
      ->capture_default_str()
      ->check(CLI::Range(1e-6, 10.0));
  app->add_option("--projection-floor", o.learner.projection_floor,
                  "projection: a step is divided by ||x_stm||^2 + floor^2, so faint memories change less")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  app->add_option("--forget-after-reflex", o.learner.forget_after_reflex,
                  "true: the map clears its memories when a step-over ends (the reflex swing and its hip hold); "
                  "false: they decay only, the dissertation's")
      ->capture_default_str();
  app->add_option("--nominal-step-over", o.learner.nominal_step_over,
                  "true: no stride modulation from the reflex's lift-off until the step-over ends, so every leg "
                  "steps over with the nominal gait (false: k_bl bl on every tick, the dissertation's; "
                  "docs/learning.md §19)")
      ->capture_default_str();
  app->add_option("--lift-off-learning", o.learner.lift_off_learning,
                  "true: every step-over's lift-off distance is a learning signal, graded by its distance from "
                  "--lift-off-target, and grades the touches' signals too (false: touches only, strength 1, the "
                  "dissertation's; docs/learning.md §17)")
      ->capture_default_str();
  app->add_option("--lift-off-target", o.learner.lift_off_target,
                  "the lift-off distance a step-over should have, strides L")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 10.0));
  app->add_option("--lift-off-in-effective-strides", o.learner.lift_off_in_effective_strides,
                  "true: a lift-off distance is measured in strides of the modulated gait, L (A + mean k_bl bl) / A, "
                  "for the target and the tolerance (false: in strides L of the unmodulated gait; "
                  "docs/learning.md §21)")
      ->capture_default_str();
  app->add_option("--lift-off-tolerance", o.learner.lift_off_tolerance,
                  "a lift-off farther than this from the target is a signal, of strength distance / tolerance; "
                  "strides L")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 10.0));
  app->add_option("--max-signal-strength", o.learner.max_signal_strength, "the largest graded signal strength")
      ->capture_default_str()
      ->check(CLI::Range(0.01, 100.0));
  app->add_option("--perturb", o.perturb.scale,
                  "factor on the physical variations each seed draws: per run paw friction, servo gain, obstacle "
                  "height and depth (+-10 %), per trial start distance (+-3 mm) and heading (+-2 deg); 0: none")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 10.0));
  app->add_option("--out", o.out_dir, "directory for CSV logs (created)");
  app->add_option("--json", o.json_file, "file for the JSON summary");
  app->add_option("--poses", o.poses_file,
                  "file for the pose log of the 3D replay (gzip; docs/pose-log.md): every body, the obstacle, rays, "
                  "touches, reflexes, detections, learning signals and trials");
  app->add_option("--poses-rate", o.poses_rate, "frames per simulated second in the pose log, Hz (at most 1/dt)")
      ->capture_default_str()
      ->check(CLI::Range(0.1, 10000.0));
  app->add_option("--load", o.load_file,
                  "trial scenarios: start from this learned state (a hurdle state file written by --save with the "
                  "same options)")
      ->check(CLI::ExistingFile);
  app->add_option("--save", o.save_file, "trial scenarios: write the learned state to this file after the last trial");
  app->add_flag("--no-heading-reset{false}", o.trial.heading_reset, "do not reset the heading at each trial start");
  app->add_flag("-q,--quiet", c.quiet, "no progress on stderr");
  std::string own;  // the scenarios' own settings, from the registry
  for (const Scenario& s : scenarios()) {
    if (s.defaults.empty()) continue;
    own += (own.empty() ? " " : "; ") + s.name + "'s plan is";
    for (const auto& d : s.defaults) own += " " + d.flag + " " + d.value;
  }
  app->footer(
      "Scenarios: " + joined(scenario_names()) +
      ".\nlearn-fixed and learn-many judge 'learned' by a quiet window: no learning signal and every trial cleared "
      "in the last W trials, W = min(10, ceil(trials / 2)) (learn-many: min(50, ceil(trials / 2))), and no fall; "
      "learn-two and learn-shift judge their blocks of 10 trials.\nEvery scenario learns with the defaults shown;" +
      own + " unless given.\nExit status: 0 when the verdict is success, 1 when not, 2 for bad options or a failed run.");
  return app;
}

std::string finish(CLI::App& app, RunCommand& c) {
  Options& o = c.options;
  std::string chosen;
  for (const auto& d : scenario_defaults(o.scenario)) {
    if (app.count(d.flag) > 0) continue;
    app.get_option(d.flag)->add_result(d.value)->run_callback();
    chosen += " " + d.flag + " " + d.value;
  }
  // With the knee in front, the fore legs' stance posture mirrors the hind legs'.
  if (!o.robot.fore_paw_flexes_forward) o.gait.fore_hip_offset = -o.gait.fore_hip_offset;
  // Metres, or stride lengths with a trailing L; the whole text must be the number.
  const std::string& distance = c.distance;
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
    throw std::invalid_argument("--distance '" + distance +
                                "' is not a positive number of metres (e.g. 0.4) or of stride lengths (e.g. 4.6L)");
  }
  o.distance = value;
  o.distance_in_strides = in_strides;
  o.progress = !c.quiet;
  return chosen;
}

RunCommand parse_run(const std::vector<std::string>& args) {
  RunCommand c;
  auto app = make_run_app(c);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app->parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw std::invalid_argument(e.what());
  }
  finish(*app, c);
  return c;
}

nlohmann::json settings(const CLI::App& app) {
  nlohmann::json s = nlohmann::json::object();
  const auto& outputs = output_flags();
  for (const CLI::Option* opt : app.get_options()) {
    const std::string name = opt->get_name(false, true);
    if (name.empty()) continue;
    const std::string flag = opt->get_lnames().empty() ? name : "--" + opt->get_lnames().front();
    if (std::find(outputs.begin(), outputs.end(), flag) != outputs.end()) continue;
    const std::string key = opt->get_lnames().empty() ? name : opt->get_lnames().front();
    if (key == "help") continue;
    if (opt->get_expected_min() == 0) {
      s[key] = opt->count() > 0;
    } else if (opt->count() > 0) {
      const auto& results = opt->results();
      s[key] = results.size() == 1 ? typed(results.front()) : nlohmann::json(results);
    } else if (!opt->get_default_str().empty()) {
      // Re-read from the option's variable: a robot file may have changed it
      // after the default string was captured.
      s[key] = typed(const_cast<CLI::Option*>(opt)->capture_default_str()->get_default_str());
    } else {
      s[key] = nullptr;
    }
  }
  return s;
}

bool is_run_option(const std::string& flag, bool& takes_value) {
  RunCommand c;
  auto app = make_run_app(c);
  try {
    const CLI::Option* opt = app->get_option(flag);
    takes_value = opt->get_expected_min() > 0;
    return flag.rfind("--", 0) == 0 || flag == "-q";
  } catch (const CLI::OptionNotFound&) {
    return false;
  }
}

int run_main(int argc, char** argv) {
  RunCommand c;
  auto app = make_run_app(c);
  try {
    app->parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help exits 0; a bad option exits 2, as a bad configuration does below.
    return app->exit(e) == 0 ? 0 : 2;
  }
  Options& o = c.options;
  try {
    const std::string chosen = finish(*app, c);
    if (!chosen.empty() && o.progress) std::cerr << o.scenario << " uses its own settings:" << chosen << '\n';
    // Output paths are checked before anything is simulated, not after a long run.
    if (!o.out_dir.empty()) prepare_output_dir("--out", o.out_dir);
    if (!o.json_file.empty()) check_output_file("--json", o.json_file);
    if (!o.save_file.empty()) check_output_file("--save", o.save_file);
    if (!o.poses_file.empty()) check_output_file("--poses", o.poses_file);
    if (o.poses_rate * o.world.dt > 1.0 + 1e-9) {
      throw std::invalid_argument("--poses-rate " + std::to_string(o.poses_rate) + " Hz is above one frame per tick (1/dt = " +
                                  std::to_string(1.0 / o.world.dt) + " Hz)");
    }
  } catch (const std::exception& e) {
    std::cerr << "hurdle_quadruped: " << e.what() << '\n';
    return 2;
  }
  try {
    const Outcome r = run_scenario(o, std::cout, std::cerr);
    std::cout << r.verdict << std::endl;
    if (!o.poses_file.empty()) print_replay_hint(o.poses_file, std::cout);
    if (!o.json_file.empty()) {
      nlohmann::json j = r.json.empty() ? nlohmann::json::object() : nlohmann::json::parse(r.json);
      // Timing is the only part that differs between two runs of the same
      // settings; it lives apart so results compare as wholes.
      nlohmann::json timing = j.value("timing", nlohmann::json::object());
      for (const char* key : {"real_time_factor", "learner_share", "physics_us_per_step", "controller_us_per_step"}) {
        if (j.contains(key)) {
          timing[key] = j[key];
          j.erase(key);
        }
      }
      j["timing"] = timing;
      j["success"] = r.success;
      j["verdict"] = r.verdict;
      j["settings"] = settings(*app);
      std::vector<std::string> args;
      for (int k = 1; k < argc; ++k) {
        const std::string a = argv[k];
        const auto& outputs = output_flags();
        if (a == "-q" || a == "--quiet") continue;
        if (std::find(outputs.begin(), outputs.end(), a) != outputs.end()) {
          ++k;  // and its value
          continue;
        }
        if (std::any_of(outputs.begin(), outputs.end(), [&a](const std::string& f) { return a.rfind(f + "=", 0) == 0; }))
          continue;
        args.push_back(a);
      }
      j["arguments"] = args;
      j["build"] = {{"version", HURDLE_BUILD_VERSION}, {"git_commit", HURDLE_BUILD_GIT_COMMIT},
                    {"git_dirty", HURDLE_BUILD_GIT_DIRTY != 0}};
      write_file_atomically("--json", o.json_file, j.dump(2) + "\n");
    }
    return r.success ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "hurdle_quadruped: " << e.what() << '\n';
    return 2;
  }
}

}  // namespace quadruped::cli
