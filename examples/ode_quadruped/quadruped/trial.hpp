// SPDX-License-Identifier: MIT
/// @file
/// The corridor: continuous walking, obstacles placed trial after trial, learning signals.
#pragma once

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "quadruped/perturbation.hpp"
#include "quadruped/world.hpp"

namespace quadruped {

/// What the robot senses in one tick, in the order hurdle's controller wants.
struct SensorFrame {
  /// The robot file's features, first feature_count used: hip-swing or
  /// knee angles (rad), base touches (0 or 1, ground or obstacle), body
  /// pitch and roll ((deg + 45) / 90: [-45, 45] deg onto [0, 1], level 0.5).
  std::array<double, 16> features{};
  int feature_count = 8;
  std::array<double, 16> ranges{};  ///< Table 4.2 readings, first n_s used
  int range_count = 10;
  double pitch = 0.0, roll = 0.0;   ///< rad, available for AIBO-style feature sets
  /// True distance from the fore-right paw's front to the obstacle's near
  /// face along the walking direction, m; +inf without an obstacle ahead.
  double obstacle_distance = std::numeric_limits<double>::infinity();
};

/// One complete stride of the fore-right leg (touchdown to touchdown of the
/// CPG's reference leg), measured on the torso.
struct StrideRecord {
  double time = 0.0;    ///< s, at its end
  double length = 0.0;  ///< m, torso displacement along its heading
  int trial = -1;       ///< trial it belongs to, -1 between trials
  bool reflex = false;  ///< a reflex swing happened in it
};

/// Outcome of one trial.
struct TrialResult {
  int index = 0;
  double distance = 0.0;       ///< m, paw front to obstacle at placement
  int signal = 0;              ///< delta sent: +1, -1, or 0 (none)
  int learning_signals = 0;    ///< 0 or 1 (one per trial)
  std::string sensor;          ///< which touch gave it: "fore", "base", "back" or ""
  bool signal_applied = false; ///< the map took it (not ignored by its cool-down)
  /// Signals the learner gave itself (hurdle::Controller::Params::lift_off_learning), not touches.
  int own_signals = 0;
  int collisions = 0;          ///< contact episodes of any robot part with the obstacle
  unsigned parts = 0;          ///< which parts touched it: bit 1 << Part (robot.hpp)
  int reflexes = 0;            ///< reflex swings of the fore-right leg
  /// Reflex swings that lifted off with the obstacle 2 L or more ahead:
  /// armed by something other than this obstacle (false arming).
  int reflexes_far = 0;
  bool cleared = false;        ///< the paw passed the obstacle before the time-out
  bool fallen = false;         ///< the robot fell (torso low or tilted over)
  double duration = 0.0;       ///< s
  double mean_stride = 0.0;    ///< m, over the trial's complete strides
  double bl_min = 0.0, bl_max = 0.0;  ///< range of the map's output during the trial
  double reflex_start_distance = std::numeric_limits<double>::quiet_NaN();  ///< m, at the first reflex swing's lift-off
  /// m, the brain's own estimate of reflex_start_distance (the detection trigger's), NaN if it has none
  double reflex_start_estimate = std::numeric_limits<double>::quiet_NaN();
  double heading_before_reset = 0.0;  ///< rad, yaw found (and removed) at the trial's start
  double start_offset = 0.0;          ///< m, the seed's offset on the planned start distance (in `distance`)
  double heading_offset = 0.0;        ///< rad, the seed's heading the trial starts with
};

/// How trials are run.
struct TrialParams {
  double reflex_k = 1.3;       ///< the reflex arms below reflex_k * L (true distance)
  double place_phase = 0.0;    ///< CPG stride phase at which the obstacle is placed, [0, 1)
  double timeout = 30.0;       ///< s per trial
  int gap_strides = 2;         ///< strides walked with no obstacle between trials
  int warmup_strides = 30;     ///< strides walked before the first trial (the models learn the flat floor); the last 6 give L
  bool heading_reset = true;   ///< rotate the robot back to heading 0 at each trial start
  bool send_signals = true;    ///< false: signals are recorded but not given to the learner (baseline)
  double start_jitter_m = 0.0;      ///< per trial, start distance offset uniform in +-start_jitter_m
  double heading_jitter_rad = 0.0;  ///< per trial, start heading uniform in +-heading_jitter_rad
  std::uint64_t jitter_seed = 0;    ///< seed of those draws
};

/// Wall-clock accounting.
struct Timing {
  double physics_s = 0.0;  ///< collision, quick step, sensors
  double brain_s = 0.0;    ///< the controller's tick (learner and CPG)
  double sim_s = 0.0;      ///< simulated time
  double real_time_factor() const { return physics_s + brain_s > 0 ? sim_s / (physics_s + brain_s) : 0.0; }
  double brain_share() const { return physics_s + brain_s > 0 ? brain_s / (physics_s + brain_s) : 0.0; }
};

/// A trial's start: the obstacle has just been placed.
struct TrialStart {
  int index = 0;
  double distance = 0.0;  ///< m, paw front to obstacle
};

/// A reflex that lifts off with the obstacle at least this many stride
/// lengths ahead, or with none in place, was armed falsely: no obstacle
/// within 2 L.
constexpr double kFalseArmingStrides = 2.0;

/// Observer hooks for logging; all optional (override what you need).
/// Observers only read: a run with one is the same run as without.
struct CorridorObserver {
  virtual ~CorridorObserver() = default;
  virtual void on_tick(double /*time*/, const SensorFrame& /*s*/) {}
  virtual void on_stride(const StrideRecord& /*r*/) {}
  virtual void on_trial_start(const TrialStart& /*s*/) {}
  /// The trial's learning signal was decided (r.signal, r.sensor, r.signal_applied), at the tick it happened.
  virtual void on_signal(const TrialResult& /*r*/) {}
  virtual void on_trial(const TrialResult& /*r*/) {}
};

/// Brain requirements (the adapter around hurdle's controller or a bare CPG):
///   void tick(const SensorFrame&, double dt, std::array<double, 8>& q)
///   double stride_phase() const      // reference (fore-right) leg, [0, 1)
///   bool in_swing(int leg) const
///   bool learning_signal(int delta)  // true if applied
///   long signals_applied() const     // every signal the learner took, its own included
///   bool reflex_active() const       // the fore-right leg is in its reflex swing
///   double bl() const                // the map's output (0 for a bare CPG)
///   void set_stride_reference(double L)   // tells the reflex the usual stride length
///   void set_paw_offset(double b)         // the fore-right paw's distance behind the range sensors at lift-off
///   void set_stride_profile(const std::array<double, 16>& f)  // share of a stride walked by each sixteenth's end
///   double obstacle_estimate() const      // the brain's own paw-obstacle distance, m; NaN if none
template <class Brain>
class Corridor {
 public:
  Corridor(World& world, Brain& brain, const TrialParams& params)
      : w_(world), b_(brain), p_(params), jitter_(params.jitter_seed ^ kTrialStream) {}

  void set_observer(CorridorObserver* o) { obs_ = o; }

  /// One controller tick and one physics step.
  void tick() {
    sense();
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    b_.tick(frame_, w_.params().dt, q_);
    const auto t1 = clock::now();
    w_.robot().set_targets(q_);
    w_.step();
    const auto t2 = clock::now();
    timing_.brain_s += std::chrono::duration<double>(t1 - t0).count();
    timing_.physics_s += std::chrono::duration<double>(t2 - t1).count();
    timing_.sim_s += w_.params().dt;
    track_stride();
    const double z = dBodyGetPosition(w_.robot().torso())[2];
    if (z < 0.6 * w_.robot().leg_length() || std::abs(frame_.pitch) > 0.8 || std::abs(frame_.roll) > 0.8) {
      fallen_ = true;
    }
    if (obs_ != nullptr) obs_->on_tick(w_.time(), frame_);
  }

  /// True once the robot has fallen (torso below 0.6 leg lengths, or
  /// pitched or rolled by more than 0.8 rad); it stays true.
  bool fallen() const { return fallen_; }

  /// Walks n complete strides; returns their mean length (m).
  double walk_strides(int n) {
    const std::size_t first = strides_.size();
    const double t_end = w_.time() + 3.0 * n + 5.0;
    while (static_cast<int>(strides_.size() - first) < n && !fallen_ && w_.time() < t_end) tick();
    double sum = 0;
    for (std::size_t k = first; k < strides_.size(); ++k) sum += strides_[k].length;
    const std::size_t got = strides_.size() - first;
    return got > 0 ? sum / static_cast<double>(got) : 0.0;
  }

  /// Warm-up: walks, then measures the usual stride length L and hands it to
  /// the brain's reflex.
  double warm_up() {
    const int n = std::max(p_.warmup_strides, 7);
    walk_strides(n - 6);
    paw_offset_sum_ = 0, paw_offset_count_ = 0;
    bin_walked_.fill(0.0);
    stride_length_ = walk_strides(6);
    if (fallen_ || !(stride_length_ > 0)) {
      const dReal* p = dBodyGetPosition(w_.robot().torso());
      throw RobotFileError(w_.robot().model().json_path + ": the robot " +
                           (fallen_ ? "fell" : "did not walk (no complete stride)") + " in the warm-up (torso at z = " +
                           std::to_string(p[2]) + " m, pitch " + std::to_string(frame_.pitch * 180 / M_PI) +
                           " deg, roll " + std::to_string(frame_.roll * 180 / M_PI) +
                           " deg): check the masses, the servo limits and the gait settings");
    }
    b_.set_stride_reference(stride_length_);
    if (paw_offset_count_ > 0) b_.set_paw_offset(paw_offset_sum_ / paw_offset_count_);
    // The share of a stride walked by the end of each sixteenth of it (the tracker's odometry).
    std::array<double, kProfileBins> profile{};
    double total = 0;
    for (double w : bin_walked_) total += std::max(w, 1e-9);
    double sum = 0;
    for (int k = 0; k < kProfileBins; ++k) profile[k] = (sum += std::max(bin_walked_[k], 1e-9)) / total;
    profile[kProfileBins - 1] = 1.0;
    b_.set_stride_profile(profile);
    return stride_length_;
  }

  /// One trial with the obstacle placed `distance` m ahead of the fore-right paw.
  TrialResult run_trial(double distance) {
    TrialResult r;
    r.index = trial_count_;
    // Both draws every trial, used or not, so one setting does not shift the other's stream.
    r.start_offset = p_.start_jitter_m * jitter_();
    r.heading_offset = p_.heading_jitter_rad * jitter_();
    distance += r.start_offset;
    r.distance = distance;
    walk_strides(p_.gap_strides);
    wait_for_phase(p_.place_phase);
    if (p_.heading_reset) {
      double yaw, pitch, roll;
      w_.robot().attitude(yaw, pitch, roll);
      r.heading_before_reset = yaw;
      w_.robot().rotate_about_vertical(r.heading_offset - yaw);
    }
    const Robot& robot = w_.robot();
    double paw[3];
    robot.paw_position(kRightFore, paw);
    w_.place_obstacle(robot.paw_front_x(kRightFore) + distance, paw[1]);
    current_trial_ = trial_count_;
    if (obs_ != nullptr) obs_->on_trial_start(TrialStart{r.index, distance});
    const double t_start = w_.time();
    const std::size_t first_stride = strides_.size();
    bool was_reflex = false, touching = false, lifted = false, in_reflex = false;
    r.bl_min = r.bl_max = b_.bl();
    const long signals_before = b_.signals_applied();
    while (true) {
      tick();
      const double bl = b_.bl();
      r.bl_min = std::min(r.bl_min, bl);
      r.bl_max = std::max(r.bl_max, bl);
      const PawTouch& t = w_.touch()[kRightFore];
      const bool swing = b_.in_swing(kRightFore);
      const bool reflex_swing = b_.reflex_active();
      // The reflex swing, for the touch sensors, lasts from the reflex
      // lift-off until the paw is back on the floor (the CPG's touchdown
      // comes earlier: the servos lag).
      if (reflex_swing && !was_reflex) {
        ++r.reflexes;
        lifted = false;
        in_reflex = true;
        if (std::isnan(r.reflex_start_distance)) {
          r.reflex_start_distance = frame_.obstacle_distance;
          r.reflex_start_estimate = b_.obstacle_estimate();
        }
        if (frame_.obstacle_distance >= kFalseArmingStrides * stride_length_) ++r.reflexes_far;
      }
      was_reflex = reflex_swing;
      if (in_reflex && !t.base()) lifted = true;
      if (in_reflex && lifted && t.base_ground && !reflex_swing) in_reflex = false;
      const bool hit = w_.robot_hit_obstacle();
      r.parts |= w_.obstacle_parts();
      if (hit && !touching) ++r.collisions;
      touching = hit;

      if (r.signal == 0) {
        int delta = 0;
        if (t.back_obstacle) {
          delta = +1, r.sensor = "back";
        } else if (in_reflex && t.fore_obstacle) {
          delta = -1, r.sensor = "fore";
        } else if (in_reflex && lifted && t.base_obstacle) {
          delta = -1, r.sensor = "base";
        }
        if (delta != 0) {
          r.signal = delta;
          r.learning_signals = 1;
          r.signal_applied = p_.send_signals && b_.learning_signal(delta);
          if (obs_ != nullptr) obs_->on_signal(r);
        }
      }
      // Done when the fore-right paw stands on the floor beyond the obstacle.
      if (robot.paw_back_x(kRightFore) > w_.obstacle_far_x() && !swing && t.base_ground && !t.obstacle()) {
        r.cleared = true;
        break;
      }
      if (w_.time() - t_start > p_.timeout || fallen_) break;
    }
    w_.park_obstacle();
    r.own_signals = static_cast<int>(b_.signals_applied() - signals_before) - (r.signal_applied ? 1 : 0);
    r.fallen = fallen_;
    current_trial_ = -1;
    r.duration = w_.time() - t_start;
    double sum = 0;
    int n = 0;
    for (std::size_t k = first_stride; k < strides_.size(); ++k) sum += strides_[k].length, ++n;
    r.mean_stride = n > 0 ? sum / n : 0.0;
    ++trial_count_;
    if (obs_ != nullptr) obs_->on_trial(r);
    return r;
  }

  double stride_length() const { return stride_length_; }
  const std::vector<StrideRecord>& strides() const { return strides_; }
  const Timing& timing() const { return timing_; }
  const SensorFrame& frame() const { return frame_; }
  World& world() { return w_; }

 private:
  void sense() {
    const Robot& robot = w_.robot();
    double yaw;
    robot.attitude(yaw, frame_.pitch, frame_.roll);
    const RobotModel& m = robot.model();
    frame_.feature_count = static_cast<int>(m.features.size());
    for (std::size_t k = 0; k < m.features.size(); ++k) {
      const int leg = m.feature_legs[k];
      double& f = frame_.features[k];
      switch (m.features[k]) {
        case Feature::hip_swing: f = robot.hip_angle(leg); break;
        case Feature::knee: f = robot.knee_flexion(leg); break;
        case Feature::base_touch: f = w_.touch()[leg].base() ? 1.0 : 0.0; break;
        // Chapter 4.1: pitch and roll normalised from [0, 90] deg around 45.
        case Feature::pitch: f = (frame_.pitch * 180 / M_PI + 45) / 90; break;
        case Feature::roll: f = (frame_.roll * 180 / M_PI + 45) / 90; break;
      }
    }
    const RangeScanner& rs = w_.range();
    frame_.range_count = rs.count();
    frame_.ranges = rs.reading();
    frame_.obstacle_distance = std::numeric_limits<double>::infinity();
    if (w_.obstacle_active() && robot.paw_back_x(kRightFore) < w_.obstacle_far_x()) {
      frame_.obstacle_distance = std::max(0.0, w_.obstacle_near_x() - robot.paw_front_x(kRightFore));
    }
  }

  void wait_for_phase(double phase) {
    double prev = b_.stride_phase();
    for (int guard = 0; guard < 1000000; ++guard) {
      tick();
      const double now = b_.stride_phase();
      const bool crossed = (prev < phase && now >= phase) || (now < prev && (now >= phase || prev < phase));
      prev = now;
      if (crossed) return;
    }
  }

  void track_stride() {
    double yaw, pitch, roll;
    w_.robot().attitude(yaw, pitch, roll);
    // The fore-right paw's distance behind the range sensors at its lift-offs, along the heading.
    const bool swing = b_.in_swing(kRightFore);
    if (swing && !was_swing_) {
      const auto& o = w_.range().origin();
      double paw[3];
      w_.robot().paw_position(kRightFore, paw);
      const double front = w_.robot().paw_front_x(kRightFore) - paw[0];  // the paw's front beyond its centre, along x
      paw_offset_sum_ += (o[0] - paw[0]) * std::cos(yaw) + (o[1] - paw[1]) * std::sin(yaw) - front;
      ++paw_offset_count_;
    }
    was_swing_ = swing;
    const double phase = b_.stride_phase();
    const dReal* p = dBodyGetPosition(w_.robot().torso());
    {
      const int bin = std::clamp(static_cast<int>(phase * kProfileBins), 0, kProfileBins - 1);
      bin_walked_[bin] += (p[0] - last_torso_[0]) * std::cos(yaw) + (p[1] - last_torso_[1]) * std::sin(yaw);
      last_torso_ = {p[0], p[1]};
    }
    stride_reflex_ = stride_reflex_ || b_.reflex_active();
    if (phase + 0.5 < last_phase_) {  // wrapped: the reference leg touched down
      if (have_start_) {
        StrideRecord s;
        s.time = w_.time();
        s.length = (p[0] - start_[0]) * std::cos(yaw) + (p[1] - start_[1]) * std::sin(yaw);
        s.trial = current_trial_;
        s.reflex = stride_reflex_;
        stride_reflex_ = false;
        strides_.push_back(s);
        if (obs_ != nullptr) obs_->on_stride(s);
      }
      start_ = {p[0], p[1]};
      have_start_ = true;
    }
    last_phase_ = phase;
  }

  World& w_;
  Brain& b_;
  TrialParams p_;
  SignedUniform jitter_;
  CorridorObserver* obs_ = nullptr;
  SensorFrame frame_{};
  std::array<double, 8> q_{};
  Timing timing_{};
  std::vector<StrideRecord> strides_;
  std::array<double, 2> start_{};
  bool have_start_ = false;
  bool was_swing_ = false;
  static constexpr int kProfileBins = 16;
  std::array<double, kProfileBins> bin_walked_{};  // torso travel per phase bin over the warm-up's last strides
  std::array<double, 2> last_torso_{};
  double paw_offset_sum_ = 0;
  int paw_offset_count_ = 0;
  bool stride_reflex_ = false;
  double last_phase_ = 0.0;
  double stride_length_ = 0.07;
  int trial_count_ = 0;
  bool fallen_ = false;
  int current_trial_ = -1;
};

}  // namespace quadruped
