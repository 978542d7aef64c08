// SPDX-License-Identifier: MIT
/// @file
/// One simulated 1 ms step of the ODE quadruped example (sensing, brain tick, physics),
/// walking without the learner (CPG and reflex only) and with the whole hurdle controller.
#include <benchmark/benchmark.h>

#include <hurdle/controller.hpp>
#include <hurdle/predict/newton.hpp>

#include <array>
#include <cstdint>

#include "quadruped/brain.hpp"
#include "quadruped/gait.hpp"
#include "quadruped/robot_file.hpp"
#include "quadruped/scenario.hpp"
#include "quadruped/trial.hpp"
#include "quadruped/world.hpp"

namespace hurdle_bench {
namespace {

using quadruped::Corridor;

/// Corridor::tick is one simulated step: sense, brain tick, set targets,
/// dWorldQuickStep with collisions. Without the learner the brain is the
/// example's CpgBrain (HopfCpg and the distance reflex); with it, the whole
/// hurdle::Controller. The brain's share comes from the corridor's own clocks
/// around the brain tick and the physics (brain_ns, physics_ns; wall time);
/// the difference of the two benchmarks is below the run-to-run noise of a
/// shared machine.
/// The Bioloid's files, as `hurdle_quadruped --robot bioloid` reads them.
const quadruped::Options& bioloid() {
  static const quadruped::Options o = [] {
    quadruped::Options r;
    quadruped::apply_robot(r, "bioloid");
    return r;
  }();
  return o;
}

template <class Brain>
void walk_step(benchmark::State& state, Brain& brain) {
  const quadruped::Options& o = bioloid();
  quadruped::World world(o.world, o.robot, o.range, 1);
  Corridor<Brain> corridor(world, brain, o.trial);
  corridor.warm_up();
  const quadruped::Timing before = corridor.timing();
  for (auto _ : state) corridor.tick();
  const quadruped::Timing& after = corridor.timing();
  const double brain_s = after.brain_s - before.brain_s;
  const double physics_s = after.physics_s - before.physics_s;
  state.counters["brain_share"] = brain_s / (brain_s + physics_s);
  state.counters["brain_ns"] = brain_s * 1e9 / static_cast<double>(state.iterations());
  state.counters["physics_ns"] = physics_s * 1e9 / static_cast<double>(state.iterations());
}

void ode_cpg_only(benchmark::State& state) {
  quadruped::CpgBrain brain(bioloid().gait, bioloid().trial.reflex_k);
  walk_step(state, brain);
}

template <class Ctrl>
void ode_with_controller(benchmark::State& state) {
  const quadruped::Options& o = bioloid();
  quadruped::ControllerBrain<Ctrl> brain(
      quadruped::controller_params<Ctrl>(o.gait, o.learner, o.range, o.trial.reflex_k));
  walk_step(state, brain);
}

BENCHMARK(ode_cpg_only)->Name("ode/bioloid/without_learner")->Unit(benchmark::kMicrosecond);
BENCHMARK(ode_with_controller<hurdle::Controller<>>)
    ->Name("ode/bioloid/with_controller")
    ->Unit(benchmark::kMicrosecond);
BENCHMARK(ode_with_controller<hurdle::Controller<hurdle::Newton>>)
    ->Name("ode/bioloid_newton/with_controller")
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace hurdle_bench
