// SPDX-License-Identifier: MIT
/// @file
/// Scenarios of hurdle_quadruped: a name, options, a run that ends in a verdict.
#pragma once

#include <cstdint>
#include <iosfwd>
#include <string>
#include <vector>

#include "quadruped/brain.hpp"
#include "quadruped/gait.hpp"
#include "quadruped/perturbation.hpp"
#include "quadruped/trial.hpp"
#include "quadruped/world.hpp"

namespace quadruped {

/// Everything a scenario can be asked to do; each scenario reads what it needs.
struct Options {
  std::string scenario = "learn-fixed";
  int trials = 30;
  /// Start distance, fore-right paw front to obstacle; in m, or in measured
  /// stride lengths L when distance_in_strides.
  double distance = 4.6;
  bool distance_in_strides = true;
  std::uint64_t seed = 1;
  std::string predictor = "lms";
  std::string gain = "gaussian";
  int strides = 20;       ///< walk scenario
  int quiet_last = 10;    ///< learn-fixed: "learned" = no signal in the last quiet_last trials
  int aps = 7;            ///< learn-many: number of evenly spaced start positions (activation patterns)
  std::string out_dir;    ///< CSV logs when not empty
  std::string json_file;  ///< summary when not empty
  std::string poses_file;  ///< pose log (docs/pose-log.md) when not empty (--poses)
  double poses_rate = 60.0;  ///< frames of the pose log per simulated second, Hz
  std::string load_file;  ///< trial scenarios: hurdle state file to start from (--load)
  std::string save_file;  ///< trial scenarios: where to write the learned state after the trials (--save)
  bool progress = true;   ///< progress on stderr
  WorldParams world{};
  RobotParams robot{};
  RangeParams range{};
  GaitSettings gait{};
  TrialParams trial{};
  LearnerSettings learner{};
  bool learn = true;      ///< false: the same trials with the learner's output ignored (baseline)
  PerturbationParams perturb{};  ///< the physical variations the seed draws
};

/// What a scenario hands back (also written to --json).
struct Outcome {
  bool success = false;
  std::string verdict;  ///< "VERDICT: ..." line
  double stride_length = 0.0;
  Timing timing{};
  std::vector<TrialResult> trials;
  int trials_to_learn = -1;  ///< index + 1 of the last trial with a learning signal (0: none at all)
  std::string json;          ///< the summary document
};

/// One setting a scenario chooses for itself unless the command line gives
/// it: the option's flag and its value as the command line would spell it
/// (hurdle_quadruped hands it to the option's own parser, range checks
/// included).
struct ScenarioDefault {
  std::string flag;   ///< e.g. "--gap-strides"
  std::string value;  ///< e.g. "8"
};

/// One scenario: its name on the command line, its run and the settings it
/// uses in place of the general defaults.
struct Scenario {
  std::string name;  ///< e.g. "learn-fixed"
  /// Runs the scenario on Options already perturbed(); writes its table to
  /// `out`, progress to `err`.
  Outcome (*run)(const Options& options, std::ostream& out, std::ostream& err);
  /// Only the length of a plan (learn-many: 250 trials); every scenario
  /// learns with the one general configuration. hurdle_quadruped applies
  /// those the command line does not give; run_scenario takes its Options as
  /// they are.
  std::vector<ScenarioDefault> defaults;
};

/// Every scenario, in the order --help lists them: the one registry that
/// run_scenario, the command line's choices and --help read (scenario.cpp).
const std::vector<Scenario>& scenarios();

/// The defaults of the scenario named `scenario` (none for an unknown name).
std::vector<ScenarioDefault> scenario_defaults(const std::string& scenario);

/// Names of the scenarios, in the registry's order.
std::vector<std::string> scenario_names();
/// `o` with the per-run variations its seed draws (o.perturb) applied, and
/// the per-trial ones set up in its TrialParams; `drawn` gets the factors.
Options perturbed(const Options& o, WorldDraw& drawn);

/// Runs options.scenario, perturbed(); writes the per-trial table to out, progress to err.
/// Throws std::invalid_argument for an unknown scenario or option value.
Outcome run_scenario(const Options& options, std::ostream& out, std::ostream& err);

}  // namespace quadruped
