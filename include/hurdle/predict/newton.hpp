// SPDX-License-Identifier: MIT
/// @file
/// Newton predictor: steps through a per-phase inverse Hessian (Eq. 3.16).
#pragma once

#include <cmath>
#include <limits>

#include "hurdle/detail/finite.hpp"
#include "hurdle/predict/detail/symmetric.hpp"
#include "hurdle/predict/detail/affine_grid.hpp"
#include "hurdle/params.hpp"
#include "hurdle/predict/concept.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Newton's method forward model, w_ij -= mu_ij H_j^-1 grad J_ij (Eq. 3.16).
///
/// A single sample's Hessian u u^T is singular, so H_j accumulates the
/// phase's inputs with forgetting, H_j <- lambda H_j + u u^T, and the
/// single-sample gradient is -d_ij u. All n_s cells of phase j share the
/// input u = [1, x_j], hence one H_j (and one P_j = H_j^-1) per phase:
/// the step of the whole phase is one rank-1 update W_j += (P_j u)(mu .* d)^T.
///
/// P_j is updated by Sherman-Morrison in its upper triangle only (symmetric
/// by construction) and regularised by a cycling rank-1 term so that H_j
/// stays near `regularization` I in directions the data leave unexcited.
/// With lambda = 1, mu = 1 and a large `initial_inverse`, the weights are
/// the least-squares solution of all inputs so far (it is then RLS).
/// eta = `max_rate` (1 in the dissertation). Models hurdle::Predictor.
class Newton {
 public:
  static constexpr const char* name = "Newton";

  struct Params {
    /// For inputs that repeat every stride a full step (mu = 1) removes the
    /// fraction 1 - lambda of an error, so 0.5 lets the rate schedule
    /// readapt within ~12 strides.
    Scalar forgetting = 0.5;
    Scalar initial_inverse = 1e3;
    /// Bounds P_j by about 1 / delta (detail::regulariser_size).
    Scalar regularization = 1e-3;
    Scalar max_rate = 1.0;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"forgetting", "lambda",
                  "weight of the previous Hessian: a memory of about 1 / (1 - lambda) strides, 1 = none forgotten", "",
                  Bounds::in(detail::kMinForgetting, 1)},
        p.forgetting);
      v(ParamInfo{"initial_inverse", "p0", "P_j at start, p0 I (H_j = I / p0)", "",
                  Bounds::above_up_to(0, detail::kMaxInverseScale)},
        p.initial_inverse);
      v(ParamInfo{"regularization", "delta", "the floor H_j is kept near under forgetting, delta I", "",
                  Bounds::in(0, detail::kMaxInverseScale)},
        p.regularization);
      v(ParamInfo{"max_rate", "eta", "the largest rate (the dissertation: 1)", "", Bounds::above(0)}, p.max_rate);
    }
  };

  Newton(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, name);
    detail::check_params(params, name);
    const Index n = shape.inputs();
    weights_ = Matrix::Zero(n, shape.cells());
    bound_ = detail::WeightBound(shape.phases);
    inverse_hessians_ = detail::stacked_identities(n, shape.phases, params.initial_inverse);
    inverse_bounds_ = Vector::Constant(shape.phases, params.initial_inverse);
    updates_ = Vector::Zero(shape.phases);
    regulariser_ = detail::regulariser_size(params.regularization, params.forgetting, n);
    gain_ = Vector::Zero(n);
    gain_input_ = Vector::Zero(n);
    work_ = Vector::Zero(n);
    column_ = Vector::Zero(n);
    step_ = Vector::Zero(shape.sensors);
  }

  /// H_j <- lambda H_j + u u^T (+ the cycling regulariser), on P_j = H_j^-1,
  /// in one pass over P_j's triangle.
  /// Also forms learn()'s step direction P_j u of the updated P_j from the
  /// pass's by-products, in O(n): Sherman-Morrison gives P' u = g / (lambda +
  /// u^T g) for the forgotten P' (g = P_old u), and the regulariser's
  /// P'' = P' - beta c c^T takes beta (c^T u) c off it.
  /// Returns non_finite, P_j unchanged, if the update would not be finite
  /// (detail::forget_add_regularise).
  [[nodiscard]] Status observe(Index j, ConstVectorView u) noexcept {
    if (const Status s = detail::check_phase_input(shape_, j, u.size()); s != Status::ok) return s;
    return observe_prechecked(j, u);
  }
  /// observe() for a caller that has checked j and u's size against the shape.
  [[nodiscard]] Status observe_prechecked(Index j, ConstVectorView u) noexcept {
    const Index n = shape_.inputs();
    auto p = inverse_hessians_.middleCols(j * n, n);
    const auto k = static_cast<Index>(updates_(j)) % n;
    const auto [denom, beta] = detail::forget_add_regularise(p, u, params_.forgetting, k, regulariser_, work_, column_,
                                                               inverse_bounds_(j));
    if (!(denom > 0)) return Status::non_finite;
    updates_(j) += 1.0;
    const Scalar inverse_denom = 1.0 / denom;
    const Scalar along_column = beta != 0.0 ? beta * column_.dot(u) : 0.0;
    gain_ = work_ * inverse_denom - along_column * column_;
    gain_max_ = detail::max_abs_or_inf(gain_);
    gain_input_ = u;
    gain_phase_ = j;
    observed_phase_ = j;
    return Status::ok;
  }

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

  /// W_j += (P_j u)(mu .* d)^T: the Newton step of every cell of phase j.
  /// P_j u comes from observe(j, u) when that was the last observe and saw
  /// the same u (the concept's call order); otherwise it is the product.
  /// Refused with bad_order unless observe(j, .) came after phase j's last
  /// learn: without the Hessian update the step P_j u d overshoots by
  /// ~u^T P_j u (10^3 u^T u at the start) and diverges. non_finite, nothing
  /// changed, if a term of the step would not be finite.
  [[nodiscard]] Status learn(Index j, ConstVectorView u, ConstVectorView d, ConstVectorView mu) noexcept {
    if (const Status s = detail::check_phase_input(shape_, j, u.size()); s != Status::ok) return s;
    HURDLE_REFUSE_IF(d.size() != shape_.sensors || mu.size() != shape_.sensors) return Status::bad_size;
    return learn_prechecked(j, u, d, mu);
  }
  /// learn() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status learn_prechecked(Index j, ConstVectorView u, ConstVectorView d,
                                       ConstVectorView mu) noexcept {
    if (observed_phase_ != j) return Status::bad_order;
    const Index n = shape_.inputs();
    if (j != gain_phase_ || gain_input_ != u) {
      detail::symmetric_product(inverse_hessians_.middleCols(j * n, n), u, gain_);
      gain_max_ = detail::max_abs_or_inf(gain_);
      gain_input_ = u;
      gain_phase_ = j;
    }
    // The step removes the fraction mu u^T P u / (lambda + u^T P u) < mu of
    // d, so rates are capped at detail::kMaxStepFraction (inactive for
    // mu <= eta = 1, the default); a huge max_rate or schedule scale diverged.
    const Scalar largest = detail::capped_rate_times_error(mu, d, detail::kMaxStepFraction, step_);
    if (!detail::outer_product_fits(gain_max_, largest) ||
        !bound_.take(weights_, shape_.sensors, j, gain_max_ * largest))
      return Status::non_finite;
    detail::affine_step(weights_, shape_.sensors, j, gain_, step_);
    observed_phase_ = -1;
    return Status::ok;
  }

  /// eta; 0 for j outside [0, n_p).
  Scalar max_rate(Index j) const noexcept { return detail::valid_phase(shape_, j) ? params_.max_rate : 0.0; }

  const Matrix& weights() const noexcept { return weights_; }
  const GridShape& shape() const noexcept { return shape_; }
  const Params& params() const noexcept { return params_; }

  /// P_j as a full symmetric matrix (allocates; for inspection, not the loop).
  Matrix inverse_hessian(Index j) const { return detail::full_block(inverse_hessians_, j); }

  template <class Visitor>
  void visit_state(Visitor& visit) {
    gain_phase_ = -1;  // a visitor may load new P_j: the kept P_j u would be stale
    observed_phase_ = -1;
    bound_.invalidate();
    inverse_bounds_.setConstant(std::numeric_limits<Scalar>::infinity());
    visit_members(*this, visit);
  }
  template <class Visitor>
  void visit_state(Visitor& visit) const {
    visit_members(*this, visit);
  }

 private:
  template <class Self, class Visitor>
  static void visit_members(Self& self, Visitor& visit) {
    visit("weights", self.weights_);
    visit("inverse_hessians", self.inverse_hessians_);
    visit("updates", self.updates_, StateRule::count);
  }

  GridShape shape_;
  Params params_;
  Matrix weights_;
  Matrix inverse_hessians_;  // (n_f + 1) x (n_f + 1) n_p, upper triangles used
  Vector updates_;           // Hessian updates per phase (a count, kept as Scalar)
  Scalar regulariser_ = 0;   // rho of the cycling regulariser
  Vector gain_, work_, step_;
  Vector column_;  // workspace: the regulariser's c = P e_k
  // gain_ = P_j u for j = gain_phase_ and u = gain_input_ (-1: nothing kept).
  Vector gain_input_;
  Index gain_phase_ = -1;
  Scalar gain_max_ = 0;        // max |gain_|, +inf if not finite
  Index observed_phase_ = -1;  // phase observed since its last learn (-1: none)
  detail::WeightBound bound_;  // derived from weights_, not visited
  Vector inverse_bounds_;      // per phase, >= max |P_j| (+inf: unknown); derived, not visited
};

static_assert(is_predictor_v<Newton>, "Newton must model hurdle::Predictor (see hurdle/predict/concept.hpp)");

}  // namespace hurdle
