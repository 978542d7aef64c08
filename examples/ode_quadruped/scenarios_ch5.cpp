// SPDX-License-Identifier: MIT
/// @file
/// Chapter 5 of the dissertation as scenarios: detection runs (detect,
/// gait-switch, noise) that feed one walk's phase samples to several
/// detection stages side by side, and learning runs (learn-two, learn-shift,
/// learn-many) that are trial plans over scenario.cpp's trial loop.
#include "quadruped/scenarios_ch5.hpp"
#include "quadruped/pose_log.hpp"

#include <hurdle/detection.hpp>
#include <hurdle/novelty/confidence_gain.hpp>
#include <hurdle/novelty/gaussian_gain.hpp>
#include <hurdle/predict/lms.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/nlms.hpp>
#include <hurdle/predict/rate.hpp>
#include <hurdle/predict/rls.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <ostream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "quadruped/brain.hpp"
#include "quadruped/trial.hpp"
#include "quadruped/world.hpp"

namespace quadruped {

namespace {

using hurdle::Index;

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

// ---------------------------------------------------------------------------
// Detection runs

/// One detection stage fed with the walk's phase samples, type-erased so
/// that stages with different policies sit in one list (not a hot path).
struct SideStage {
  virtual ~SideStage() = default;
  virtual void update(Index j, hurdle::ConstVectorView u, hurdle::ConstVectorView y) = 0;
  virtual const hurdle::Vector& predictions() const = 0;
  virtual const hurdle::Vector& errors() const = 0;
  virtual const hurdle::Vector& rates() const = 0;
  virtual const hurdle::Vector& detections() const = 0;
  virtual const hurdle::Vector& confidence() const = 0;
  virtual const hurdle::Vector& gains() const = 0;
  std::string name, predictor, schedule, gain;
};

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

/// The predictor/schedule comparison of Figs. 5.5-5.14 (and beyond: NLMS, RLS).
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

/// The gain comparison of Figs. 5.15-5.16: LMS with the confidence rate.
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

/// A phase sample as one stage saw it.
struct PhaseRecord {
  int stride = 0, phase = 0;
  std::vector<double> d, o;
  std::vector<char> hit;  ///< the ray met the obstacle during the phase
};

/// What happens at the start of stride k of a detection run (k counts from
/// the first stride of the warm-up).
struct StreamPlan {
  std::string name;
  int strides = 120;
  std::function<const char*(int k)> gait;  ///< "walk", "slow-walk", "trot" or nullptr to keep
  std::function<bool(int k)> approach;     ///< place an obstacle ahead at this stride
  double place_distance = 0.45;            ///< m ahead of the fore-right paw
  double remove_distance = 0.04;           ///< m: the obstacle is taken away here, before any contact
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

/// What a detection run hands to its judge.
struct StreamRun {
  double L = 0.0;
  Timing timing{};
  bool fell = false;
  int approaches = 0;
  int contacts = 0;  ///< approaches in which the robot touched the obstacle before it was removed
  std::vector<std::pair<int, std::string>> switches;  ///< stride, new gait
  std::vector<std::vector<PhaseRecord>> records;        ///< per stage
  std::vector<std::string> names;
};

/// Walks plan.strides strides with the default controller driving the CPG
/// (it learns nothing: no learning signal is ever sent, so bl stays 0) and
/// feeds each completed phase to every stage.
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
        if (brain.inner().controller().cpg().set_gait(gait_named(g)) != hurdle::Status::ok) throw std::runtime_error("set_gait");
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

/// Mean |d| over one stride's cells that did not see the obstacle, per stride.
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

/// Obstacle cells: the cells whose ray met the obstacle in that phase.
struct ObstacleStats {
  int cells = 0, detected = 0, false_detections = 0;
  double spike_error = 0.0;  ///< mean d at obstacle cells (negative: nearer)
  double absorbed = 0.0;     ///< sum of next-stride d over sum of -d at strong obstacle cells
  int absorbed_cells = 0;
};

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

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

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

constexpr int kFirstApproach = 35;
constexpr double kReadaptedLevel = 0.025;  ///< gait-switch: stride-mean |d| counted as readapted

/// detect (Figs. 5.5-5.14): obstacles approached and removed before contact.
Outcome run_detect(const Options& o, std::ostream& out, std::ostream& err) {
  Options opt = o;
  StreamPlan plan;
  plan.name = "detect";
  const int approaches = 8;
  plan.strides = kFirstApproach + 10 * approaches + 5;
  plan.approach = [](int k) { return k >= kFirstApproach && (k - kFirstApproach) % 10 == 0 && k < kFirstApproach + 80; };
  const hurdle::GridShape shape{o.range.count, o.learner.phases, o.learner.features};
  auto stages = predictor_stages(shape, o.learner);
  const StreamRun run = run_stream(opt, plan, stages, err);
  nlohmann::json j = run_json(o, plan.name, run);
  j["approaches"] = run.approaches;
  j["configs"] = nlohmann::json::array();
  char buf[240];
  out << "config                absorbed  spike_d  obstacle_cells  detected  false_det  err_before  err_after\n";
  bool ok = !run.fell;
  std::ostringstream absorbing, clean;
  for (std::size_t k = 0; k < run.records.size(); ++k) {
    const auto& recs = run.records[k];
    const ObstacleStats s = obstacle_stats(recs, kFirstApproach, plan.strides);
    const auto e = stride_errors(recs, plan.strides);
    const double before = mean_over(e, kFirstApproach - 5, kFirstApproach);
    const double after = mean_over(e, plan.strides - 5, plan.strides);
    std::snprintf(buf, sizeof buf, "%-20s  %8.3f  %7.3f  %14d  %8d  %9d  %10.4f  %9.4f\n", run.names[k].c_str(),
                  s.absorbed, s.spike_error, s.cells, s.detected, s.false_detections, before, after);
    out << buf;
    const bool absorbs = s.absorbed > 0.3;
    std::ostringstream& dst = absorbs ? absorbing : clean;
    if (!dst.str().empty()) dst << ", ";
    dst << run.names[k] << " " << fmt("%.2f", s.absorbed);
    if (stages[k]->schedule == "confidence" && absorbs) ok = false;
    j["configs"].push_back({{"name", run.names[k]},
                            {"predictor", stages[k]->predictor},
                            {"schedule", stages[k]->schedule},
                            {"absorbed", s.absorbed},
                            {"absorbed_cells", s.absorbed_cells},
                            {"spike_error", s.spike_error},
                            {"obstacle_cells", s.cells},
                            {"obstacle_cells_detected", s.detected},
                            {"false_detections", s.false_detections},
                            {"error_before", num(before)},
                            {"error_after", num(after)}});
  }
  Outcome r;
  r.success = ok;
  r.stride_length = run.L;
  r.timing = run.timing;
  r.verdict = std::string("VERDICT: ") + (ok ? "adaptive rates keep obstacles out of the model" : "not reproduced") +
              " (absorbed share of an obstacle error one stride later: absorbing [" + absorbing.str() + "], not [" +
              clean.str() + "]; " + std::to_string(run.approaches) + " approaches)";
  j["verdict"] = r.verdict;
  r.json = j.dump(2);
  return r;
}

/// gait-switch (Figs. 5.7, 5.10, 5.12, 5.14): no obstacles; walk, slow walk,
/// trot, walk, 30 strides each (the first 30 are the warm-up walk).
Outcome run_gait_switch(const Options& o, std::ostream& out, std::ostream& err) {
  StreamPlan plan;
  plan.name = "gait-switch";
  plan.strides = 120;
  plan.gait = [](int k) -> const char* {
    if (k == 30) return "slow-walk";
    if (k == 60) return "trot";
    if (k == 90) return "walk";
    return nullptr;
  };
  const hurdle::GridShape shape{o.range.count, o.learner.phases, o.learner.features};
  auto stages = predictor_stages(shape, o.learner);
  const StreamRun run = run_stream(o, plan, stages, err);
  std::vector<std::vector<double>> e;
  for (const auto& recs : run.records) e.push_back(stride_errors(recs, plan.strides));
  nlohmann::json j = run_json(o, plan.name, run);
  j["switches"] = nlohmann::json::array();
  std::vector<double> level;
  for (std::size_t s = 0; s < run.switches.size(); ++s) {
    const int from = run.switches[s].first;
    const int to = s + 1 < run.switches.size() ? run.switches[s + 1].first : plan.strides;
    // One yardstick for every stage and switch: 2.5 % of range, about twice
    // the walk's stride-mean error of LMS (0.012; Newton and RLS reach 0.004).
    (void)to;
    level.push_back(kReadaptedLevel);
    j["switches"].push_back({{"stride", from}, {"gait", run.switches[s].second}, {"readapted_level", level.back()}});
  }
  j["configs"] = nlohmann::json::array();
  out << "config                readapt strides per switch (slow-walk, trot, walk)   peak error   end error\n";
  bool ok = !run.fell && run.switches.size() == 3;
  std::ostringstream summary;
  for (std::size_t k = 0; k < e.size(); ++k) {
    nlohmann::json rs = nlohmann::json::array(), peaks = nlohmann::json::array(), ends = nlohmann::json::array();
    std::string line;
    int worst = 0;
    for (std::size_t s = 0; s < run.switches.size(); ++s) {
      const int from = run.switches[s].first;
      const int to = s + 1 < run.switches.size() ? run.switches[s + 1].first : plan.strides;
      // Strides after the switch until the mean of three consecutive strides
      // is first back under the level (sporadic later spikes, e.g. a stumble
      // in the trot, do not undo it; they show in stride_error.png).
      int readapt = -1;
      for (int t = from; t + 3 <= to; ++t) {
        if (mean_over(e[k], t, t + 3) <= level[s]) {
          readapt = t - from;
          break;
        }
      }
      double peak = 0;
      for (int t = from; t < to; ++t) peak = std::max(peak, std::isfinite(e[k][t]) ? e[k][t] : 0.0);
      rs.push_back(readapt >= 0 ? nlohmann::json(readapt) : nlohmann::json(nullptr));
      peaks.push_back(peak);
      ends.push_back(num(mean_over(e[k], to - 10, to)));
      line += readapt >= 0 ? std::to_string(readapt) : std::string(">") + std::to_string(to - from - 1);
      line += s + 1 < run.switches.size() ? ", " : "";
      worst = readapt < 0 ? 1000 : std::max(worst, readapt);
    }
    char buf[200];
    std::snprintf(buf, sizeof buf, "%-20s  %-52s  %9.4f  %9.4f\n", run.names[k].c_str(), line.c_str(),
                  peaks.empty() ? 0.0 : peaks[0].get<double>(), mean_over(e[k], plan.strides - 10, plan.strides));
    out << buf;
    if (stages[k]->schedule == "confidence" && stages[k]->predictor == "lms" && worst > 12) ok = false;
    summary << (summary.str().empty() ? "" : "; ") << run.names[k] << " " << line;
    j["configs"].push_back({{"name", run.names[k]},
                            {"predictor", stages[k]->predictor},
                            {"schedule", stages[k]->schedule},
                            {"readapt_strides", rs},
                            {"peak_error", peaks},
                            {"end_error", ends}});
  }
  Outcome r;
  r.success = ok;
  r.stride_length = run.L;
  r.timing = run.timing;
  r.verdict = std::string("VERDICT: ") +
              (ok ? "LMS with the confidence rate readapts within 12 strides" : "not reproduced (dissertation: 12)") +
              " (strides to readapt per switch: " + summary.str() + ")";
  j["verdict"] = r.verdict;
  r.json = j.dump(2);
  return r;
}

/// noise (Figs. 5.15-5.16): range noise 10 % on every table row, obstacles
/// approached (and removed before contact), walk -> trot at stride 100. The
/// dissertation changes at stride 70; here the confidence gain is not ready
/// then: during the warm-up beta ~ 0 gives F = -1/2 and drives every g to
/// its floor, from which it climbs back only by stride ~85.
Outcome run_noise(const Options& o, std::ostream& out, std::ostream& err) {
  Options opt = o;
  // "10 % for each entry instead of 1 %": every row's noise raised to at least 10 %.
  for (std::size_t k = 1; k < opt.range.lookup.noise.size(); ++k)
    opt.range.lookup.noise[k] = std::max(opt.range.lookup.noise[k], 0.1);
  StreamPlan plan;
  plan.name = "noise";
  const int change = 100;
  plan.strides = 160;
  plan.gait = [change](int k) -> const char* { return k == change ? "trot" : nullptr; };
  plan.approach = [](int k) { return k >= 32 && (k - 32) % 10 == 0 && k < 155; };
  const hurdle::GridShape shape{o.range.count, o.learner.phases, o.learner.features};
  // Both signs pass the novelty layer, as in Eq. 3.21: with the example's
  // nearer-only polarity the trot's errors, mostly farther than expected,
  // never reach the gain rules (measured: 2 false detections each).
  LearnerSettings ls = o.learner;
  ls.nearer_only = false;
  auto stages = gain_stages(shape, ls);
  const StreamRun run = run_stream(opt, plan, stages, err);
  nlohmann::json j = run_json(o, plan.name, run);
  j["gait_change_stride"] = change;
  j["polarity"] = "both";
  j["noise_rows"] = opt.range.lookup.noise;
  j["approaches"] = run.approaches;
  j["configs"] = nlohmann::json::array();
  out << "gain rule         false detections before / after the change (30 strides)   obstacle cells detected before / "
         "after\n";
  std::vector<int> false_after;
  for (std::size_t k = 0; k < run.records.size(); ++k) {
    const ObstacleStats before = obstacle_stats(run.records[k], change - 30, change);
    const ObstacleStats after = obstacle_stats(run.records[k], change, change + 30);
    const ObstacleStats rest = obstacle_stats(run.records[k], change + 30, plan.strides);
    char buf[200];
    std::snprintf(buf, sizeof buf, "%-16s  %6d / %-6d (then %d in strides %d-%d)   %d/%d / %d/%d\n",
                  stages[k]->gain.c_str(), before.false_detections, after.false_detections, rest.false_detections,
                  change + 30, plan.strides, before.detected, before.cells, after.detected, after.cells);
    out << buf;
    false_after.push_back(after.false_detections);
    j["configs"].push_back({{"name", run.names[k]},
                            {"gain", stages[k]->gain},
                            {"false_detections_before_change", before.false_detections},
                            {"false_detections_after_change", after.false_detections},
                            {"false_detections_later", rest.false_detections},
                            {"obstacle_cells_before", before.cells},
                            {"obstacle_cells_detected_before", before.detected},
                            {"obstacle_cells_after", after.cells},
                            {"obstacle_cells_detected_after", after.detected}});
  }
  Outcome r;
  r.success = !run.fell && false_after.size() == 2 && false_after[0] < false_after[1];
  r.stride_length = run.L;
  r.timing = run.timing;
  r.verdict = std::string("VERDICT: ") +
              (r.success ? "the Gaussian gain silences the gait change faster than the confidence gain"
                         : "not reproduced") +
              " (false detections in the 30 strides after walk -> trot: gaussian " +
              std::to_string(false_after.empty() ? -1 : false_after[0]) + ", confidence " +
              std::to_string(false_after.size() < 2 ? -1 : false_after[1]) + ")";
  j["verdict"] = r.verdict;
  r.json = j.dump(2);
  return r;
}

// ---------------------------------------------------------------------------
// Learning runs: trial plans over scenario.cpp's trial loop

/// Learning signals of each block of `block` trials.
std::vector<int> block_signals(const Outcome& r, int block) {
  std::vector<int> v;
  for (std::size_t k = 0; k < r.trials.size(); ++k) {
    if (k % block == 0) v.push_back(0);
    v.back() += r.trials[k].learning_signals;
  }
  return v;
}

std::string list(const std::vector<int>& v) {
  std::string s;
  for (int x : v) s += (s.empty() ? "" : ", ") + std::to_string(x);
  return s;
}

/// Re-judges a learning run: replaces its verdict and adds keys to its JSON.
/// A run that ended with a fall fails and says so, whatever the plan judged.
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

double start_distance(const Options& o, double L) { return o.distance_in_strides ? o.distance * L : o.distance; }

constexpr int kBlock = 10;

/// learn-two (Figs. 5.25-5.26): d1 and d2 = d1 + L/2 alternate every 10 trials, four blocks.
Outcome run_learn_two(const Options& o, std::ostream& out, std::ostream& err) {
  Options opt = o;
  opt.trials = 4 * kBlock;
  const auto distance = [&o](int k, double L) { return start_distance(o, L) + ((k / kBlock) % 2 == 1 ? 0.5 * L : 0.0); };
  Outcome r = run_distance_plan(opt, "learn-two", distance, out, err);
  const auto b = block_signals(r, kBlock);
  // Figs. 5.25-5.26: d1 not forgotten while d2 is learned (block 3 quiet),
  // and d2 learned in the end, possibly over more than one period (5.26:
  // shared cells); here: no signal in the last 5 trials.
  int tail = 0;
  for (std::size_t k = r.trials.size() >= 5 ? r.trials.size() - 5 : 0; k < r.trials.size(); ++k)
    tail += r.trials[k].learning_signals;
  const bool ok = b.size() == 4 && b[2] == 0 && tail == 0;
  rejudge(r, ok,
          std::string("VERDICT: ") + (ok ? "both start distances learned, d1 not forgotten" : "not reproduced") +
              " (learning signals per block of 10, d1 d2 d1 d2: " + list(b) + "; " + std::to_string(tail) +
              " in the last 5 trials; L = " + fmt("%.4f", r.stride_length) + " m)",
          {{"block_trials", kBlock},
           {"block_signals", b},
           {"learning_signals_last5", tail},
           {"second_distance_offset_L", 0.5}});
  return r;
}

/// learn-shift (Fig. 5.27): d1, d1 + L, d1 - L, 10 trials each.
Outcome run_learn_shift(const Options& o, std::ostream& out, std::ostream& err) {
  Options opt = o;
  opt.trials = 3 * kBlock;
  const auto distance = [&o](int k, double L) {
    const int b = k / kBlock;
    return start_distance(o, L) + (b == 1 ? L : b == 2 ? -L : 0.0);
  };
  Outcome r = run_distance_plan(opt, "learn-shift", distance, out, err);
  const auto b = block_signals(r, kBlock);
  const bool ok = b.size() == 3 && b[1] == 0 && b[2] == 0;
  rejudge(r, ok,
          std::string("VERDICT: ") + (ok ? "d1 +- L give the learned activation pattern, nothing new learned"
                                         : "not reproduced") +
              " (learning signals per block of 10, d1, d1 + L, d1 - L: " + list(b) + "; L = " +
              fmt("%.4f", r.stride_length) + " m)",
          {{"block_trials", kBlock}, {"block_signals", b}});
  return r;
}

/// learn-many (Figs. 5.28-5.29): start distances drawn from N evenly spaced
/// positions st + L (1 + k / N), k < N, in [st + L, st + 2L).
Outcome run_learn_many(const Options& o, std::ostream& out, std::ostream& err) {
  // The CLI refuses these already; a caller that builds Options gets the same answer.
  if (o.aps < 1) throw std::invalid_argument("learn-many: aps must be >= 1 (got " + std::to_string(o.aps) + ")");
  if (o.trials < 1) throw std::invalid_argument("learn-many: trials must be >= 1 (got " + std::to_string(o.trials) + ")");
  Options opt = o;
  const int n = o.aps;
  opt.quiet_last = 50;
  std::vector<int> pick(static_cast<std::size_t>(opt.trials));
  std::mt19937_64 rng(o.seed * 7919 + 17);
  std::uniform_int_distribution<int> u(0, n - 1);
  for (int& p : pick) p = u(rng);
  const auto distance = [&o, &pick, n](int k, double L) {
    return start_distance(o, L) + L * (1.0 + static_cast<double>(pick[static_cast<std::size_t>(k)]) / n);
  };
  Outcome r = run_distance_plan(opt, "learn-many", distance, out, err);
  const auto b = block_signals(r, kBlock);
  int last50 = 0, last = 0;
  const int done = static_cast<int>(r.trials.size());
  const int window = std::min(50, (opt.trials + 1) / 2);  // the rule of every trial scenario (--help)
  for (int k = 0; k < done; ++k) {
    if (k >= done - window) last50 += r.trials[k].learning_signals;
    if (r.trials[k].learning_signals > 0) last = k + 1;
  }
  std::vector<int> per_ap(static_cast<std::size_t>(n), 0), per_ap_last50(static_cast<std::size_t>(n), 0);
  for (int k = 0; k < done; ++k) {
    per_ap[pick[k]] += r.trials[k].learning_signals;
    if (k >= done - window) per_ap_last50[pick[k]] += r.trials[k].learning_signals;
  }
  const bool ok = done == opt.trials && last50 == 0;
  rejudge(r, ok,
          std::string("VERDICT: ") + (ok ? "learned" : "not learned") + " " + std::to_string(n) +
              " activation patterns (" + std::to_string(last50) + " learning signals in the last " +
              std::to_string(window) + " of " +
              std::to_string(done) + " trials, the last in trial " + std::to_string(last) + "; per block of 10: " +
              list(b) + ")",
          {{"aps", n},
           {"ap_of_trial", pick},
           {"block_trials", kBlock},
           {"block_signals", b},
           {"learning_signals_last50", last50},
           {"signals_per_ap", per_ap},
           {"signals_per_ap_last50", per_ap_last50},
           {"last_signal_trial", last}});
  return r;
}

}  // namespace

std::vector<std::string> ch5_scenario_names() {
  return {"detect", "gait-switch", "noise", "learn-two", "learn-shift", "learn-many"};
}

bool is_ch5_scenario(const std::string& name) {
  const auto v = ch5_scenario_names();
  return std::find(v.begin(), v.end(), name) != v.end();
}

Outcome run_ch5_scenario(const Options& o, std::ostream& out, std::ostream& err) {
  if (o.scenario == "detect") return run_detect(o, out, err);
  if (o.scenario == "gait-switch") return run_gait_switch(o, out, err);
  if (o.scenario == "noise") return run_noise(o, out, err);
  if (o.scenario == "learn-two") return run_learn_two(o, out, err);
  if (o.scenario == "learn-shift") return run_learn_shift(o, out, err);
  if (o.scenario == "learn-many") return run_learn_many(o, out, err);
  throw std::invalid_argument("unknown scenario '" + o.scenario + "'");
}

}  // namespace quadruped
