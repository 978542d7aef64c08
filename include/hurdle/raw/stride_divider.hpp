// SPDX-License-Identifier: MIT
/// @file
/// The raw layer: bins every tick into a stride phase, averages each phase and publishes one normalised record r_j.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "hurdle/detail/finite.hpp"
#include "hurdle/params.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Stride division of the raw layer (dissertation section 3.1, "Raw Layer",
/// Eq. 3.1): the stride is split into n_p equal phases, the proprioceptive
/// features x and the range readings y are averaged over the ticks of each
/// phase, normalised, and published once per completed phase as
/// r_j = (x_j, y_j).
///
/// Phase binning. `stride_phase` is the CPG's time-uniform fraction of the
/// stride in [0, 1); the tick belongs to phase j = floor(stride_phase * n_p).
/// A phase is published only when the stream moves on *normally*, from j to
/// (j + 1) mod n_p, and only if the phase was itself entered normally: a
/// phase entered after construction, after reset() or after a jump may have
/// been entered half-way through, so its average would cover only part of
/// the phase. Any other bin change (bins skipped, going backwards) is a jump:
/// the interrupted phase is discarded and counted in discarded_phases().
/// Moving back and forth *inside* one bin is not a jump. With n_p = 1 every
/// tick is in bin 0, so a stride boundary is recognised as stride_phase
/// falling by more than half a stride.
///
/// Normalisation. Range values are divided by a per-sensor maximum and
/// clamped to [0, 1] (readings are distances, so >= 0):
///   - RangeScaling::running_max (default): the largest raw per-tick value
///     the sensor has returned so far, counting every accepted tick (also
///     ticks of a phase that is later discarded: they are valid readings),
///     never below `range_floor`, so nothing divides by 0. The maximum used
///     for a record is the one at the moment it is published.
///   - RangeScaling::configured_max: the fixed `range_max` of each sensor;
///     a phase average above it saturates at 1.
/// Features are normalised per feature as x_norm = (x - offset) / scale
/// (e.g. AIBO pitch in degrees: offset 0, scale 90); an empty offset means
/// 0, an empty scale means 1 (binary touch sensors need none).
///
/// Robustness. A tick with a non-finite value, a negative range, inputs of
/// the wrong size or values whose phase sum would overflow is rejected
/// before anything is accumulated and counted in rejected_samples(), so it
/// can never reach the averages or the maxima.
///
/// Real time: every buffer is allocated by the constructor; add() and
/// reset() never allocate and never throw.
class StrideDivider {
 public:
  /// How range readings are scaled to [0, 1].
  enum class RangeScaling {
    running_max,     ///< largest raw per-tick reading seen so far (dissertation's choice)
    configured_max,  ///< a fixed maximum per sensor (e.g. the sensor's datasheet range)
  };

  /// The vectors' sizes depend on the shape (range_max: 0 or n_s, the
  /// features' 0 or n_f); the constructor checks them.
  struct Params {
    RangeScaling range_scaling = RangeScaling::running_max;
    Vector range_max;
    Scalar range_floor = 1e-9;
    Vector feature_offset;
    Vector feature_scale;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"range_scaling", "", "how ranges are scaled to [0, 1]", "", Bounds::in(0, 1),
                  "running_max|configured_max"},
        p.range_scaling);
      v(ParamInfo{"range_max", "", "configured_max: the n_s maxima; running_max: optional initial maxima",
                  "sensor unit", Bounds::above(0)},
        p.range_max);
      v(ParamInfo{"range_floor", "", "running_max: the lower bound of the running maximum", "sensor unit",
                  Bounds::above(0)},
        p.range_floor);
      v(ParamInfo{"feature_offset", "", "n_f offsets, x_norm = (x - offset) / scale, or empty (0)", "feature unit",
                  Bounds::any()},
        p.feature_offset);
      v(ParamInfo{"feature_scale", "", "n_f scales, or empty (1); normal, so 1 / scale is finite", "feature unit",
                  Bounds::at_least(std::numeric_limits<Scalar>::min())},
        p.feature_scale);
    }
  };

  /// @throws ConfigError naming the parameter: bad shape, range_max of the
  ///         wrong size or with a value <= 0 (or empty in configured_max
  ///         mode), range_floor <= 0, feature_offset / feature_scale neither
  ///         empty nor of size n_f, a scale <= 0 or any non-finite value.
  StrideDivider(const GridShape& shape, const Params& params)
      : shape_(checked(shape)),
        range_scaling_(params.range_scaling),
        offset_(Vector::Zero(shape_.features)),
        inv_scale_(Vector::Ones(shape_.features)),
        range_max_(Vector::Constant(shape_.sensors, params.range_floor)),
        feature_sum_(Vector::Zero(shape_.features)),
        range_sum_(Vector::Zero(shape_.sensors)),
        features_(Vector::Zero(shape_.features)),
        ranges_(Vector::Zero(shape_.sensors)),
        inputs_(Vector::Zero(shape_.inputs())) {
    constexpr const char* where = "StrideDivider";
    detail::require(params.range_scaling == RangeScaling::running_max ||
                        params.range_scaling == RangeScaling::configured_max,
                    where, "range_scaling", "running_max or configured_max", static_cast<int>(params.range_scaling));
    detail::require(params.range_floor > 0 && std::isfinite(params.range_floor), where, "range_floor",
                    "finite and > 0", params.range_floor);
    const bool configured = params.range_scaling == RangeScaling::configured_max;
    if (configured || params.range_max.size() != 0) {
      detail::require(params.range_max.size() == shape.sensors, where, "range_max.size()",
                      configured ? "n_s (required with RangeScaling::configured_max)" : "0 or n_s",
                      params.range_max.size());
      for (Index i = 0; i < shape.sensors; ++i) {
        detail::require(params.range_max[i] > 0 && std::isfinite(params.range_max[i]), where, "range_max[i]",
                        "finite and > 0", params.range_max[i]);
      }
      range_max_ = configured ? params.range_max : params.range_max.cwiseMax(params.range_floor);
    }
    if (params.feature_offset.size() != 0) {
      detail::require(params.feature_offset.size() == shape.features, where, "feature_offset.size()", "0 or n_f",
                      params.feature_offset.size());
      for (Index k = 0; k < shape.features; ++k) {
        detail::require(std::isfinite(params.feature_offset[k]), where, "feature_offset[k]", "finite",
                        params.feature_offset[k]);
      }
      offset_ = params.feature_offset;
    }
    if (params.feature_scale.size() != 0) {
      detail::require(params.feature_scale.size() == shape.features, where, "feature_scale.size()", "0 or n_f",
                      params.feature_scale.size());
      for (Index k = 0; k < shape.features; ++k) {
        // Normal, so 1 / scale is finite: a denormal scale gave x = inf for every feature.
        detail::require(params.feature_scale[k] >= std::numeric_limits<Scalar>::min() &&
                            std::isfinite(params.feature_scale[k]),
                        where, "feature_scale[k]", "finite and >= DBL_MIN (2.2e-308)", params.feature_scale[k]);
      }
      inv_scale_ = params.feature_scale.cwiseInverse();
    }
    inputs_[0] = 1;
  }

  /// Takes in one controller tick.
  /// @param stride_phase  the CPG's stride fraction, [0, 1); being periodic,
  ///                      a finite value outside is wrapped into [0, 1)
  /// @param features      the n_f raw proprioceptive features x_k
  /// @param ranges        the n_s raw range readings y_i, >= 0
  /// @return true when this tick completed a phase and a new record was
  ///         published (completed_phase(), features(), ranges(), inputs());
  ///         false otherwise, including a rejected tick (last_status() says
  ///         why: bad_size, bad_value or non_finite, as for take()).
  [[nodiscard]] bool add(Scalar stride_phase, ConstVectorView features, ConstVectorView ranges) noexcept {
    if (!std::isfinite(stride_phase)) return reject(Status::bad_value);
    const Scalar phase = stride_phase - std::floor(stride_phase);
    return take(bin_of(phase), phase, features, ranges);
  }

  /// The phase bin of a stride fraction in [0, 1): floor(phase * n_p), which
  /// can round up to n_p for a phase just below 1, hence the clamp.
  Index bin_of(Scalar phase) const noexcept {
    return std::min<Index>(static_cast<Index>(phase * static_cast<Scalar>(shape_.phases)), shape_.phases - 1);
  }

  /// add() for a tick its caller has already binned: bin = bin_of(phase),
  /// phase in [0, 1) (the Controller's tick, which needs the bin for the
  /// learning map too). Refuses, counting it in rejected_samples() and
  /// changing nothing else (last_status() says why): bad_phase for a phase
  /// outside [0, 1) or a bin that is not bin_of(phase); bad_size; bad_value
  /// for a non-finite value or a negative range; non_finite for a tick whose
  /// phase sums would overflow (values near DBL_MAX).
  [[nodiscard]] bool take(Index bin, Scalar phase, ConstVectorView features, ConstVectorView ranges) noexcept {
    if (!(phase >= 0 && phase < 1) || bin != bin_of(phase)) return reject(Status::bad_phase);
    if (features.size() != shape_.features || ranges.size() != shape_.sensors) return reject(Status::bad_size);
    // Only a tick that stays in its bin adds to sums already taken; a new
    // bin starts them from this tick's values.
    const bool stays = bin_ >= 0 && bin == bin_ && !is_normal_advance(bin, phase);
    const bool values_finite = detail::all_finite(features) && detail::all_finite(ranges);
    if (!values_finite || !(ranges.array() >= 0).all()) return reject(Status::bad_value);
    if (stays && !(detail::all_finite(feature_sum_ + features) && detail::all_finite(range_sum_ + ranges)))
      return reject(Status::non_finite);
    last_status_ = Status::ok;
    if (range_scaling_ == RangeScaling::running_max) range_max_ = range_max_.cwiseMax(ranges);

    bool published = false;
    if (bin_ < 0) {
      start_bin(bin, false);
    } else if (is_normal_advance(bin, phase)) {
      if (bin_whole_ && ticks_ > 0) {
        publish();
        published = true;
      } else if (ticks_ > 0) {
        ++discarded_phases_;
      }
      start_bin(bin, true);
    } else if (bin != bin_) {
      ++discarded_phases_;
      start_bin(bin, false);
    }
    feature_sum_ += features;
    range_sum_ += ranges;
    ++ticks_;
    last_phase_ = phase;
    return published;
  }

  /// Forgets the phase in progress (e.g. after a gait change or a fall):
  /// nothing of it is published, and the phase after it is not either,
  /// since it may be entered half-way through. Keeps the running maxima,
  /// the last record and the counters. Never allocates.
  void reset() noexcept {
    if (bin_ >= 0 && ticks_ > 0) ++discarded_phases_;
    bin_ = -1;
    ticks_ = 0;
    bin_whole_ = false;
    feature_sum_.setZero();
    range_sum_.setZero();
  }

  /// Why the last add() or take() was refused (see take()), or ok if it was taken in.
  Status last_status() const noexcept { return last_status_; }

  /// Phase j of the last published record, -1 before the first.
  Index completed_phase() const noexcept { return completed_phase_; }
  /// The last record's normalised feature averages x_j (size n_f).
  const Vector& features() const noexcept { return features_; }
  /// The last record's range averages y_j, normalised to [0, 1] (size n_s).
  const Vector& ranges() const noexcept { return ranges_; }
  /// [1, x_j] (size n_f + 1): the predictors' input of Eq. 3.3.
  const Vector& inputs() const noexcept { return inputs_; }
  /// The per-sensor maxima in use (running or configured), sensor unit.
  const Vector& range_max() const noexcept { return range_max_; }
  /// Records published so far.
  Index emitted_records() const noexcept { return emitted_records_; }
  /// Ticks refused by add() or take() (last_status() names the last reason).
  Index rejected_samples() const noexcept { return rejected_samples_; }
  /// Phases thrown away: interrupted by a jump or a reset(), or entered
  /// part-way (the first after construction, reset() or a jump).
  Index discarded_phases() const noexcept { return discarded_phases_; }
  /// The phase bin the stream is in now, -1 after construction or reset().
  Index current_bin() const noexcept { return bin_; }
  const GridShape& shape() const noexcept { return shape_; }

  /// Calls v("name", member, rule) for the whole state: the running maxima,
  /// the counters, the phase in progress and the last record, so that a
  /// controller saved and reloaded mid-stride (hurdle/io) bins the next
  /// ticks exactly as the original would.
  template <class Visitor>
  void visit_state(Visitor&& v) {
    visit_state_impl(*this, v);
  }
  template <class Visitor>
  void visit_state(Visitor&& v) const {
    visit_state_impl(*this, v);
  }

 private:
  // Runs before any member is sized, so a bad shape throws instead of
  // reaching Eigen with a negative size.
  static const GridShape& checked(const GridShape& shape) {
    detail::check_shape(shape, "StrideDivider");
    return shape;
  }

  template <class Self, class Visitor>
  static void visit_state_impl(Self& self, Visitor& v) {
    v("range_max", self.range_max_, StateRule::positive);
    v("emitted_records", self.emitted_records_, StateRule::count);
    v("rejected_samples", self.rejected_samples_, StateRule::count);
    v("discarded_phases", self.discarded_phases_, StateRule::count);
    v("bin", self.bin_, StateRule::phase_or_none);
    v("ticks", self.ticks_, StateRule::count);
    v("bin_whole", self.bin_whole_);
    v("last_phase", self.last_phase_, StateRule::unit);
    v("feature_sum", self.feature_sum_);
    v("range_sum", self.range_sum_, StateRule::non_negative);
    v("features", self.features_);
    v("ranges", self.ranges_, StateRule::unit);
    v("inputs", self.inputs_);
    v("completed_phase", self.completed_phase_, StateRule::phase_or_none);
  }

  bool reject(Status why) noexcept {
    ++rejected_samples_;
    last_status_ = why;
    return false;
  }

  bool is_normal_advance(Index bin, Scalar phase) const noexcept {
    if (shape_.phases == 1) return last_phase_ - phase > Scalar(0.5);
    return bin == (bin_ + 1) % shape_.phases;
  }

  void start_bin(Index bin, bool whole) noexcept {
    bin_ = bin;
    bin_whole_ = whole;
    ticks_ = 0;
    feature_sum_.setZero();
    range_sum_.setZero();
  }

  /// The phase's record r_j (Eq. 3.1): averages over its ticks, features
  /// shifted and scaled, ranges divided by their maxima and clamped to [0, 1].
  void publish() noexcept {
    const Scalar inv_ticks = Scalar(1) / static_cast<Scalar>(ticks_);
    features_ = (feature_sum_ * inv_ticks - offset_).cwiseProduct(inv_scale_);
    inputs_.tail(shape_.features) = features_;
    ranges_ = (range_sum_.array() * inv_ticks / range_max_.array()).max(Scalar(0)).min(Scalar(1));
    completed_phase_ = bin_;
    ++emitted_records_;
  }

  GridShape shape_;
  RangeScaling range_scaling_;
  Vector offset_;
  Vector inv_scale_;
  Vector range_max_;
  // The phase in progress.
  Vector feature_sum_;
  Vector range_sum_;
  Index bin_ = -1;
  Index ticks_ = 0;
  bool bin_whole_ = false;
  Scalar last_phase_ = 0;
  // The last published record.
  Vector features_;
  Vector ranges_;
  Vector inputs_;
  Index completed_phase_ = -1;
  Index emitted_records_ = 0;
  Index rejected_samples_ = 0;
  Index discarded_phases_ = 0;
  Status last_status_ = Status::ok;
};

}  // namespace hurdle
