// SPDX-License-Identifier: MIT
/// @file
/// The detection runs' machinery (scenarios/stream_run.hpp): stages, the walk that feeds them, its statistics.
#include "scenarios/stream_run.hpp"

#include <hurdle/detection.hpp>
#include <hurdle/novelty/confidence_gain.hpp>
#include <hurdle/novelty/gaussian_gain.hpp>
#include <hurdle/predict/lms.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/nlms.hpp>
#include <hurdle/predict/rate.hpp>
#include <hurdle/predict/rls.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <ostream>
#include <stdexcept>
#include <type_traits>

#include "quadruped/pose_log.hpp"

namespace quadruped {

namespace {

using hurdle::Index;

template <class P, class R, class G>
struct TypedStage : SideStage {
  using Stage = hurdle::DetectionStage<P, R, G>;
  TypedStage(const hurdle::GridShape& shape, const typename Stage::Params& p) : stage(shape, p) {}
  void update(Index j, hurdle::ConstVectorView u, hurdle::ConstVectorView y) override {
    (void)stage.update(j, u, y);
  }
  const hurdle::Vector& predictions() const override { return stage.predictions(); }
  const hurdle::Vector& errors() const override { return stage.errors(); }
  const hurdle::Vector& rates() const override { return stage.rates(); }
  const hurdle::Vector& detections() const override { return stage.detections(); }
  const hurdle::Vector& confidence() const override { return stage.confidence(); }
  const hurdle::Vector& gains() const override { return stage.gains(); }
  void gait_changed() override { stage.gait_changed(); }
  Stage stage;
};

/// Detection settings shared by every stage: the example's (brain.hpp).
template <class Stage>
typename Stage::Params stage_params(const LearnerSettings& ls) {
  typename Stage::Params p;
  p.threshold = ls.threshold;
  p.warmup_iterations = ls.warmup_iterations;
  p.polarity = ls.nearer_only ? hurdle::Polarity::nearer : hurdle::Polarity::both;
  return p;
}

template <class P, class R, class G>
std::unique_ptr<SideStage> make_stage(const hurdle::GridShape& shape, const LearnerSettings& ls, const std::string& name,
                                      const std::string& schedule, const typename P::Params& pp,
                                      const typename R::Params& rp = {}) {
  using S = TypedStage<P, R, G>;
  auto p = stage_params<typename S::Stage>(ls);
  p.predictor = pp;
  p.rate = rp;
  set_gait_change(p, ls);
  auto s = std::make_unique<S>(shape, p);
  s->name = name;
  s->predictor = name.substr(0, name.find('-'));
  s->schedule = schedule;
  s->gain = std::is_same_v<G, hurdle::GaussianGain> ? "gaussian" : "confidence";
  return s;
}

hurdle::Lms::Params lms(double divisor) {
  hurdle::Lms::Params p;
  p.rate_divisor = divisor;
  return p;
}
hurdle::ConstantRate::Params scale(double s) {
  hurdle::ConstantRate::Params p;
  p.scale = s;
  return p;
}

/// The controller's brain with the step-over reflex kept off (the detection
/// runs never step over anything: the obstacle is removed before contact).
template <class Ctrl>
class NoReflexBrain {
 public:
  explicit NoReflexBrain(const typename Ctrl::Params& p) : b_(without_trigger(p)) {}
  void tick(const SensorFrame& s, double dt, std::array<double, 8>& q) {
    SensorFrame f = s;
    f.obstacle_distance = std::numeric_limits<double>::infinity();
    b_.tick(f, dt, q);
  }
  double stride_phase() const { return b_.stride_phase(); }
  bool in_swing(int leg) const { return b_.in_swing(leg); }
  bool learning_signal(int) { return false; }
  double bl() const { return b_.bl(); }
  bool reflex_active() const { return false; }
  void set_stride_reference(double L) { b_.set_stride_reference(L); }
  void set_paw_offset(double b) { b_.set_paw_offset(b); }
  void set_stride_profile(const std::array<double, 16>& f) { b_.set_stride_profile(f); }
  double obstacle_estimate() const { return std::numeric_limits<double>::quiet_NaN(); }
  ControllerBrain<Ctrl>& inner() { return b_; }
  const ControllerBrain<Ctrl>& inner() const { return b_; }

 private:
  static typename Ctrl::Params without_trigger(typename Ctrl::Params p) {
    p.reflex_trigger = hurdle::ReflexTrigger::distance;  // and no distance: the reflex never arms
    return p;
  }
  ControllerBrain<Ctrl> b_;
};

hurdle::Gait gait_named(const std::string& g) {
  if (g == "walk") return hurdle::Gait::walk();
  if (g == "slow-walk") return hurdle::Gait::slow_walk();
  if (g == "trot") return hurdle::Gait::trot();
  throw std::invalid_argument("unknown gait " + g);
}

/// Feeds every side stage, tracks strides and ray hits, writes the CSVs.
template <class Brain>
struct StreamObserver : CorridorObserver {
  StreamObserver(const Brain& b, const World& w, std::vector<std::unique_ptr<SideStage>>& s, const std::string& dir)
      : brain(b), world(w), stages(s), ns(w.range().count()), hits(static_cast<std::size_t>(ns), 0) {
    records.resize(stages.size());
    if (dir.empty()) return;
    std::filesystem::create_directories(dir);
    for (const auto& st : stages) {
      auto f = std::make_unique<std::ofstream>(dir + "/cells_" + st->name + ".csv");
      *f << "time,stride,phase,gait,obstacle";
      for (const char* col : {"y", "h", "d", "o", "b", "mu", "g", "hit"}) {
        for (int i = 0; i < ns; ++i) *f << ',' << col << i;
      }
      *f << '\n';
      files.push_back(std::move(f));
    }
    strides_csv.open(dir + "/strides.csv");
    strides_csv << "time,stride,length,gait,obstacle\n";
    std::ofstream meta(dir + "/world.csv");
    meta << "key,value\nsensors," << ns << "\nphases," << brain.inner().controller().shape().phases
         << "\nthreshold," << brain.inner().controller().params().detection.threshold << '\n';
    ticks_csv.open(dir + "/ticks.csv");
    ticks_csv << "time,stride,stride_phase,phase";
    for (int i = 0; i < ns; ++i) ticks_csv << ",r" << i;
    ticks_csv << ",hip_rf\n";
  }
  void on_tick(double t, const SensorFrame& frame) override {
    // Every tick of a few strides: the raw readings and the fore-right hip
    // swing that the stride division averages (Figs. 5.1-5.4).
    if (ticks_csv && stride >= kTickLogFirst && stride < kTickLogFirst + kTickLogStrides) {
      ticks_csv << t << ',' << stride << ',' << brain.stride_phase() << ','
                << brain.inner().controller().current_phase();
      for (int i = 0; i < ns; ++i) ticks_csv << ',' << frame.ranges[i];
      ticks_csv << ',' << world.robot().hip_angle(kRightFore) << '\n';
    }
    const RangeScanner& rs = world.range();
    if (world.obstacle_active()) {
      // A ray met the obstacle if it stopped short of the floor.
      dVector3 v;
      for (int i = 0; i < ns; ++i) {
        const double a = (rs.params().first_angle_deg + rs.params().step_deg * i) * M_PI / 180.0;
        dBodyVectorToWorld(world.robot().torso(), std::sin(a), 0.0, -std::cos(a), v);
        const double floor = v[2] < -1e-6 ? rs.origin()[2] / -v[2] : rs.params().max_range;
        if (rs.distance()[i] < std::min(floor, rs.params().max_range) - 1e-3) hits[i] = 1;
      }
    }
    const auto& c = brain.inner().controller();
    const auto& r = brain.inner().last_tick();
    if (!r.phase_completed) return;
    const Index j = r.completed_phase;
    for (std::size_t k = 0; k < stages.size(); ++k) {
      SideStage& s = *stages[k];
      s.update(j, c.raw().inputs(), c.raw().ranges());
      PhaseRecord rec;
      rec.stride = stride;
      rec.phase = static_cast<int>(j);
      for (int i = 0; i < ns; ++i) {
        const Index cell = c.shape().cell(i, j);
        rec.d.push_back(s.errors()(cell));
        rec.o.push_back(s.detections()(cell));
      }
      rec.hit = hits;
      records[k].push_back(rec);
      if (files.empty()) continue;
      std::ofstream& f = *files[k];
      f << t << ',' << stride << ',' << j << ',' << gait << ',' << (world.obstacle_active() ? 1 : 0);
      for (int i = 0; i < ns; ++i) f << ',' << c.raw().ranges()(i);
      const hurdle::Vector* cols[] = {&s.predictions(), &s.errors(), &s.detections(), &s.confidence(), &s.rates(),
                                      &s.gains()};
      for (const hurdle::Vector* col : cols) {
        for (int i = 0; i < ns; ++i) f << ',' << (*col)(c.shape().cell(i, j));
      }
      for (int i = 0; i < ns; ++i) f << ',' << static_cast<int>(hits[i]);
      f << '\n';
    }
    std::fill(hits.begin(), hits.end(), 0);
  }
  void on_stride(const StrideRecord& r) override {
    if (strides_csv) strides_csv << r.time << ',' << stride << ',' << r.length << ',' << gait << ','
                                 << (world.obstacle_active() ? 1 : 0) << '\n';
    lengths.push_back(r.length);
    ++stride;
    new_stride = true;
  }
  const Brain& brain;
  const World& world;
  std::vector<std::unique_ptr<SideStage>>& stages;
  int ns;
  std::vector<char> hits;
  std::vector<std::vector<PhaseRecord>> records;
  std::vector<std::unique_ptr<std::ofstream>> files;
  std::ofstream strides_csv, ticks_csv;
  static constexpr int kTickLogFirst = 30, kTickLogStrides = 4;
  std::vector<double> lengths;
  std::string gait = "walk";
  int stride = 0;
  bool new_stride = false;
};

}  // namespace

std::vector<std::unique_ptr<SideStage>> predictor_stages(const hurdle::GridShape& shape, const LearnerSettings& ls) {
  using hurdle::ConfidenceRate;
  using hurdle::ConstantRate;
  using hurdle::GaussianGain;
  const double kappa = hurdle::Lms::Params{}.rate_divisor;
  std::vector<std::unique_ptr<SideStage>> v;
  v.push_back(make_stage<hurdle::Lms, ConstantRate, GaussianGain>(shape, ls, "lms-static", "static", lms(kappa)));
  v.push_back(
      make_stage<hurdle::Lms, ConstantRate, GaussianGain>(shape, ls, "lms-static-slow", "static/10", lms(10 * kappa)));
  v.push_back(make_stage<hurdle::Lms, ConfidenceRate, GaussianGain>(shape, ls, "lms-adaptive", "confidence", lms(kappa)));
  v.push_back(make_stage<hurdle::Newton, ConstantRate, GaussianGain>(shape, ls, "newton-static-1", "static 1", {}, scale(1)));
  v.push_back(
      make_stage<hurdle::Newton, ConstantRate, GaussianGain>(shape, ls, "newton-static-0.5", "static 0.5", {}, scale(0.5)));
  v.push_back(make_stage<hurdle::Newton, ConstantRate, GaussianGain>(shape, ls, "newton-static-0.125", "static 0.125", {},
                                                                     scale(0.125)));
  v.push_back(make_stage<hurdle::Newton, ConfidenceRate, GaussianGain>(shape, ls, "newton-adaptive", "confidence", {}));
  v.push_back(make_stage<hurdle::Nlms, ConfidenceRate, GaussianGain>(shape, ls, "nlms-adaptive", "confidence", {}));
  v.push_back(make_stage<hurdle::Rls, ConfidenceRate, GaussianGain>(shape, ls, "rls-adaptive", "confidence", {}));
  return v;
}

std::vector<std::unique_ptr<SideStage>> gain_stages(const hurdle::GridShape& shape, const LearnerSettings& ls) {
  using hurdle::ConfidenceRate;
  const double kappa = hurdle::Lms::Params{}.rate_divisor;
  std::vector<std::unique_ptr<SideStage>> v;
  v.push_back(make_stage<hurdle::Lms, ConfidenceRate, hurdle::GaussianGain>(shape, ls, "lms-gaussian", "confidence",
                                                                             lms(kappa)));
  v.push_back(make_stage<hurdle::Lms, ConfidenceRate, hurdle::ConfidenceGain>(shape, ls, "lms-confidence", "confidence",
                                                                               lms(kappa)));
  return v;
}

StreamRun run_stream(const Options& o, const StreamPlan& plan, std::vector<std::unique_ptr<SideStage>>& stages,
                     std::ostream& err) {
  using Ctrl = hurdle::Controller<hurdle::Lms, hurdle::ConfidenceRate, hurdle::GaussianGain, hurdle::StmMap, hurdle::HopfCpg>;
  World world(o.world, o.robot, o.range, o.seed);
  NoReflexBrain<Ctrl> brain(controller_params<Ctrl>(o.gait, o.learner, world.range().params(), o.trial.reflex_k));
  TrialParams tp = o.trial;
  tp.send_signals = false;
  Corridor<NoReflexBrain<Ctrl>> corridor(world, brain, tp);
  StreamObserver<NoReflexBrain<Ctrl>> obs(brain, world, stages, o.out_dir);
  corridor.set_observer(&obs);
  PoseRecording<NoReflexBrain<Ctrl>> poses(o.poses_file, o.poses_rate, corridor, brain, &obs,
                                           PoseRunInfo{plan.name, o.seed, o.learner.threshold, o.learner.phases});
  StreamRun run;
  if (o.progress) err << plan.name << ": seed " << o.seed << ", " << stages.size() << " detection stages, "
                      << plan.strides << " strides\n";
  auto on_new_stride = [&](int k) {
    if (plan.gait) {
      if (const char* g = plan.gait(k); g != nullptr && obs.gait != g) {
        if (brain.inner().controller().set_gait(gait_named(g)) != hurdle::Status::ok) throw std::runtime_error("set_gait");
        // The side stages are the controller's detection stage's peers.
        for (auto& s : stages) s->gait_changed();
        obs.gait = g;
        run.switches.emplace_back(k, g);
        if (o.progress) err << "  stride " << k << ": gait -> " << g << "\n";
      }
    }
    if (plan.approach && plan.approach(k) && !world.obstacle_active()) {
      // As in a trial: heading back to 0, so the obstacle lies across the right legs' track.
      double yaw, pitch, roll;
      world.robot().attitude(yaw, pitch, roll);
      world.robot().rotate_about_vertical(-yaw);
      double paw[3];
      world.robot().paw_position(kRightFore, paw);
      world.place_obstacle(world.robot().paw_front_x(kRightFore) + plan.place_distance, paw[1]);
      ++run.approaches;
      if (o.progress) err << "  stride " << k << ": obstacle " << plan.place_distance << " m ahead\n";
    }
  };
  on_new_stride(0);
  const double t_end = 3.0 * plan.strides + 30.0;
  while (obs.stride < plan.strides && !corridor.fallen() && world.time() < t_end) {
    corridor.tick();
    if (world.obstacle_active() && world.robot_hit_obstacle()) {
      ++run.contacts;
      world.park_obstacle();
    }
    if (world.obstacle_active() && corridor.frame().obstacle_distance < plan.remove_distance) world.park_obstacle();
    if (world.obstacle_active() && world.obstacle_far_x() < world.robot().paw_back_x(kRightFore)) world.park_obstacle();
    if (obs.new_stride) {
      obs.new_stride = false;
      if (obs.stride == tp.warmup_strides) {
        double s = 0;
        int n = 0;
        for (std::size_t k = obs.lengths.size() > 6 ? obs.lengths.size() - 6 : 0; k < obs.lengths.size(); ++k)
          s += obs.lengths[k], ++n;
        run.L = n > 0 ? s / n : 0.0;
      }
      on_new_stride(obs.stride);
      if (o.progress && obs.stride % 10 == 0) err << "  stride " << obs.stride << "/" << plan.strides << "\n";
    }
  }
  poses.finish();
  run.fell = corridor.fallen();
  run.timing = corridor.timing();
  run.records = obs.records;
  for (const auto& s : stages) run.names.push_back(s->name);
  return run;
}

std::vector<double> stride_errors(const std::vector<PhaseRecord>& recs, int strides) {
  std::vector<double> sum(static_cast<std::size_t>(strides + 1), 0.0), n(sum.size(), 0.0);
  for (const auto& r : recs) {
    if (r.stride < 0 || r.stride > strides) continue;
    for (std::size_t i = 0; i < r.d.size(); ++i) {
      if (r.hit[i]) continue;
      sum[r.stride] += std::abs(r.d[i]);
      n[r.stride] += 1;
    }
  }
  for (std::size_t k = 0; k < sum.size(); ++k) sum[k] = n[k] > 0 ? sum[k] / n[k] : std::nan("");
  return sum;
}

ObstacleStats obstacle_stats(const std::vector<PhaseRecord>& recs, int from_stride, int to_stride) {
  std::map<std::pair<int, int>, const PhaseRecord*> at;
  for (const auto& r : recs) at[{r.stride, r.phase}] = &r;
  ObstacleStats s;
  double spike_sum = 0, next_sum = 0, spike_all = 0;
  for (const auto& r : recs) {
    if (r.stride < from_stride || r.stride >= to_stride) continue;
    const auto next = at.find({r.stride + 1, r.phase});
    const auto prev = at.find({r.stride - 1, r.phase});
    for (std::size_t i = 0; i < r.d.size(); ++i) {
      if (!r.hit[i]) {
        if (r.o[i] != 0.0) ++s.false_detections;
        continue;
      }
      ++s.cells;
      spike_all += r.d[i];
      if (r.o[i] < 0.0) ++s.detected;
      // Absorption (Fig. 5.5's second peak): a strong spike, and the same
      // cell on the bare floor one stride before and one after; the share of
      // the spike that the next stride's error shows with the opposite sign,
      // both measured from the error before (the model's residual there).
      if (r.d[i] < -0.05 && next != at.end() && !next->second->hit[i] && prev != at.end() &&
          !prev->second->hit[i]) {
        const double base = prev->second->d[i];
        spike_sum += base - r.d[i];
        next_sum += next->second->d[i] - base;
        ++s.absorbed_cells;
      }
    }
  }
  s.spike_error = s.cells > 0 ? spike_all / s.cells : 0.0;
  s.absorbed = spike_sum > 0 ? next_sum / spike_sum : 0.0;
  return s;
}

double mean_over(const std::vector<double>& e, int from, int to) {
  double s = 0;
  int n = 0;
  for (int k = std::max(from, 0); k < std::min<int>(to, static_cast<int>(e.size())); ++k) {
    if (std::isfinite(e[k])) s += e[k], ++n;
  }
  return n > 0 ? s / n : std::nan("");
}

nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json run_json(const Options& o, const std::string& name, const StreamRun& run) {
  return {{"scenario", name},
          {"seed", o.seed},
          {"dt", o.world.dt},
          {"stride_length", run.L},
          {"fell", run.fell},
          {"obstacle_contacts", run.contacts},
          {"real_time_factor", run.timing.real_time_factor()},
          {"learner_share", run.timing.brain_share()},
          {"simulated_s", run.timing.sim_s}};
}

}  // namespace quadruped
