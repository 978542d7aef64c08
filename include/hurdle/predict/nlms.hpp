// SPDX-License-Identifier: MIT
/// @file
/// Normalised LMS predictor: the LMS step scaled by 1 / ||u||^2 (beyond the dissertation).
#pragma once

#include <algorithm>

#include <cmath>

#include "hurdle/predict/detail/affine_grid.hpp"
#include "hurdle/params.hpp"
#include "hurdle/predict/concept.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Normalised least-mean-squares forward model:
/// w_ij += mu_ij d_ij u / (epsilon + ||u||^2).
///
/// The step removes the fraction mu ||u||^2 / (epsilon + ||u||^2) ~ mu of the
/// error at the current input, whatever the scale of the features, so
/// eta = `step` is a plain fraction in (0, 2) and needs no calibration.
/// Models hurdle::Predictor.
class Nlms {
 public:
  static constexpr const char* name = "Nlms";

  struct Params {
    Scalar step = 0.5;
    Scalar epsilon = 1e-6;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"step", "eta", "the largest fraction of an error one step removes", "", Bounds::between(0, 2)},
        p.step);
      v(ParamInfo{"epsilon", "", "keeps the step finite for u ~ 0, in units of ||u||^2", "", Bounds::above(0)},
        p.epsilon);
    }
  };

  Nlms(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, name);
    detail::check_params(params, name);
    weights_ = Matrix::Zero(shape.inputs(), shape.cells());
    bound_ = detail::WeightBound(shape.phases);
    step_ = Vector::Zero(shape.sensors);
  }

  /// Keeps nothing; checks j and u's size only.
  [[nodiscard]] Status observe(Index j, ConstVectorView u) noexcept {
    return detail::check_phase_input(shape_, j, u.size());
  }
  /// observe() for a caller that has checked j and u's size against the shape.
  [[nodiscard]] Status observe_prechecked(Index, ConstVectorView) noexcept { return Status::ok; }

  [[nodiscard]] Status predict(Index j, ConstVectorView u, VectorView h) const noexcept {
    if (const Status s = detail::check_phase_input(shape_, j, u.size()); s != Status::ok) return s;
    HURDLE_REFUSE_IF(h.size() != shape_.sensors) return Status::bad_size;
    return predict_prechecked(j, u, h);
  }
  /// predict() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status predict_prechecked(Index j, ConstVectorView u, VectorView h) const noexcept {
    detail::affine_predict(weights_, shape_.sensors, j, u, h);
    return Status::ok;
  }

  /// Returns non_finite, changing nothing, if a term of the step would not be finite.
  [[nodiscard]] Status learn(Index j, ConstVectorView u, ConstVectorView d, ConstVectorView mu) noexcept {
    if (const Status s = detail::check_phase_input(shape_, j, u.size()); s != Status::ok) return s;
    HURDLE_REFUSE_IF(d.size() != shape_.sensors || mu.size() != shape_.sensors) return Status::bad_size;
    return learn_prechecked(j, u, d, mu);
  }
  /// learn() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status learn_prechecked(Index j, ConstVectorView u, ConstVectorView d,
                                       ConstVectorView mu) noexcept {
    const Scalar q = u.squaredNorm();
    const Scalar denom = params_.epsilon + q;
    // mu capped (a ConstantRate scale can push it past step): the fraction
    // of d removed, mu ||u||^2 / (epsilon + ||u||^2) < mu, stays below 1.5.
    const Scalar largest = detail::capped_rate_times_error(mu, d, detail::kMaxStepFraction, step_, 1.0 / denom);
    // |u_k| <= ||u|| <= max(||u||^2, 1): no max over u needed.
    if (!detail::outer_product_fits(std::max(q, 1.0), largest) ||
        !bound_.take(weights_, shape_.sensors, j, std::max(q, 1.0) * largest))
      return Status::non_finite;
    detail::affine_step(weights_, shape_.sensors, j, u, step_);
    return Status::ok;
  }

  /// eta; 0 for j outside [0, n_p).
  Scalar max_rate(Index j) const noexcept { return detail::valid_phase(shape_, j) ? params_.step : 0.0; }

  const Matrix& weights() const noexcept { return weights_; }
  const GridShape& shape() const noexcept { return shape_; }
  const Params& params() const noexcept { return params_; }

  template <class Visitor>
  void visit_state(Visitor& visit) {
    bound_.invalidate();  // a visitor may load new weights
    visit("weights", weights_);
  }
  template <class Visitor>
  void visit_state(Visitor& visit) const {
    visit("weights", weights_);
  }

 private:
  GridShape shape_;
  Params params_;
  Matrix weights_;
  Vector step_;
  detail::WeightBound bound_;  // derived from weights_, not visited
};

static_assert(is_predictor_v<Nlms>, "Nlms must model hurdle::Predictor (see hurdle/predict/concept.hpp)");

}  // namespace hurdle
