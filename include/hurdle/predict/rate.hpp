// SPDX-License-Identifier: MIT
/// @file
/// Learning-rate schedules: constant, and the confidence schedule of Eqs. 3.17-3.20.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "hurdle/detail/finite.hpp"
#include "hurdle/params.hpp"
#include "hurdle/predict/rate_concept.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Experience after n learning iterations, the Gompertz curve of Eq. 3.20:
/// epsilon(n) = exp(-0.1 exp(-(n / 5 - 10))). About 0 for n < 30, 0.905 at
/// n = 50, tending to 1.
/// @param n iterations (strides) so far, >= 0
inline Scalar experience(Scalar n) noexcept {
  // The formula rounds to exactly 1 from n = 226 on (it decreases in n);
  // past n ~ 3590 its inner exp underflows and libm takes a slow path,
  // about 6x the cost of a normal call.
  if (n >= 400.0) return 1.0;
  return std::exp(-0.1 * std::exp(-(n / 5.0 - 10.0)));
}

/// mu = scale * eta for every cell, every iteration. Models hurdle::RateSchedule.
class ConstantRate {
 public:
  static constexpr const char* name = "ConstantRate";
  /// confidence() is always 0 (rate_concept.hpp).
  static constexpr bool has_confidence = false;

  struct Params {
    Scalar scale = 1.0;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"scale", "", "mu / eta (Newton's mu = 0.5 of Fig. 5.9 is 0.5 with eta = 1)", "", Bounds::above(0)},
        p.scale);
    }
  };

  ConstantRate(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, name);
    detail::check_params(params, name);
    confidence_ = Vector::Zero(shape.cells());
  }

  /// bad_phase / bad_size / bad_value (eta not finite and >= 0, or scale eta
  /// not finite), writing nothing.
  [[nodiscard]] Status update(Index j, ConstVectorView d, Scalar eta, VectorView mu) noexcept {
    if (!detail::valid_phase(shape_, j)) return Status::bad_phase;
    if (d.size() != shape_.sensors || mu.size() != shape_.sensors) return Status::bad_size;
    return update_prechecked(j, d, eta, mu);
  }
  /// update() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status update_prechecked(Index, ConstVectorView, Scalar eta, VectorView mu) noexcept {
    const Scalar rate = params_.scale * eta;
    if (!(eta >= 0) || !std::isfinite(rate)) return Status::bad_value;
    mu.setConstant(rate);
    return Status::ok;
  }

  /// Always 0: this schedule has no confidence.
  const Vector& confidence() const noexcept { return confidence_; }
  const Params& params() const noexcept { return params_; }

  template <class Visitor>
  void visit_state(Visitor&) const noexcept {}

 private:
  GridShape shape_;
  Params params_;
  Vector confidence_;
};

/// The confidence schedule: mu_ij = eta_j (1 - beta_ij) (Eq. 3.17), with
/// beta_ij <- alpha1 (1 - e_ij)^2 beta_ij + alpha2 epsilon(n) (Eq. 3.18, the
/// update beta += delta_beta written out), e_ij the mean absolute error of
/// the cell's last N iterations clamped to [0, 1] (Eq. 3.19), epsilon the
/// experience of Eq. 3.20 and beta starting at 0.
///
/// mu is computed from the confidence *before* this iteration's error is
/// taken in, so an obstacle spike cannot raise the rate of the very step
/// that would absorb it. Models hurdle::RateSchedule.
class ConfidenceRate {
 public:
  static constexpr const char* name = "ConfidenceRate";

  struct Params {
    /// The dissertation gives no value; 0.8 puts the steady confidence at
    /// 0.93 for a 1 % error and 0.57 for a 10 % one (beta* = alpha2 / (1 -
    /// alpha1 (1 - e)^2)).
    Scalar alpha1 = 0.8;
    Scalar alpha2 = 0.2;
    /// The dissertation gives no value; 5 lets e see a gait change within a
    /// few strides (readapting in 10 strides on tests/test_detection.cpp's
    /// signal, 12 with N = 10) while one obstacle spike moves e by only 1/5
    /// of its size.
    Index window = 5;
    /// The share of beta kept when the gait changes (gait_changed()): 0
    /// restarts every cell's confidence, so mu = eta at once (docs/departures.md);
    /// 1 is the dissertation, whose beta only follows the errors.
    Scalar kept_at_gait_change = 0.0;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"alpha1", "alpha_1", "weight of the performance term of Eq. 3.18; alpha1 + alpha2 = 1", "",
                  Bounds::in(0, 1)},
        p.alpha1);
      v(ParamInfo{"alpha2", "alpha_2", "weight of the experience term of Eq. 3.18", "", Bounds::in(0, 1)}, p.alpha2);
      v(ParamInfo{"window", "N", "iterations averaged into e (Eq. 3.19)", "", Bounds::at_least(1)}, p.window);
      v(ParamInfo{"kept_at_gait_change", "", "share of beta kept when the gait changes (1: the dissertation)", "",
                  Bounds::in(0, 1)},
        p.kept_at_gait_change);
    }
  };

  ConfidenceRate(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, name);
    detail::check_params(params, name);
    detail::require(std::abs(params.alpha1 + params.alpha2 - 1.0) <= 1e-12, "ConfidenceRate", "alpha1 + alpha2",
                    "1", params.alpha1 + params.alpha2);
    confidence_ = Vector::Zero(shape.cells());
    recent_errors_ = Matrix::Zero(shape.cells(), params.window);
    mean_error_ = Vector::Zero(shape.cells());
    iterations_ = Vector::Zero(shape.phases);
    experience_ = Vector(kExperienceTable);
    for (Index n = 0; n < kExperienceTable; ++n) experience_(n) = experience(static_cast<Scalar>(n));
  }

  /// bad_phase / bad_size, or bad_value for an eta not finite and >= 0,
  /// changing nothing. A non-finite error counts as the largest, e = 1.
  [[nodiscard]] Status update(Index j, ConstVectorView d, Scalar eta, VectorView mu) noexcept {
    HURDLE_REFUSE_IF(!detail::valid_phase(shape_, j)) return Status::bad_phase;
    HURDLE_REFUSE_IF(d.size() != shape_.sensors || mu.size() != shape_.sensors) return Status::bad_size;
    return update_prechecked(j, d, eta, mu);
  }
  /// update() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status update_prechecked(Index j, ConstVectorView d, Scalar eta, VectorView mu) noexcept {
    HURDLE_REFUSE_IF(!(eta >= 0 && eta <= std::numeric_limits<Scalar>::max())) return Status::bad_value;
    const Index ns = shape_.sensors;
    const Index first = j * ns;
    const auto n = static_cast<Index>(iterations_(j));
    const Index filled = std::min(n + 1, params_.window);
    auto beta = confidence_.segment(first, ns).array();
    auto e = mean_error_.segment(first, ns).array();
    // Each cell's window of |d| is a row of the ring (cells x N), the
    // column being the iteration mod N.
    auto ring = recent_errors_.middleRows(first, ns);
    // Eq. 3.17, from the confidence before this iteration's error.
    mu.array() = eta * (1.0 - beta);
    // Eq. 3.19. A non-finite error enters the window as DBL_MAX, the
    // largest error (e = 1), so the window stays finite.
    ring.col(n % params_.window) = detail::min_or(d.array().abs(), kLargest);
    e = (ring.leftCols(filled).rowwise().sum().array() / static_cast<Scalar>(filled)).min(1.0);
    iterations_(j) += 1.0;
    // Eq. 3.18, with the experience of Eq. 3.20.
    beta = params_.alpha1 * (1.0 - e).square() * beta + params_.alpha2 * experience_at(iterations_(j));
    return Status::ok;
  }

  /// The gait has changed: every cell's model was learned on the old one, so
  /// beta <- kept_at_gait_change beta, and Eq. 3.18 rebuilds it from the new
  /// gait's errors. The error window and the experience are kept.
  void gait_changed() noexcept { confidence_ *= params_.kept_at_gait_change; }

  /// beta per cell, in [0, 1].
  const Vector& confidence() const noexcept { return confidence_; }
  /// e per cell, the windowed mean absolute error of Eq. 3.19.
  const Vector& mean_error() const noexcept { return mean_error_; }
  /// n per phase, learning iterations so far.
  const Vector& iterations() const noexcept { return iterations_; }
  const Params& params() const noexcept { return params_; }

  /// The fixed point of beta for a constant e and experience eps:
  /// beta* = alpha2 eps / (1 - alpha1 (1 - e)^2).
  Scalar steady_confidence(Scalar e, Scalar eps = 1.0) const noexcept {
    const Scalar keep = params_.alpha1 * (1.0 - e) * (1.0 - e);
    return keep < 1.0 ? params_.alpha2 * eps / (1.0 - keep) : 1.0;
  }

  template <class Visitor>
  void visit_state(Visitor& visit) {
    visit_members(*this, visit);
  }
  template <class Visitor>
  void visit_state(Visitor& visit) const {
    visit_members(*this, visit);
  }

 private:
  static constexpr Scalar kLargest = std::numeric_limits<Scalar>::max();
  /// experience(n) is tabled for the counts below this (it is 1 from 400 on).
  static constexpr Index kExperienceTable = 400;

  /// experience(n) from the table filled by the constructor with the same
  /// function: two libm exps (cold, once per phase) become one load.
  Scalar experience_at(Scalar n) const noexcept {
    if (n >= 0.0 && n < static_cast<Scalar>(kExperienceTable)) {
      const auto k = static_cast<Index>(n);
      if (static_cast<Scalar>(k) == n) return experience_(k);
    }
    return experience(n);
  }

  template <class Self, class Visitor>
  static void visit_members(Self& self, Visitor& visit) {
    visit("confidence", self.confidence_, StateRule::unit);
    visit("recent_errors", self.recent_errors_, StateRule::non_negative);
    visit("mean_error", self.mean_error_, StateRule::unit);
    visit("iterations", self.iterations_, StateRule::count);
  }

  GridShape shape_;
  Params params_;
  Vector confidence_;     // beta per cell
  Matrix recent_errors_;  // cells x N ring of |d|, column = iteration mod N
  Vector mean_error_;     // e per cell
  Vector iterations_;     // n per phase (a count, kept as Scalar)
  Vector experience_;     // experience(n) for n in [0, kExperienceTable)
};

static_assert(is_rate_schedule_v<ConstantRate>, "ConstantRate must model hurdle::RateSchedule");
static_assert(is_rate_schedule_v<ConfidenceRate>, "ConfidenceRate must model hurdle::RateSchedule");

}  // namespace hurdle
