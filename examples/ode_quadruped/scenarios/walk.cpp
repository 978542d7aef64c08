// SPDX-License-Identifier: MIT
/// @file
/// walk: the set-up's check; stride length, drift, torso height and the paw's swing.
#include <algorithm>
#include <cmath>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

#include "quadruped/pose_log.hpp"
#include "scenarios/scenarios.hpp"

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

}  // namespace

/// Walks o.strides strides after the warm-up, then three normal swings of
/// the fore-right paw and one reflex swing; judges whether it walks straight.
Outcome run_walk(const Options& o, std::ostream& out, std::ostream& err) {
  World world(o.world, o.robot, o.range, o.seed);
  CpgBrain brain(o.gait, o.trial.reflex_k);
  Corridor<CpgBrain> corridor(world, brain, o.trial);
  PostureWatch watch(world);
  corridor.set_observer(&watch);
  PoseRecording<CpgBrain> poses(o.poses_file, o.poses_rate, corridor, brain, &watch, PoseRunInfo{"walk", o.seed});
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
  // Swing clearance of the fore-right paw: three normal swings, then one
  // reflex swing, each measured from lift-off to touchdown.
  struct Swing {
    double lift = 0, reach = 0;
  };
  auto measure_swing = [&]() {
    while (brain.in_swing(kRightFore)) corridor.tick();
    while (!brain.in_swing(kRightFore)) corridor.tick();
    double paw[3];
    world.robot().paw_position(kRightFore, paw);
    const double x_start = paw[0];
    Swing sw;
    while (brain.in_swing(kRightFore)) {
      corridor.tick();
      world.robot().paw_position(kRightFore, paw);
      sw.lift = std::max(sw.lift, paw[2] - world.robot().paw_radius());
    }
    sw.reach = paw[0] - x_start;
    return sw;
  };
  Swing normal;
  for (int k = 0; k < 3; ++k) {
    const Swing sw = measure_swing();
    normal.lift = std::max(normal.lift, sw.lift);
    normal.reach += sw.reach / 3;
  }
  brain.force_reflex();
  const Swing reflex = measure_swing();
  poses.finish();
  out << "walk: " << o.strides << " strides, T = " << o.gait.period << " s, dt = " << o.world.dt << " s\n"
      << "  stride length L      " << fmt("%.4f", L) << " m (warm-up " << fmt("%.4f", L0) << ")\n"
      << "  forward distance     " << fmt("%.3f", forward) << " m\n"
      << "  lateral drift        " << fmt("%.4f", lateral) << " m\n"
      << "  heading drift        " << fmt("%.2f", heading * 180 / M_PI) << " deg\n"
      << "  torso height         " << fmt("%.4f", watch.min_z) << " .. " << fmt("%.4f", watch.max_z) << " m\n"
      << "  range sensor height  " << fmt("%.4f", watch.sensor_z_sum / static_cast<double>(std::max<long>(1, watch.ticks))) << " m (mean)\n"
      << "  max |pitch|, |roll|  " << fmt("%.2f", watch.max_pitch * 180 / M_PI) << ", "
      << fmt("%.2f", watch.max_roll * 180 / M_PI) << " deg\n"
      << "  fore-right swing     lift " << fmt("%.4f", normal.lift) << " m, reach " << fmt("%.4f", normal.reach)
      << " m (normal); lift " << fmt("%.4f", reflex.lift) << " m, reach " << fmt("%.4f", reflex.reach)
      << " m (reflex)\n"
      << "  real-time factor     " << fmt("%.1f", corridor.timing().real_time_factor()) << "\n";
  (void)err;
  Outcome r;
  r.stride_length = L;
  r.timing = corridor.timing();
  r.success = !watch.fallen && std::abs(heading) < 10 * M_PI / 180;
  r.verdict = std::string("VERDICT: ") + (watch.fallen ? "fell" : r.success ? "walks straight" : "walks but turns") +
              " (heading drift " + fmt("%.1f", heading * 180 / M_PI) + " deg, lateral " + fmt("%.3f", lateral) +
              " m over " + std::to_string(o.strides) + " strides)";
  r.json = nlohmann::json{{"scenario", "walk"},
                          {"seed", o.seed},
                          {"strides", o.strides},
                          {"stride_length", L},
                          {"warm_up_stride_length", L0},
                          {"forward_m", forward},
                          {"lateral_m", lateral},
                          {"heading_drift_deg", heading * 180 / M_PI},
                          {"torso_height_m", {watch.min_z, watch.max_z}},
                          {"max_pitch_deg", watch.max_pitch * 180 / M_PI},
                          {"max_roll_deg", watch.max_roll * 180 / M_PI},
                          {"swing", {{"normal_lift_m", normal.lift}, {"normal_reach_m", normal.reach},
                                     {"reflex_lift_m", reflex.lift}, {"reflex_reach_m", reflex.reach}}},
                          {"fell", watch.fallen},
                          {"simulated_s", r.timing.sim_s},
                          {"real_time_factor", r.timing.real_time_factor()},
                          {"verdict", r.verdict}}
               .dump(2);
  return r;
}

}  // namespace quadruped
