// SPDX-License-Identifier: MIT
/// @file
/// The scenario registry (name, run, defaults) and run_scenario: the seed's perturbation, then the scenario.
#include "quadruped/scenario.hpp"

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "scenarios/scenarios.hpp"

namespace quadruped {

const std::vector<Scenario>& scenarios() {
  // learn-many's plan is 250 trials long (7 positions drawn at random: ~35
  // each); every other setting is the general configuration.
  static const std::vector<Scenario> all{
      {"walk", run_walk, {}},
      {"learn-fixed", run_learn_fixed, {}},
      {"reflex-sweep", run_reflex_sweep, {}},
      {"detect", run_detect, {}},
      {"gait-switch", run_gait_switch, {}},
      {"noise", run_noise, {}},
      {"learn-two", run_learn_two, {}},
      {"learn-shift", run_learn_shift, {}},
      {"learn-many", run_learn_many, {{"--trials", "250"}}},
  };
  return all;
}

namespace {

const Scenario* lookup(const std::string& name) {
  for (const Scenario& s : scenarios()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

const Scenario& find(const std::string& name) {
  const Scenario* s = lookup(name);
  if (s == nullptr) throw std::invalid_argument("unknown scenario '" + name + "'");
  return *s;
}

}  // namespace

std::vector<std::string> scenario_names() {
  std::vector<std::string> v;
  for (const Scenario& s : scenarios()) v.push_back(s.name);
  return v;
}

std::vector<ScenarioDefault> scenario_defaults(const std::string& scenario) {
  const Scenario* s = lookup(scenario);
  return s != nullptr ? s->defaults : std::vector<ScenarioDefault>{};
}

Options perturbed(const Options& o, WorldDraw& drawn) {
  Options p = o;
  drawn = draw_world(o.perturb, o.seed);
  p.world.friction *= drawn.friction;
  p.robot.servo_gain *= drawn.servo_gain;
  p.world.obstacle_height *= drawn.obstacle_height;
  p.world.obstacle_depth *= drawn.obstacle_depth;
  p.trial.start_jitter_m = o.perturb.scale * o.perturb.start_m;
  p.trial.heading_jitter_rad = o.perturb.scale * o.perturb.heading_rad;
  p.trial.jitter_seed = o.seed;
  return p;
}

Outcome run_scenario(const Options& o, std::ostream& out, std::ostream& err) {
  WorldDraw drawn;
  const Options p = perturbed(o, drawn);
  Outcome r = find(p.scenario).run(p, out, err);
  if (!r.json.empty()) {
    nlohmann::json j = nlohmann::json::parse(r.json);
    j["perturbation"] = {{"scale", o.perturb.scale},
                         {"friction", p.world.friction},
                         {"servo_gain", p.robot.servo_gain},
                         {"obstacle_height", p.world.obstacle_height},
                         {"obstacle_depth", p.world.obstacle_depth},
                         {"start_jitter_m", p.trial.start_jitter_m},
                         {"heading_jitter_deg", p.trial.heading_jitter_rad * 180 / M_PI}};
    r.json = j.dump(2);
  }
  return r;
}

}  // namespace quadruped
