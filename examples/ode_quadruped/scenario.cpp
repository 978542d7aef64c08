// SPDX-License-Identifier: MIT
/// @file
/// The scenarios: walk (straight-line check) and learn-fixed (issue 4).
#include "quadruped/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <ostream>
#include <sstream>
#include <stdexcept>

namespace quadruped {

namespace {

/// Watches the torso for a fall and the extremes of its attitude.
struct PostureWatch : CorridorObserver {
  explicit PostureWatch(const World& w) : world(w) {}
  void on_tick(double, const SensorFrame& s) override {
    const double z = dBodyGetPosition(world.robot().torso())[2];
    min_z = std::min(min_z, z);
    max_z = std::max(max_z, z);
    max_pitch = std::max(max_pitch, std::abs(s.pitch));
    max_roll = std::max(max_roll, std::abs(s.roll));
    if (z < 0.6 * world.robot().leg_length() || std::abs(s.roll) > 0.7 || std::abs(s.pitch) > 0.7) fallen = true;
    const auto& o = world.range().origin();
    sensor_z_sum += o[2];
    ++ticks;
  }
  const World& world;
  double min_z = 1e9, max_z = -1e9, max_pitch = 0, max_roll = 0, sensor_z_sum = 0;
  long ticks = 0;
  bool fallen = false;
};

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

Outcome run_walk(const Options& o, std::ostream& out, std::ostream& err) {
  World world(o.world, o.robot, o.range, o.seed);
  CpgBrain brain(o.gait, o.trial.reflex_k);
  Corridor<CpgBrain> corridor(world, brain, o.trial);
  PostureWatch watch(world);
  corridor.set_observer(&watch);
  const double L0 = corridor.warm_up();
  const dReal* p = dBodyGetPosition(world.robot().torso());
  const double x0 = p[0], y0 = p[1];
  double yaw0, pitch, roll;
  world.robot().attitude(yaw0, pitch, roll);
  watch.sensor_z_sum = 0;
  watch.ticks = 0;
  const double L = corridor.walk_strides(o.strides);
  p = dBodyGetPosition(world.robot().torso());
  double yaw1;
  world.robot().attitude(yaw1, pitch, roll);
  const double dx = p[0] - x0, dy = p[1] - y0;
  const double forward = dx * std::cos(yaw0) + dy * std::sin(yaw0);
  const double lateral = -dx * std::sin(yaw0) + dy * std::cos(yaw0);
  const double heading = yaw1 - yaw0;
  out << "walk: " << o.strides << " strides, T = " << o.gait.period << " s, dt = " << o.world.dt << " s\n"
      << "  stride length L      " << fmt("%.4f", L) << " m (warm-up " << fmt("%.4f", L0) << ")\n"
      << "  forward distance     " << fmt("%.3f", forward) << " m\n"
      << "  lateral drift        " << fmt("%.4f", lateral) << " m\n"
      << "  heading drift        " << fmt("%.2f", heading * 180 / M_PI) << " deg\n"
      << "  torso height         " << fmt("%.4f", watch.min_z) << " .. " << fmt("%.4f", watch.max_z) << " m\n"
      << "  range sensor height  " << fmt("%.4f", watch.sensor_z_sum / static_cast<double>(std::max<long>(1, watch.ticks))) << " m (mean)\n"
      << "  max |pitch|, |roll|  " << fmt("%.2f", watch.max_pitch * 180 / M_PI) << ", "
      << fmt("%.2f", watch.max_roll * 180 / M_PI) << " deg\n"
      << "  real-time factor     " << fmt("%.1f", corridor.timing().real_time_factor()) << "\n";
  (void)err;
  Outcome r;
  r.stride_length = L;
  r.timing = corridor.timing();
  r.success = !watch.fallen && std::abs(heading) < 10 * M_PI / 180;
  r.verdict = std::string("VERDICT: ") + (watch.fallen ? "fell" : r.success ? "walks straight" : "walks but turns") +
              " (heading drift " + fmt("%.1f", heading * 180 / M_PI) + " deg, lateral " + fmt("%.3f", lateral) +
              " m over " + std::to_string(o.strides) + " strides)";
  return r;
}

}  // namespace

std::vector<std::string> scenario_names() { return {"walk", "learn-fixed"}; }

Outcome run_scenario(const Options& o, std::ostream& out, std::ostream& err) {
  if (o.scenario == "walk") return run_walk(o, out, err);
  throw std::invalid_argument("unknown scenario '" + o.scenario + "'");
}

}  // namespace quadruped
