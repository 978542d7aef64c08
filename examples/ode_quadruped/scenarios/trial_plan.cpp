// SPDX-License-Identifier: MIT
/// @file
/// The trial loop every trial plan runs (scenarios/trial_plan.hpp): controller, logs, table, JSON, verdict.
#include "scenarios/trial_plan.hpp"

#include <hurdle/io/state_file.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "quadruped/pose_log.hpp"
#include "scenarios/scenarios.hpp"

namespace quadruped {

namespace {

/// CSV logs of a learning run (--out DIR).
template <class Brain>
struct LearnLog : CorridorObserver {
  LearnLog(const std::string& dir, const Brain& b, const World& w, int sensors) : brain(b), world(w), ns(sensors) {
    if (dir.empty()) return;
    std::filesystem::create_directories(dir);
    detections.open(dir + "/detections.csv");
    bl.open(dir + "/bl.csv");
    strides.open(dir + "/strides.csv");
    trials.open(dir + "/trials.csv");
    poses.open(dir + "/poses.csv");
    if (!detections || !bl || !strides || !trials) throw std::runtime_error("cannot write logs in " + dir);
    detections << "time,trial,phase";
    for (int i = 0; i < ns; ++i) detections << ",y" << i;
    for (int i = 0; i < ns; ++i) detections << ",d" << i;
    for (int i = 0; i < ns; ++i) detections << ",o" << i;
    // Confidence beta, rate mu and gain g of the phase's cells (plot/plot_scenario.py).
    for (int i = 0; i < ns; ++i) detections << ",b" << i;
    for (int i = 0; i < ns; ++i) detections << ",mu" << i;
    for (int i = 0; i < ns; ++i) detections << ",g" << i;
    detections << '\n';
    bl << "time,trial,phase,bl,stride_modulation,obstacle_distance,reflex\n";
    poses << "time,trial,torso_x,torso_y,torso_z,yaw,pitch,roll,obstacle_near_x,obstacle_active";
    for (int leg = 0; leg < kLegs; ++leg) {
      poses << ",paw" << leg << "_x,paw" << leg << "_z,hip" << leg << ",knee" << leg << ",touch" << leg;
    }
    // Side-view skeleton for plot/replay.py: torso ends, hip and knee joints, ray hits.
    poses << ",torso_front_x,torso_front_z,torso_back_x,torso_back_z";
    for (int leg = 0; leg < kLegs; ++leg) {
      poses << ",hipj" << leg << "_x,hipj" << leg << "_z,kneej" << leg << "_x,kneej" << leg << "_z";
    }
    poses << ",sensor_x,sensor_z";
    for (int i = 0; i < ns; ++i) poses << ",ray" << i << "_x,ray" << i << "_z";
    poses << '\n';
    map.open(dir + "/map.csv");
    weights.open(dir + "/weights.csv");
    map << "time,trial,phase,bl";
    for (int c = 0; c < ns * brain.controller().shape().phases; ++c) map << ",a" << c;
    for (int c = 0; c < ns * brain.controller().shape().phases; ++c) map << ",s" << c;
    map << '\n';
    map.precision(4);
    weights << "time,trial,signal,applied";
    for (int c = 0; c < ns * brain.controller().shape().phases; ++c) weights << ",w" << c;
    weights << '\n';
    std::ofstream meta(dir + "/world.csv");
    meta << "key,value\nsensors," << ns << "\nphases," << brain.controller().shape().phases
         << "\nobstacle_height," << w.params().obstacle_height << "\nobstacle_depth," << w.params().obstacle_depth
         << "\ntorso_height," << w.robot().torso_height() << "\npaw_radius," << w.robot().paw_radius()
         << "\ndt," << w.params().dt << "\nthreshold," << brain.controller().params().detection.threshold << '\n';
    strides << "time,trial,length,reflex\n";
    trials << "trial,distance,learning_signals,signal,sensor,applied,collisions,reflexes,reflex_start_distance,"
              "cleared,duration,mean_stride,bl_min,bl_max,heading_reset_deg,own_signals\n";
    enabled = true;
  }
  void on_tick(double t, const SensorFrame& s) override {
    if (!enabled) return;
    const auto& c = brain.controller();
    const auto& r = brain.last_tick();
    if (r.phase_completed) {
      const hurdle::Index j = r.completed_phase;
      const auto& det = c.detection();
      detections << t << ',' << trial << ',' << j;
      for (int i = 0; i < ns; ++i) detections << ',' << c.raw().ranges()(i);
      for (int i = 0; i < ns; ++i) detections << ',' << det.errors()(c.shape().cell(i, j));
      for (int i = 0; i < ns; ++i) detections << ',' << det.detections()(c.shape().cell(i, j));
      for (int i = 0; i < ns; ++i) detections << ',' << det.confidence()(c.shape().cell(i, j));
      for (int i = 0; i < ns; ++i) detections << ',' << det.rates()(c.shape().cell(i, j));
      for (int i = 0; i < ns; ++i) detections << ',' << det.gains()(c.shape().cell(i, j));
      detections << '\n';
    }
    if (++tick_count % 10 == 0) {
      bl << t << ',' << trial << ',' << c.current_phase() << ',' << c.map().output() << ','
         << c.stride_modulation() << ',' << (std::isfinite(s.obstacle_distance) ? s.obstacle_distance : -1.0) << ','
         << (brain.reflex_active() ? 1 : 0) << '\n';
      const Robot& rb = world.robot();
      const dReal* p = dBodyGetPosition(rb.torso());
      double yaw, pitch, roll;
      rb.attitude(yaw, pitch, roll);
      poses << t << ',' << trial << ',' << p[0] << ',' << p[1] << ',' << p[2] << ',' << yaw << ',' << pitch << ','
            << roll << ',' << world.obstacle_near_x() << ',' << (world.obstacle_active() ? 1 : 0);
      for (int leg = 0; leg < kLegs; ++leg) {
        double paw[3];
        rb.paw_position(leg, paw);
        const PawTouch& tc = world.touch()[leg];
        // Touch code: bit 0 base/ground, 1 base/obstacle, 2 fore/obstacle, 3 back/obstacle.
        const int code = (tc.base_ground ? 1 : 0) | (tc.base_obstacle ? 2 : 0) | (tc.fore_obstacle ? 4 : 0) |
                         (tc.back_obstacle ? 8 : 0);
        poses << ',' << paw[0] << ',' << paw[2] << ',' << rb.hip_angle(leg) << ',' << rb.knee_flexion(leg) << ','
              << code;
      }
      dVector3 v;
      for (double sx : {0.5, -0.5}) {
        dBodyGetRelPointPos(rb.torso(), sx * rb.torso_length(), 0, 0, v);
        poses << ',' << v[0] << ',' << v[2];
      }
      for (int leg = 0; leg < kLegs; ++leg) {
        dBodyGetRelPointPos(rb.torso(), rb.hip_point(leg)[0], 0, rb.hip_point(leg)[2], v);
        poses << ',' << v[0] << ',' << v[2];
        const auto& kp = rb.knee_point(leg);
        dBodyGetRelPointPos(rb.shank(leg), kp[0], kp[1], kp[2], v);
        poses << ',' << v[0] << ',' << v[2];
      }
      const RangeScanner& rs = world.range();
      poses << ',' << rs.origin()[0] << ',' << rs.origin()[2];
      for (int i = 0; i < ns; ++i) {
        const double a = (rs.params().first_angle_deg + rs.params().step_deg * i) * M_PI / 180.0;
        dBodyVectorToWorld(rb.torso(), std::sin(a), 0.0, -std::cos(a), v);
        poses << ',' << rs.origin()[0] + rs.distance()[i] * v[0] << ',' << rs.origin()[2] + rs.distance()[i] * v[2];
      }
      poses << '\n';
    }
    if (tick_count % 50 == 0) {
      const auto& m = brain.controller().map();
      map << t << ',' << trial << ',' << brain.controller().current_phase() << ',' << m.output();
      for (hurdle::Index k = 0; k < m.activation().size(); ++k) map << ',' << m.activation()(k);
      for (hurdle::Index k = 0; k < m.memory().size(); ++k) map << ',' << m.memory()(k);
      map << '\n';
    }
  }
  void on_stride(const StrideRecord& r) override {
    if (enabled) strides << r.time << ',' << r.trial << ',' << r.length << ',' << (r.reflex ? 1 : 0) << '\n';
  }
  void on_trial(const TrialResult& r) override {
    if (enabled) {
      trials << r.index << ',' << r.distance << ',' << r.learning_signals << ',' << r.signal << ',' << r.sensor << ','
             << (r.signal_applied ? 1 : 0) << ',' << r.collisions << ',' << r.reflexes << ','
             << r.reflex_start_distance << ',' << (r.cleared ? 1 : 0) << ',' << r.duration << ',' << r.mean_stride
             << ',' << r.bl_min << ',' << r.bl_max << ',' << r.heading_before_reset * 180 / M_PI << ','
             << r.own_signals << '\n';
      const auto& w = brain.controller().map().weights();
      weights << world.time() << ',' << r.index << ',' << r.signal << ',' << (r.signal_applied ? 1 : 0);
      for (hurdle::Index k = 0; k < w.size(); ++k) weights << ',' << w(k);
      weights << '\n';
    }
    trial = r.index + 1;
  }
  const Brain& brain;
  const World& world;
  int ns;
  bool enabled = false;
  int trial = 0;
  long tick_count = 0;
  std::ofstream detections, bl, strides, trials, poses, map, weights;
};

/// "paw+shank" etc. from a TrialResult::parts mask.
std::string parts_string(unsigned parts) {
  std::string s;
  const std::pair<Part, const char*> names[] = {
      {Part::Torso, "torso"}, {Part::Thigh, "thigh"}, {Part::Shank, "shank"}, {Part::Paw, "paw"}};
  for (const auto& [p, n] : names) {
    if (parts & (1u << static_cast<unsigned>(p))) s += (s.empty() ? "" : "+") + std::string(n);
  }
  return s.empty() ? "-" : s;
}

nlohmann::json trial_json(const TrialResult& r) {
  return {{"index", r.index},
          {"distance", r.distance},
          {"learning_signals", r.learning_signals},
          {"signal", r.signal},
          {"sensor", r.sensor},
          {"signal_applied", r.signal_applied},
          {"own_signals", r.own_signals},
          {"collisions", r.collisions},
          {"parts_touched", parts_string(r.parts)},
          {"reflexes", r.reflexes},
          {"reflexes_far", r.reflexes_far},
          {"reflex_start_distance", std::isnan(r.reflex_start_distance) ? nlohmann::json(nullptr)
                                                                         : nlohmann::json(r.reflex_start_distance)},
          {"reflex_start_estimate", std::isfinite(r.reflex_start_estimate) ? nlohmann::json(r.reflex_start_estimate)
                                                                            : nlohmann::json(nullptr)},
          {"cleared", r.cleared},
          {"fallen", r.fallen},
          {"duration", r.duration},
          {"mean_stride", r.mean_stride},
          {"bl_min", r.bl_min},
          {"bl_max", r.bl_max},
          {"heading_reset_deg", r.heading_before_reset * 180 / M_PI},
          {"start_offset_m", r.start_offset},
          {"heading_offset_deg", r.heading_offset * 180 / M_PI}};
}

void print_trial_header(std::ostream& out) {
  out << "trial  distance_m  signal  sensor  collisions  touched     reflex_d_m  cleared  stride_m   bl_min   bl_max  own\n";
}
void print_trial(std::ostream& out, const TrialResult& r) {
  char buf[200];
  std::snprintf(buf, sizeof buf, "%5d  %10.4f  %6d  %6s  %10d  %-10s  %10.4f  %7s  %8.4f  %7.3f  %7.3f  %3d\n", r.index + 1,
                r.distance, r.signal, r.sensor.empty() ? "-" : r.sensor.c_str(), r.collisions,
                parts_string(r.parts).c_str(), r.reflex_start_distance, r.cleared ? "yes" : "no", r.mean_stride, r.bl_min, r.bl_max,
                r.own_signals);
  out << buf;
}

/// Runs a plan's trials with hurdle's controller (learning persists across
/// trials) and judges it: learned = no learning signal and every trial
/// cleared in the last min(quiet_last, ceil(trials / 2)) trials, no fall.
template <class Ctrl>
Outcome run_trials(const Options& o, const Plan& plan, std::ostream& out, std::ostream& err) {
  World world(o.world, o.robot, o.range, o.seed);
  const int ns = world.range().count();
  LearnerSettings learner = o.learner;
  // Without learning the controller gives itself no signal either.
  learner.lift_off_learning = learner.lift_off_learning && o.learn && plan.learn;
  ControllerBrain<Ctrl> brain(controller_params<Ctrl>(o.gait, learner, world.range().params(), o.trial.reflex_k));
  if (!o.load_file.empty()) {
    const hurdle::StateResult loaded = hurdle::load_state_file(brain.controller(), o.load_file);
    if (!loaded.ok()) throw std::runtime_error(loaded.message);
  }
  TrialParams tp = o.trial;
  tp.send_signals = o.learn && plan.learn;
  Corridor<ControllerBrain<Ctrl>> corridor(world, brain, tp);
  LearnLog<ControllerBrain<Ctrl>> log(o.out_dir, brain, world, ns);
  corridor.set_observer(&log);
  PoseRecording<ControllerBrain<Ctrl>> poses(o.poses_file, o.poses_rate, corridor, brain, &log,
                                             PoseRunInfo{plan.name, o.seed, o.learner.threshold, o.learner.phases});
  const double L = corridor.warm_up();
  const std::size_t warm_up_strides = corridor.strides().size();
  const double distance = plan.distance(0, L);
  if (o.progress) {
    err << plan.name << ": seed " << o.seed << ", predictor " << o.predictor << ", gain " << o.gain << ", L = " << L
        << " m, first distance " << distance << " m (" << distance / L << " L), " << o.trials << " trials\n";
  }
  print_trial_header(out);
  Outcome res;
  res.stride_length = L;
  int last_signal = 0;
  for (int k = 0; k < o.trials; ++k) {
    const TrialResult r = corridor.run_trial(plan.distance(k, L));
    res.trials.push_back(r);
    if (r.learning_signals > 0) last_signal = k + 1;
    print_trial(out, r);
    if (o.progress) {
      err << "  trial " << (k + 1) << "/" << o.trials << ": " << (r.signal == 0 ? "no signal" : r.sensor + " touch")
          << (r.cleared ? "" : ", not cleared") << (r.fallen ? ", FELL" : "") << "\n";
    }
    if (r.fallen) break;
  }
  poses.finish();
  if (!o.save_file.empty()) {
    const hurdle::StateResult saved = hurdle::save_state_file(brain.controller(), o.save_file);
    if (!saved.ok()) throw std::runtime_error(saved.message);
  }
  const bool fell = corridor.fallen();
  res.timing = corridor.timing();
  res.trials_to_learn = last_signal;
  int quiet_signals = 0, quiet_uncleared = 0;
  // The quiet window is at most half the run, so a short run can still show
  // signals that stopped (--help states the rule).
  const int quiet = std::min(o.quiet_last, (o.trials + 1) / 2);
  const int done = static_cast<int>(res.trials.size());
  for (int k = std::max(0, done - quiet); k < done; ++k) {
    quiet_signals += res.trials[k].learning_signals;
    quiet_uncleared += res.trials[k].cleared ? 0 : 1;
  }
  int total_signals = 0;
  for (const auto& r : res.trials) total_signals += r.learning_signals;
  res.success = !fell && done == o.trials && quiet_signals == 0 && quiet_uncleared == 0;
  std::ostringstream v;
  if (fell) {
    v << "VERDICT: fell in trial " << done << " (not learned)";
  } else if (!plan.learn) {
    int clean = 0;
    for (const auto& r : res.trials) clean += (r.learning_signals == 0 && r.cleared) ? 1 : 0;
    res.success = clean > 0 && clean < o.trials;
    v << "VERDICT: without learning the reflex clears the obstacle cleanly from " << clean << " of " << o.trials
      << " start distances (" << (res.success ? "something to learn" : clean == 0 ? "never" : "always: nothing to learn")
      << ")";
  } else {
    v << "VERDICT: " << (res.success ? "learned" : "not learned") << " (";
    if (res.success) {
      v << "no learning signal in the last " << quiet << " of " << o.trials << " trials; " << total_signals
        << " signals, the last in trial " << last_signal;
    } else {
      v << quiet_signals << " learning signals and " << quiet_uncleared << " uncleared trials in the last " << quiet
        << " of " << o.trials << "; " << total_signals << " signals in all";
    }
    v << "; L = " << fmt("%.4f", L) << " m)";
  }
  res.verdict = v.str();

  const Timing& t = res.timing;
  const double steps = t.sim_s / o.world.dt;
  nlohmann::json j = {{"scenario", plan.name},
                      {"seed", o.seed},
                      {"predictor", o.predictor},
                      {"gain", o.gain},
                      {"learning", o.learn && plan.learn},
                      {"dt", o.world.dt},
                      {"stride_length", L},
                      {"distance", distance},
                      {"distance_strides", distance / L},
                      {"trials_to_learn", last_signal},
                      {"learning_signals_total", total_signals},
                      {"learning_signals_last", quiet_signals},
                      {"quiet_window", quiet},
                      {"learned", res.success},
                      {"fell", fell},
                      {"real_time_factor", t.real_time_factor()},
                      {"learner_share", t.brain_share()},
                      {"physics_us_per_step", 1e6 * t.physics_s / steps},
                      {"controller_us_per_step", 1e6 * t.brain_s / steps},
                      {"simulated_s", t.sim_s},
                      {"rejected_ticks", brain.bad_status()},
                      {"obstacle", {{"height", o.world.obstacle_height}, {"depth", o.world.obstacle_depth},
                                    {"width", o.world.obstacle_width}}},
                      {"verdict", res.verdict}};
  // False arming: reflex swings in the strides walked between trials with
  // the obstacle parked and those of a trial that lifted off with the
  // obstacle 2 L or more ahead. The warm-up, in which the forward models
  // start from zero, is counted apart.
  int clear_strides = 0, clear_reflexes = 0, far_reflexes = 0, warm_up_reflexes = 0;
  const auto& strides = corridor.strides();
  for (std::size_t k = 0; k < strides.size(); ++k) {
    if (k < warm_up_strides) {
      warm_up_reflexes += strides[k].reflex ? 1 : 0;
    } else if (strides[k].trial < 0) {
      ++clear_strides;
      clear_reflexes += strides[k].reflex ? 1 : 0;
    }
  }
  for (const auto& r : res.trials) far_reflexes += r.reflexes_far;
  j["false_arming"] = {{"strides_without_obstacle", clear_strides},
                       {"reflexes_without_obstacle", clear_reflexes},
                       {"reflexes_beyond_2L", far_reflexes},
                       {"warm_up_strides", static_cast<int>(warm_up_strides)},
                       {"warm_up_reflexes", warm_up_reflexes}};
  j["trials"] = nlohmann::json::array();
  for (const auto& r : res.trials) j["trials"].push_back(trial_json(r));
  res.json = j.dump(2);
  if (o.progress) {
    err << "real-time factor " << t.real_time_factor() << ", controller share of a step " << 100 * t.brain_share()
        << " %\n";
  }
  return res;
}

template <class Predictor>
Outcome dispatch_gain(const Options& o, const Plan& plan, std::ostream& out, std::ostream& err) {
  using hurdle::ConfidenceRate;
  using hurdle::StmMap;
  if (o.gain == "gaussian")
    return run_trials<hurdle::Controller<Predictor, ConfidenceRate, hurdle::GaussianGain, StmMap, hurdle::HopfCpg>>(
        o, plan, out, err);
  if (o.gain == "confidence")
    return run_trials<hurdle::Controller<Predictor, ConfidenceRate, hurdle::ConfidenceGain, StmMap, hurdle::HopfCpg>>(
        o, plan, out, err);
  throw std::invalid_argument("unknown --gain '" + o.gain + "' (gaussian, confidence)");
}

}  // namespace

Outcome run_plan(const Options& o, const Plan& plan, std::ostream& out, std::ostream& err) {
  if (o.predictor == "lms") return dispatch_gain<hurdle::Lms>(o, plan, out, err);
  if (o.predictor == "newton") return dispatch_gain<hurdle::Newton>(o, plan, out, err);
  if (o.predictor == "nlms") return dispatch_gain<hurdle::Nlms>(o, plan, out, err);
  if (o.predictor == "rls") return dispatch_gain<hurdle::Rls>(o, plan, out, err);
  throw std::invalid_argument("unknown --predictor '" + o.predictor + "' (lms, newton, nlms, rls)");
}

double start_distance(const Options& o, double L) { return o.distance_in_strides ? o.distance * L : o.distance; }

std::vector<int> block_signals(const Outcome& r, int block) {
  std::vector<int> v;
  for (std::size_t k = 0; k < r.trials.size(); ++k) {
    if (k % block == 0) v.push_back(0);
    v.back() += r.trials[k].learning_signals;
  }
  return v;
}

std::string comma_list(const std::vector<int>& v) {
  std::string s;
  for (int x : v) s += (s.empty() ? "" : ", ") + std::to_string(x);
  return s;
}

void rejudge(Outcome& r, bool success, std::string verdict, const nlohmann::json& extra) {
  if (!r.trials.empty() && r.trials.back().fallen) {
    success = false;
    const std::string prefix = "VERDICT: ";
    const std::string judged = verdict.rfind(prefix, 0) == 0 ? verdict.substr(prefix.size()) : verdict;
    verdict = prefix + "fell in trial " + std::to_string(r.trials.size()) + " (" + judged + ")";
  }
  nlohmann::json j = nlohmann::json::parse(r.json);
  for (auto it = extra.begin(); it != extra.end(); ++it) j[it.key()] = it.value();
  r.success = success;
  r.verdict = verdict;
  j["learned"] = success;
  j["verdict"] = verdict;
  r.json = j.dump(2);
}

}  // namespace quadruped
