// SPDX-License-Identifier: MIT
// The whole hurdle loop in a page, on a synthetic robot (no physics): a body
// that advances one stride per CPG period, ten range rays on the ground
// ahead, an obstacle every few strides, and learning signals when the
// right fore paw lifts off for the step-over too near (-1) or too far (+1).
#include <hurdle/hurdle.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

int main(int argc, char** argv) {
  int trials = 20;
  double distance = 0.33;  // m, obstacle ahead of the paw when it appears
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--help") || !std::strcmp(argv[a], "-h")) {
      std::printf("usage: %s [--trials N] [--distance M]\n"
                  "Runs the hurdle controller on a synthetic robot that meets an obstacle N times\n"
                  "(default 20) at M metres (default 0.33) and learns to lift off for the step-over\n"
                  "at a gap of 3.5-6 cm. Prints one line per trial.\n", argv[0]);
      return 0;
    }
    if (a + 1 < argc && !std::strcmp(argv[a], "--trials")) trials = std::atoi(argv[++a]);
    else if (a + 1 < argc && !std::strcmp(argv[a], "--distance")) distance = std::atof(argv[++a]);
    else { std::fprintf(stderr, "unknown argument %s (try --help)\n", argv[a]); return 2; }
  }
  if (trials < 1 || !(distance > 0.1 && distance < 1.0)) {
    std::fprintf(stderr, "--trials must be >= 1 and --distance in (0.1, 1) m\n");
    return 2;
  }

  hurdle::Controller<> controller{hurdle::Controller<>::Params{}};  // Bioloid: 10 rays x 16 phases, 8 features
  hurdle::Vector features(8), ranges(10), joints = hurdle::Vector::Zero(8);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.01);
  double body = 0.0, obstacle = -1.0;  // m; obstacle < 0: none
  const double dt = 0.002;

  // One control tick of the synthetic robot: sense, tick, move.
  auto step = [&](double obstacle_distance) {
    const auto& cpg = controller.cpg();
    const double stride = 0.07 * cpg.hip_amplitude()(hurdle::kLeftHind) / 0.3;
    for (int i = 0; i < 10; ++i) {
      const double ahead = 0.068 + 0.033 * i, slant = std::hypot(ahead, 0.164);
      const bool on_obstacle = obstacle >= 0 && body + ahead >= obstacle && body + ahead <= obstacle + 0.02;
      ranges(i) = 1000.0 * slant * (on_obstacle ? (0.164 - 0.03) / 0.164 : 1.0) * (1.0 + noise(rng));
    }
    for (int leg = 0; leg < 4; ++leg) {
      features(leg) = joints(leg);                       // hip set-points
      features(4 + leg) = cpg.in_swing(leg) ? 0.0 : 1.0;  // base touches
    }
    hurdle::TickInput in;
    in.dt = dt;
    in.obstacle_distance = obstacle_distance;
    if (controller.tick(features, ranges, in, joints).status != hurdle::TickStatus::ok) std::abort();
    body += stride / cpg.period() * dt;
  };

  for (double t = 0; t < 40.0; t += dt) step(NAN);  // learn what flat ground looks like
  for (int trial = 0; trial < trials; ++trial) {
    while (controller.cpg().in_swing(hurdle::kRightFore)) step(NAN);  // wait for a touchdown
    obstacle = body + distance;
    double lift_off = 0.0;
    bool was_active = false;
    for (double t = 0; t < 30.0; t += dt) {
      step(obstacle - body);
      const bool active = controller.reflex().active();
      if (active && !was_active) lift_off = body;
      if (!active && was_active) break;
      was_active = active;
    }
    const double gap = obstacle - lift_off;
    const int signal = gap < 0.035 ? -1 : (gap > 0.060 ? +1 : 0);
    if (signal != 0) (void)controller.learning_signal(signal);
    std::printf("trial %2d  lift-off gap %5.1f cm  %s  bl %+.3f\n", trial + 1, 100 * gap,
                signal == 0 ? "cleared     " : (signal > 0 ? "delta = +1  " : "delta = -1  "),
                controller.map().output());
    obstacle = -1.0;
    for (double t = 0; t < 4.0; t += dt) step(NAN);
  }
  return 0;
}
