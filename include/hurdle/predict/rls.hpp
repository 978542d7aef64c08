// SPDX-License-Identifier: MIT
/// @file
/// RLS predictor whose forgetting factor follows the rate schedule (beyond the dissertation).
#pragma once

#include <algorithm>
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

/// Recursive least squares with a variable forgetting factor.
///
/// The step is the exact RLS one, W_j += k d^T with k = P_j u / (lambda_j +
/// u^T P_j u). The rate schedule does not scale the step; it sets the
/// memory: lambda_j = 1 - (1 - min_forgetting) * mean_i(mu_ij) / eta, so a
/// confident phase (mu ~ 0) remembers everything and absorbs no obstacle,
/// while a phase with a persistent error (mu ~ eta) forgets in about
/// 1 / (1 - min_forgetting) strides and readapts. One P_j per phase, kept in
/// its upper triangle and regularised as in Newton. eta = 1.
/// Models hurdle::Predictor.
class Rls {
 public:
  static constexpr const char* name = "Rls";

  struct Params {
    Scalar min_forgetting = 0.8;
    Scalar initial_inverse = 1e3;
    Scalar regularization = 1e-3;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"min_forgetting", "", "the forgetting factor when the schedule asks for the full rate", "",
                  Bounds::in(detail::kMinForgetting, 1)},
        p.min_forgetting);
      v(ParamInfo{"initial_inverse", "p0", "P_j at start, p0 I", "", Bounds::above_up_to(0, detail::kMaxInverseScale)},
        p.initial_inverse);
      v(ParamInfo{"regularization", "delta", "the floor H_j is kept near under forgetting, delta I", "",
                  Bounds::in(0, detail::kMaxInverseScale)},
        p.regularization);
    }
  };

  Rls(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, name);
    detail::check_params(params, name);
    const Index n = shape.inputs();
    weights_ = Matrix::Zero(n, shape.cells());
    bound_ = detail::WeightBound(shape.phases);
    inverse_hessians_ = detail::stacked_identities(n, shape.phases, params.initial_inverse);
    inverse_bounds_ = Vector::Constant(shape.phases, params.initial_inverse);
    updates_ = Vector::Zero(shape.phases);
    forgetting_ = Vector::Ones(shape.phases);
    gain_ = Vector::Zero(n);
    column_ = Vector::Zero(n);
  }

  /// Nothing: RLS's forgetting depends on this iteration's rates, so the
  /// inverse update happens in learn(). Checks j and u's size only.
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

  /// bad_value for a non-finite d or mu; non_finite, nothing changed, if the
  /// update of P_j or W_j would not be finite.
  [[nodiscard]] Status learn(Index j, ConstVectorView u, ConstVectorView d, ConstVectorView mu) noexcept {
    if (const Status s = detail::check_phase_input(shape_, j, u.size()); s != Status::ok) return s;
    HURDLE_REFUSE_IF(d.size() != shape_.sensors || mu.size() != shape_.sensors) return Status::bad_size;
    return learn_prechecked(j, u, d, mu);
  }
  /// learn() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status learn_prechecked(Index j, ConstVectorView u, ConstVectorView d,
                                       ConstVectorView mu) noexcept {
    const Scalar dmax = detail::max_abs_or_inf(d);
    if (!(dmax <= std::numeric_limits<Scalar>::max()) || !detail::all_finite(mu)) return Status::bad_value;
    const Index n = shape_.inputs();
    const Scalar demand = std::clamp(mu.mean(), 0.0, 1.0);
    const Scalar lambda = 1.0 - (1.0 - params_.min_forgetting) * demand;
    auto p = inverse_hessians_.middleCols(j * n, n);
    const Scalar rho = detail::regulariser_size(params_.regularization, lambda, n);
    const auto k = static_cast<Index>(updates_(j)) % n;
    // Forgetting update and regulariser in one pass; gain_ = P_old u. The
    // gain times max|d| is checked with it, so a refusal changes nothing.
    const Scalar room = bound_.room(weights_, shape_.sensors, j);
    const Scalar denom =
        detail::forget_add_regularise(p, u, lambda, k, rho, gain_, column_, inverse_bounds_(j), dmax, room).first;
    if (!(denom > 0)) return Status::non_finite;
    forgetting_(j) = lambda;
    gain_ /= denom;  // k = P_old u / (lambda + u^T P_old u), the P_new u of the update before the regulariser
    (void)bound_.take(weights_, shape_.sensors, j, detail::max_abs_or_inf(gain_) * dmax);
    detail::affine_step(weights_, shape_.sensors, j, gain_, d);
    updates_(j) += 1.0;
    return Status::ok;
  }

  /// 1; 0 for j outside [0, n_p).
  Scalar max_rate(Index j) const noexcept { return detail::valid_phase(shape_, j) ? 1.0 : 0.0; }

  const Matrix& weights() const noexcept { return weights_; }
  const GridShape& shape() const noexcept { return shape_; }
  const Params& params() const noexcept { return params_; }
  /// lambda_j used by phase j's last update.
  const Vector& forgetting() const noexcept { return forgetting_; }

  Matrix inverse_hessian(Index j) const { return detail::full_block(inverse_hessians_, j); }

  template <class Visitor>
  void visit_state(Visitor& visit) {
    bound_.invalidate();  // a visitor may load new weights and P_j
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
    visit("forgetting", self.forgetting_, StateRule::unit);
  }

  GridShape shape_;
  Params params_;
  Matrix weights_;
  Matrix inverse_hessians_;
  Vector updates_;
  Vector forgetting_;
  Vector gain_;
  Vector column_;  // workspace: the regulariser's c = P e_k
  detail::WeightBound bound_;  // derived from weights_, not visited
  Vector inverse_bounds_;      // per phase, >= max |P_j| (+inf: unknown); derived, not visited
};

static_assert(is_predictor_v<Rls>, "Rls must model hurdle::Predictor (see hurdle/predict/concept.hpp)");

}  // namespace hurdle
