// SPDX-License-Identifier: MIT
/// @file
/// The detection stage: forward model, rate schedule and novelty gain over the whole grid.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "hurdle/detail/finite.hpp"
#include "hurdle/detail/traits.hpp"
#include "hurdle/novelty/concept.hpp"
#include "hurdle/params.hpp"
#include "hurdle/predict/concept.hpp"
#include "hurdle/predict/rate_concept.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Which errors count as detections.
///
/// Sign convention: d = y - h (Eq. 3.2) with range values that grow with
/// distance (Table 4.2), so an obstacle, which brings the scanned surface
/// nearer, gives d < 0 and a negative output o. `nearer` keeps only those.
enum class Polarity { both, nearer };

/// Result of one phase update.
enum class DetectionStatus {
  ok,               ///< the phase was updated
  rejected_sample,  ///< a non-finite input, or a range outside [range_min, range_max]: nothing was changed
  bad_phase,        ///< phase index outside [0, n_p): nothing was changed
  bad_size,         ///< u not of size n_f + 1 or y not of size n_s: nothing was changed
  /// A layer refused the phase (Status::non_finite, bad_value or bad_order
  /// from a policy): the prediction error was not finite (nothing changed),
  /// or the predictor or rate schedule refused its update. The weights,
  /// gains, detections and per-cell records are unchanged; when the
  /// refusal came after observe() (the rate schedule or learn()), the
  /// predictor's input statistics (LMS calibration, Newton's P_j) and a
  /// schedule's error window may have taken the phase in.
  refused,
};

/// Composes a Predictor, a RateSchedule and a GainRule over the n_s x n_p
/// grid. Per completed phase j with input u = [1, x_j] and normalised
/// ranges y_j it computes, for the phase's n_s cells:
///   h = W_j^T u, d = y - h                      (Eqs. 3.2, 3.3)
///   mu from the schedule, one learning step      (Eqs. 3.10/3.16, 3.17-3.20)
///   o = (g d)_th with the gains before update    (Eq. 3.21)
///   gain update                                  (Eqs. 3.22, 3.23)
/// (a gain rule that reads the confidence is not updated during the
/// warm-up, when beta carries no information yet).
/// and keeps every quantity per cell for inspection. Allocates only in the
/// constructor.
template <class PredictorT, class RateT, class GainT>
class DetectionStage {
  static_assert(is_predictor_v<PredictorT>,
                "DetectionStage: the first argument must model hurdle::Predictor (read hurdle/predict/concept.hpp)");
  static_assert(is_rate_schedule_v<RateT>,
                "DetectionStage: the second argument must model hurdle::RateSchedule (read "
                "hurdle/predict/rate_concept.hpp)");
  static_assert(is_gain_rule_v<GainT>,
                "DetectionStage: the third argument must model hurdle::GainRule (read hurdle/novelty/concept.hpp)");
  static_assert(!gain_needs_confidence_v<GainT> || rate_has_confidence_v<RateT>,
                "DetectionStage: this gain rule reads the confidence beta, and this rate schedule has none "
                "(beta = 0: every gain decays to its minimum and no cell ever detects); use ConfidenceRate");

 public:
  using Predictor = PredictorT;
  using Rate = RateT;
  using Gain = GainT;

  struct Params {
    typename Predictor::Params predictor{};
    typename Rate::Params rate{};
    typename Gain::Params gain{};
    /// 0.15 lies above the Gaussian rule's zero crossing (1.18 sigma), so an
    /// error the gain does not punish cannot pass either.
    Scalar threshold = 0.15;
    Polarity polarity = Polarity::both;
    /// The dissertation's experience curve is ~0 for n < 30; detections
    /// from a blank model are noise.
    Index warmup_iterations = 0;
    /// update() refuses a range outside [range_min, range_max]: StrideDivider
    /// scales ranges to [0, 1], so readings in raw sensor units are caught
    /// instead of being learned from without ever giving a detection.
    Scalar range_min = 0;
    Scalar range_max = 1;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      const PolicyName predictor_name{Predictor::name};
      v(ParamInfo{"predictor", "", "the forward model", "", Bounds::any()}, predictor_name);
      detail::visit_nested(p.predictor, "predictor", v);
      const PolicyName rate_name{Rate::name};
      v(ParamInfo{"rate", "", "the learning-rate schedule", "", Bounds::any()}, rate_name);
      detail::visit_nested(p.rate, "rate", v);
      const PolicyName gain_name{Gain::name};
      v(ParamInfo{"gain", "", "the novelty gain rule", "", Bounds::any()}, gain_name);
      detail::visit_nested(p.gain, "gain", v);
      v(ParamInfo{"threshold", "th", "|g d| must exceed it to count as a detection (Eq. 3.21)", "normalised range",
                  Bounds::at_least(0)},
        p.threshold);
      v(ParamInfo{"polarity", "", "which errors count: both signs, or only nearer than expected", "",
                  Bounds::in(0, 1), "both|nearer"},
        p.polarity);
      v(ParamInfo{"warmup_iterations", "", "phase iterations before any detection is reported", "",
                  Bounds::at_least(0)},
        p.warmup_iterations);
      v(ParamInfo{"range_min", "", "smallest range y update() accepts", "normalised range", Bounds::any()},
        p.range_min);
      v(ParamInfo{"range_max", "", "largest range y update() accepts, > range_min", "normalised range",
                  Bounds::any()},
        p.range_max);
    }
  };

  DetectionStage(const GridShape& shape, const Params& params)
      : shape_(shape),
        params_(params),
        predictor_(shape, params.predictor),
        rate_(shape, params.rate),
        gain_(shape, params.gain) {
    detail::check_shape(shape, "DetectionStage");
    detail::check_own_params(params, "DetectionStage");
    detail::require(params.range_min < params.range_max, "DetectionStage", "range_max", "> range_min",
                    params.range_max);
    predictions_ = Vector::Zero(shape.cells());
    errors_ = Vector::Zero(shape.cells());
    rates_ = Vector::Zero(shape.cells());
    detections_ = Vector::Zero(shape.cells());
    iterations_ = Vector::Zero(shape.phases);
    h_ = Vector::Zero(shape.sensors);
    d_ = Vector::Zero(shape.sensors);
    mu_ = Vector::Zero(shape.sensors);
  }

  /// One completed phase. @param u [1, x_j], size n_f + 1; @param y the
  /// phase's normalised ranges, size n_s, each in [range_min, range_max]
  /// (by default [0, 1], StrideDivider's scaling). Checks j, both sizes and
  /// every value on each call; see DetectionStatus for what a refusal keeps.
  /// The prediction comes before observe(): h uses the weights only, and
  /// a non-finite error is then refused before any layer has changed.
  [[nodiscard]] HURDLE_FLATTEN DetectionStatus update(Index j, ConstVectorView u, ConstVectorView y) noexcept {
    HURDLE_REFUSE_IF(!detail::valid_phase(shape_, j)) return DetectionStatus::bad_phase;
    HURDLE_REFUSE_IF(u.size() != shape_.inputs() || y.size() != shape_.sensors) return DetectionStatus::bad_size;
    // Two vectorised reductions; a NaN propagates and fails the compare.
    if (!detail::all_finite(u) || !(y.template minCoeff<Eigen::PropagateNaN>() >= params_.range_min) ||
        !(y.template maxCoeff<Eigen::PropagateNaN>() <= params_.range_max))
      return DetectionStatus::rejected_sample;
    const Index ns = shape_.sensors;
    const Index first = j * ns;

    if (predict_phase(j, u) != Status::ok) return DetectionStatus::refused;
    d_ = y - h_;  // Eq. 3.2
    if (!detail::all_finite(d_)) return DetectionStatus::refused;
    if (observe_phase(j, u) != Status::ok) return DetectionStatus::refused;
    if (rate_phase(j, predictor_.max_rate(j)) != Status::ok) return DetectionStatus::refused;
    if (learn_phase(j, u) != Status::ok) return DetectionStatus::refused;

    // Plain copies: at 5-10 cells a segment assignment costs more in its
    // alignment prologue than in the copy.
    std::copy_n(h_.data(), ns, predictions_.data() + first);
    std::copy_n(d_.data(), ns, errors_.data() + first);
    std::copy_n(mu_.data(), ns, rates_.data() + first);
    const bool warm = iterations_(j) >= static_cast<Scalar>(params_.warmup_iterations);
    threshold(warm, gain_.gains().segment(first, ns), detections_.segment(first, ns));
    // A rule that reads beta waits out the warm-up: there beta ~ 0 by the
    // experience of Eq. 3.20 whatever the error, and F = -1/2 would drive
    // every gain to its floor (docs/departures.md). Cannot fail: j, the
    // sizes and d were checked above.
    if (warm || !gain_needs_confidence_v<Gain>) (void)gain_phase(j, rate_.confidence().segment(first, ns));
    iterations_(j) += 1.0;
    return DetectionStatus::ok;
  }

  /// The gait has changed: the rate schedule and the gain rule discount
  /// what they learned of the old gait's models (their optional
  /// gait_changed(); nothing for a layer without it). The models are kept.
  void gait_changed() noexcept {
    if constexpr (rate_has_gait_changed_v<Rate>) rate_.gait_changed();
    if constexpr (gain_has_gait_changed_v<Gain>) gain_.gait_changed();
  }

  const GridShape& shape() const noexcept { return shape_; }
  const Params& params() const noexcept { return params_; }
  /// Per cell (flat index GridShape::cell), as of the cell's last update:
  const Vector& predictions() const noexcept { return predictions_; }  ///< h
  const Vector& errors() const noexcept { return errors_; }            ///< d = y - h
  const Vector& rates() const noexcept { return rates_; }              ///< mu used
  const Vector& detections() const noexcept { return detections_; }    ///< o, signed
  const Vector& confidence() const noexcept { return rate_.confidence(); }  ///< beta
  const Vector& gains() const noexcept { return gain_.gains(); }            ///< g, after the update
  /// Updates of each phase so far.
  const Vector& iterations() const noexcept { return iterations_; }

  /// Phase j's n_s detections o; empty for a j outside [0, n_p).
  auto phase_detections(Index j) const noexcept {
    const bool valid = detail::valid_phase(shape_, j);
    return detections_.segment(valid ? j * shape_.sensors : 0, valid ? shape_.sensors : 0);
  }

  const Predictor& predictor() const noexcept { return predictor_; }
  const Rate& rate() const noexcept { return rate_; }
  const Gain& gain() const noexcept { return gain_; }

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

  // update() has checked j and u's size, and h_, d_, mu_ are the stage's own
  // n_s vectors: a layer with the _prechecked calls does not check them
  // again (it still checks the values).
  Status predict_phase(Index j, ConstVectorView u) noexcept {
    using detail::status_of;
    if constexpr (predictor_has_prechecked_calls_v<Predictor>)
      return status_of([&] { return predictor_.predict_prechecked(j, u, h_); });
    else
      return status_of([&] { return predictor_.predict(j, u, h_); });
  }
  Status observe_phase(Index j, ConstVectorView u) noexcept {
    using detail::status_of;
    if constexpr (predictor_has_prechecked_calls_v<Predictor>)
      return status_of([&] { return predictor_.observe_prechecked(j, u); });
    else
      return status_of([&] { return predictor_.observe(j, u); });
  }
  Status learn_phase(Index j, ConstVectorView u) noexcept {
    using detail::status_of;
    if constexpr (predictor_has_prechecked_calls_v<Predictor>)
      return status_of([&] { return predictor_.learn_prechecked(j, u, d_, mu_); });
    else
      return status_of([&] { return predictor_.learn(j, u, d_, mu_); });
  }
  Status rate_phase(Index j, Scalar eta) noexcept {
    using detail::status_of;
    if constexpr (rate_has_prechecked_update_v<Rate>)
      return status_of([&] { return rate_.update_prechecked(j, d_, eta, mu_); });
    else
      return status_of([&] { return rate_.update(j, d_, eta, mu_); });
  }
  Status gain_phase(Index j, ConstVectorView beta) noexcept {
    using detail::status_of;
    if constexpr (gain_has_prechecked_update_v<Gain>)
      return status_of([&] { return gain_.update_prechecked(j, d_, beta); });
    else
      return status_of([&] { return gain_.update(j, d_, beta); });
  }

  /// o = g d where |g d| > th (and g d < 0 under Polarity::nearer) once the
  /// phase is warm, else 0 (Eq. 3.21), from the gains before this
  /// iteration's update; g d saturates at +-DBL_MAX, so a huge gain times an
  /// error puts no infinity into the detections.
  void threshold(bool warm, ConstVectorView g, VectorView o) const noexcept {
    if (!warm) {
      o.setZero();
      return;
    }
    const auto scaled = (g.array() * d_.array()).max(-kLargest).min(kLargest);
    const Scalar th = params_.threshold;
    if (params_.polarity == Polarity::both) {
      o.array() = (scaled.abs() > th).select(scaled, 0.0);
    } else {
      o.array() = (scaled < -th).select(scaled, 0.0);
    }
  }

  template <class Self, class Visitor>
  static void visit_members(Self& self, Visitor& visit) {
    detail::visit_state_of(self.predictor_, "predictor", visit);
    detail::visit_state_of(self.rate_, "rate", visit);
    detail::visit_state_of(self.gain_, "gain", visit);
    visit("predictions", self.predictions_);
    visit("errors", self.errors_);
    visit("rates", self.rates_, StateRule::non_negative);
    visit("detections", self.detections_);
    visit("iterations", self.iterations_, StateRule::count);
  }

  GridShape shape_;
  Params params_;
  Predictor predictor_;
  Rate rate_;
  Gain gain_;
  Vector predictions_, errors_, rates_, detections_;
  Vector iterations_;
  Vector h_, d_, mu_;  // workspace: the phase's h, d and mu until every layer has taken them
};

}  // namespace hurdle
