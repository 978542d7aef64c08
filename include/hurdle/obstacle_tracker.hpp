// SPDX-License-Identifier: MIT
/// @file
/// ObstacleTracker: how far ahead of the stepping paw the obstacle is, from the robot's own detections.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "hurdle/params.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Where the obstacle is, from the detections of a fan of range sensors and
/// the walked distance (**beyond** the dissertation, docs/departures.md): it
/// gives the step-over reflex the distance the dissertation's rule (section
/// 4.2, docs/cpg.md) compares with k L, so the detection trigger arms the
/// same swing the distance trigger would.
///
/// - Walked distance s: L per stride, from the CPG's stride phase
///   (advance()). A body does not move at one speed through a stride (the
///   ODE example's: 1 to 7 mm per sixteenth of a stride), so the share of L
///   walked by each phase may be given (set_stride_profile, e.g. measured on
///   a calibration walk); by default it is uniform.
/// - A detection (o_i < 0: nearer than predicted) on sensor i whose mean
///   raw range in the phase was r_i puts the obstacle at z = s̄ + a_i r_i,
///   s̄ the phase's mean walked distance and a_i = `reach[i]` the sensor's
///   horizontal distance per range unit (the sine of its angle from the
///   vertical times the length of one unit). The position p is the inverse-variance mean of the detections
///   (a one-dimensional Kalman filter of a target at rest): a detection's
///   variance is (σ_r a_i r_i)² + σ_0², and p's grows by q per unit walked
///   (odometry drift). A detection more than `gate` standard deviations from
///   p starts a candidate, which replaces p once it has `min_detections`
///   consistent detections of its own: one stray detection does not undo a
///   confirmed obstacle, and a new obstacle is taken up.
/// - With `first_detection_per_sensor` (the default) only each sensor's first
///   detection of an obstacle moves p; its later consistent ones still count
///   toward `min_detections`. Why: a ray that comes nearer sweeps up the
///   obstacle's face and then along its top, so its later detections read
///   the top, beyond the face (the ODE example: p from first detections
///   +2.6 mm at the lift-off, from all +5.2 mm; docs/learning.md §23).
/// - distance() = p − s + b, b (`paw_offset`) the stepping paw's distance
///   behind the sensors at its lift-off: at each lift-off it is the paw's
///   own distance. NaN until `min_detections` consistent detections, and
///   again once the obstacle is a stride behind the paw.
///
/// Units: reach converts range units to the unit of the stride length (m in
/// the example). Every call is noexcept and allocates nothing.
class ObstacleTracker {
 public:
  struct Params {
    Vector reach;                 ///< a_i, n_s values >= 0; 0 leaves sensor i out; empty: no tracking
    Scalar paw_offset = 0;        ///< b
    Scalar relative_noise = 0.05; ///< σ_r
    Scalar noise_floor = 0.003;   ///< σ_0
    Scalar drift = 0.0005;        ///< q
    Scalar gate = 3;
    Index min_detections = 2;
    bool first_detection_per_sensor = true;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"reach", "a", "each sensor's horizontal distance per range unit (0: not used), n_s or empty",
                  "length per range unit", Bounds::at_least(0)},
        p.reach);
      v(ParamInfo{"paw_offset", "b", "the stepping paw's distance behind the sensors at its lift-off", "length",
                  Bounds::any()},
        p.paw_offset);
      v(ParamInfo{"relative_noise", "sigma_r", "a detection's standard deviation per unit of its distance", "",
                  Bounds::at_least(0)},
        p.relative_noise);
      v(ParamInfo{"noise_floor", "sigma_0", "a detection's least standard deviation", "length", Bounds::above(0)},
        p.noise_floor);
      v(ParamInfo{"drift", "q", "growth of the position's variance per unit walked", "length", Bounds::at_least(0)},
        p.drift);
      v(ParamInfo{"gate", "", "detections farther than this many standard deviations start a new obstacle", "",
                  Bounds::above(0)},
        p.gate);
      v(ParamInfo{"min_detections", "", "consistent detections before distance() is known", "",
                  Bounds::at_least(1)},
        p.min_detections);
      v(ParamInfo{"first_detection_per_sensor", "",
                  "only each sensor's first detection of an obstacle moves its position (later ones read the top)", "",
                  Bounds::any()},
        p.first_detection_per_sensor);
    }
  };

  /// @throws ConfigError naming the parameter: a bound of visit_params, or
  ///         reach neither empty nor of size `sensors`.
  ObstacleTracker(Index sensors, const Params& params)
      : p_(params),
        range_sum_(Vector::Zero(sensors)),
        track_{0, 0, 0, Vector::Zero(sensors)},
        candidate_{0, 0, 0, Vector::Zero(sensors)},
        paw_offset_(params.paw_offset) {
    check_params(p_, "hurdle::ObstacleTracker");
    detail::require(p_.reach.size() == 0 || p_.reach.size() == sensors, "hurdle::ObstacleTracker", "reach.size()",
                    "0 or n_s", p_.reach.size());
  }

  /// True if reach was given: the tracker has sensors to track with.
  bool enabled() const noexcept { return p_.reach.size() != 0; }

  /// Walks on to stride phase `phase` in [0, 1) with stride length L > 0.
  /// @return bad_value for a phase outside [0, 1) or an L not finite and
  ///         > 0; non_finite for a walked distance beyond kMaxWalked; nothing changed.
  Status advance(Scalar phase, Scalar stride_length) noexcept {
    if (!(phase >= 0 && phase < 1) || !(stride_length > 0) || !std::isfinite(stride_length)) return Status::bad_value;
    if (last_phase_ >= 0) {
      Scalar progress = walked_share(phase) - walked_share(last_phase_);
      if (phase < last_phase_) progress += 1;  // F increases: a smaller phase is the next stride
      const Scalar walked = progress * stride_length;
      if (!(walked_ + walked < kMaxWalked)) return Status::non_finite;
      walked_ += walked;
      track_.variance += p_.drift * walked;
      if (known() && distance() < -stride_length) forget();
    }
    last_phase_ = phase;
    return Status::ok;
  }

  /// Takes one tick's raw ranges into the running phase's mean.
  /// @return bad_size unless ranges has n_s values, non_finite if the sum
  ///         would overflow; nothing changed.
  Status take_ranges(ConstVectorView ranges) noexcept {
    if (ranges.size() != range_sum_.size()) return Status::bad_size;
    if (!(range_sum_ + ranges).allFinite()) return Status::non_finite;
    range_sum_ += ranges;
    walked_sum_ += walked_;
    ++range_count_;
    return Status::ok;
  }

  /// A phase completed with detections o (n_s values): each nearer-than-
  /// predicted detection on a tracked sensor is a measurement; the phase's
  /// mean ranges start again. @return bad_size (nothing changed) unless
  /// o has n_s values.
  Status phase_completed(ConstVectorView o) noexcept {
    if (o.size() != range_sum_.size()) return Status::bad_size;
    if (enabled() && range_count_ > 0) {
      // The mean range is where the obstacle was seen from the phase's mean position.
      const Scalar walked = walked_sum_ / static_cast<Scalar>(range_count_);
      for (Index i = 0; i < o.size(); ++i) {
        const Scalar ahead = p_.reach(i) * range_sum_(i) / static_cast<Scalar>(range_count_);
        if (o(i) < 0 && ahead > 0 && std::isfinite(ahead)) measure(walked + ahead, ahead, i);
      }
    }
    range_sum_.setZero();
    walked_sum_ = 0;
    range_count_ = 0;
    return Status::ok;
  }

  /// Stepping paw to the obstacle, in the stride length's unit; NaN if unknown.
  Scalar distance() const noexcept {
    return known() ? track_.position - walked_ + paw_offset_ : std::numeric_limits<Scalar>::quiet_NaN();
  }
  /// Consistent detections since the current obstacle was first seen (whether or not they moved p).
  Index detections() const noexcept { return track_.detections; }
  /// The position's standard deviation, NaN if nothing is tracked.
  Scalar deviation() const noexcept {
    return track_.detections > 0 ? std::sqrt(track_.variance) : std::numeric_limits<Scalar>::quiet_NaN();
  }

  /// The share of a stride walked by the end of each of m equal phase bins:
  /// m values, increasing, the last 1 (linear within a bin); empty: uniform.
  /// @return bad_size for more than kMaxProfile values, bad_value for values
  ///         not increasing from > 0 to 1; nothing changed.
  Status set_stride_profile(ConstVectorView cumulative) noexcept {
    const Index m = cumulative.size();
    if (m > kMaxProfile) return Status::bad_size;
    if (!is_profile(cumulative)) return Status::bad_value;
    profile_size_ = m;
    profile_.head(m) = cumulative;
    return Status::ok;
  }
  static constexpr Index kMaxProfile = 64;
  /// So that a phase's sum of walked distances stays finite.
  static constexpr Scalar kMaxWalked = 1e250;

  /// Sets b after construction, e.g. from a calibration walk. @return
  /// bad_value (nothing changed) unless b is finite.
  Status set_paw_offset(Scalar b) noexcept {
    if (!std::isfinite(b)) return Status::bad_value;
    paw_offset_ = b;
    return Status::ok;
  }
  Scalar paw_offset() const noexcept { return paw_offset_; }

  /// The name of the first state member outside its range (a loaded file), or nullptr.
  const char* invalid_state() const noexcept {
    if (!(profile_size_ >= 0 && profile_size_ <= kMaxProfile && is_profile(profile_.head(profile_size_))))
      return "obstacle.profile (increasing from > 0 to 1, at most 64 values)";
    if (!(last_phase_ == -1 || (last_phase_ >= 0 && last_phase_ < 1))) return "obstacle.last_phase (-1 or in [0, 1))";
    return nullptr;
  }

  /// Forgets the obstacle (e.g. when the caller knows it was removed).
  void forget() noexcept {
    track_.detections = 0;
    track_.variance = 0;
    track_.sensor_detections.setZero();
    candidate_.detections = 0;
    candidate_.sensor_detections.setZero();
  }

  const Params& params() const noexcept { return p_; }

  template <class V>
  void visit_state(V&& v) {
    visit_impl(*this, v);
  }
  template <class V>
  void visit_state(V&& v) const {
    visit_impl(*this, v);
  }

 private:
  struct Track {
    Scalar position;           // p, in walked-distance coordinates
    Scalar variance;
    Index detections;          // consistent detections, fused or only counted
    Vector sensor_detections;  // the same per sensor
  };

  template <class Self, class V>
  static void visit_impl(Self& self, V& v) {
    v("walked", self.walked_);
    v("last_phase", self.last_phase_);
    v("position", self.track_.position);
    v("variance", self.track_.variance, StateRule::non_negative);
    v("detections", self.track_.detections, StateRule::count);
    v("paw_offset", self.paw_offset_);
    v("candidate_position", self.candidate_.position);
    v("candidate_variance", self.candidate_.variance, StateRule::non_negative);
    v("candidate_detections", self.candidate_.detections, StateRule::count);
    v("sensor_detections", self.track_.sensor_detections, StateRule::count);
    v("candidate_sensor_detections", self.candidate_.sensor_detections, StateRule::count);
    v("profile", self.profile_);
    v("profile_size", self.profile_size_, StateRule::count);
    v("range_sum", self.range_sum_);
    v("walked_sum", self.walked_sum_);
    v("range_count", self.range_count_, StateRule::count);
  }

  bool known() const noexcept { return track_.detections >= p_.min_detections; }

  template <class Segment>
  static bool is_profile(const Segment& f) noexcept {
    for (Index k = 0; k < f.size(); ++k) {
      const Scalar before = k == 0 ? 0 : f(k - 1);
      if (!(f(k) > before) || !std::isfinite(f(k))) return false;
    }
    return f.size() == 0 || f(f.size() - 1) == 1;
  }

  // F(phase): the share of the stride walked since phase 0.
  Scalar walked_share(Scalar phase) const noexcept {
    if (profile_size_ == 0) return phase;
    const Scalar at = phase * static_cast<Scalar>(profile_size_);
    const Index k = std::min(static_cast<Index>(at), profile_size_ - 1);
    const Scalar before = k == 0 ? 0 : profile_(k - 1);
    return before + (at - static_cast<Scalar>(k)) * (profile_(k) - before);
  }

  // Takes detection z (variance r) of sensor i into t if t is empty or z is
  // within its gate: one step of the Kalman filter of a target at rest, or,
  // under first_detection_per_sensor for a sensor t has measured already
  // (its view of the obstacle's top), a count toward min_detections only.
  bool take(Track& t, Scalar z, Scalar r, Index i) const noexcept {
    if (t.detections == 0) {
      t.position = z, t.variance = r;
      t.sensor_detections.setZero();
    } else if (std::abs(z - t.position) > p_.gate * std::sqrt(t.variance + r)) {
      return false;
    } else if (!(p_.first_detection_per_sensor && t.sensor_detections(i) > 0)) {
      const Scalar k = t.variance / (t.variance + r);
      t.position += k * (z - t.position);
      t.variance *= 1 - k;
    }
    ++t.detections;
    t.sensor_detections(i) += 1;
    return true;
  }

  void measure(Scalar z, Scalar ahead, Index i) noexcept {
    const Scalar sd = p_.relative_noise * ahead;
    const Scalar r = sd * sd + p_.noise_floor * p_.noise_floor;
    if (take(track_, z, r, i)) return;
    if (!take(candidate_, z, r, i)) {
      candidate_.detections = 0;  // inconsistent with both: a candidate of its own
      (void)take(candidate_, z, r, i);
    }
    if (candidate_.detections >= p_.min_detections || !known()) {
      track_ = candidate_;  // same sizes: no allocation
      candidate_.detections = 0;
      candidate_.sensor_detections.setZero();
    }
  }

  Params p_;
  Vector range_sum_;           // the running phase's raw ranges, summed per sensor
  Scalar walked_sum_ = 0;      // and s at each of its ticks
  Index range_count_ = 0;
  Scalar walked_ = 0;          // s
  Scalar last_phase_ = -1;     // -1: not yet advanced
  Track track_;      // the obstacle
  Track candidate_;  // an inconsistent detection's own track
  Vector profile_ = Vector::Zero(kMaxProfile);  // F at each bin's end; the first profile_size_ are used
  Index profile_size_ = 0;
  Scalar paw_offset_;
};

}  // namespace hurdle
