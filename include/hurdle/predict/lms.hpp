// SPDX-License-Identifier: MIT
/// @file
/// LMS predictor: stochastic steepest descent per cell (Eq. 3.10).
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "hurdle/predict/detail/power_iteration.hpp"
#include "hurdle/predict/detail/affine_grid.hpp"
#include "hurdle/params.hpp"
#include "hurdle/predict/concept.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Least-mean-squares forward model: w_ij += mu_ij d_ij [1, x_j] (Eq. 3.10).
///
/// The largest rate of phase j is the static rate of Eq. 5.1,
/// eta_j = 1 / (rate_divisor * lambda_max(R_j)), with R_j = E[u u^T] the
/// correlation matrix (Eq. 3.12) of the first `calibration_samples` inputs
/// of that phase. Until those are in, eta_j uses the inputs seen so far, so
/// learning starts at the first stride. Models hurdle::Predictor.
///
/// On the rate: eta ||u||^2 is the fraction of an error that one step
/// removes at input u, and it is about 1 / rate_divisor for inputs like the
/// calibration ones; see `Params::rate_divisor`.
class Lms {
 public:
  static constexpr const char* name = "Lms";

  struct Params {
    /// The default, 1.25, is not Eq. 5.1's 100: with 100 a step removes at
    /// most ~1 % of an error, so the model can neither absorb a spike
    /// (Fig. 5.5) nor readapt within 12 strides (Fig. 5.12), both of which
    /// the dissertation shows; 1.25 reproduces that behaviour
    /// (tests/test_detection.cpp) and stays inside Eq. 3.11 (docs/equations.md).
    Scalar rate_divisor = 1.25;
    Index calibration_samples = 10;
    Scalar fixed_rate = 0.0;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      // Below 1e-6, eta = 1 / (kappa lambda_max) can overflow; kappa < 1 breaks Eq. 3.11.
      v(ParamInfo{"rate_divisor", "kappa", "eta_j = 1 / (kappa lambda_max(R_j)); 100 is Eq. 5.1, 1000 Eq. 5.2", "",
                  Bounds::at_least(1e-6)},
        p.rate_divisor);
      v(ParamInfo{"calibration_samples", "", "inputs per phase whose correlation matrix sets eta_j (Eq. 5.1: 10)", "",
                  Bounds::at_least(1)},
        p.calibration_samples);
      v(ParamInfo{"fixed_rate", "", "if > 0, eta_j of every phase, without calibration", "", Bounds::at_least(0)},
        p.fixed_rate);
    }
  };

  Lms(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, name);
    detail::check_params(params, name);
    const Index n = shape.inputs();
    weights_ = Matrix::Zero(n, shape.cells());
    bound_ = detail::WeightBound(shape.phases);
    correlation_ = Matrix::Zero(n, n * shape.phases);
    calibrated_ = Vector::Zero(shape.phases);
    eta_ = Vector::Constant(shape.phases, params.fixed_rate);
    step_ = Vector::Zero(shape.sensors);
    work_a_ = Vector::Zero(n);
    work_b_ = Vector::Zero(n);
  }

  /// Takes u into phase j's rate calibration while it lasts (Eqs. 3.12, 5.1).
  /// bad_phase / bad_size as the concept says; non_finite, changing nothing,
  /// for a u whose u u^T would overflow the correlation sum.
  [[nodiscard]] Status observe(Index j, ConstVectorView u) noexcept {
    if (const Status s = detail::check_phase_input(shape_, j, u.size()); s != Status::ok) return s;
    return observe_prechecked(j, u);
  }
  /// observe() for a caller that has checked j and u's size against the shape.
  [[nodiscard]] Status observe_prechecked(Index j, ConstVectorView u) noexcept {
    if (params_.fixed_rate > 0.0 || calibrated_(j) >= static_cast<Scalar>(params_.calibration_samples))
      return Status::ok;
    // Each entry of the sum is at most calibration_samples * ||u||^2.
    const Scalar q = u.squaredNorm();
    if (!(q <= std::numeric_limits<Scalar>::max() / static_cast<Scalar>(params_.calibration_samples)))
      return Status::non_finite;
    const Index n = shape_.inputs();
    auto r = correlation_.middleCols(j * n, n);
    r.noalias() += u * u.transpose();
    calibrated_(j) += 1.0;
    const Scalar lambda_max = detail::largest_eigenvalue(r, work_a_, work_b_) / calibrated_(j);
    eta_(j) = lambda_max > 0.0 ? 1.0 / (params_.rate_divisor * lambda_max) : 0.0;
    return Status::ok;
  }

  /// h = W_j^T u, the expectations of phase j's n_s cells (Eq. 3.3).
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

  /// One LMS iteration for phase j's cells: W_j += u (mu .* d)^T (Eq. 3.10),
  /// each rate capped at 1.5 / ||u||^2, inside the range (0, 2) where a step
  /// shrinks the error at the current input. eta_j is sized on the
  /// calibration inputs; a phase calibrated on small or constant features
  /// and then fed larger ones would otherwise step with mu ||u||^2 > 2 and
  /// diverge until the weights overflow. Inputs like the
  /// calibration ones have eta ||u||^2 ~ 1 / rate_divisor (0.8 by default;
  /// the ODE example's walks reach 1.03), where the cap is inactive.
  /// Returns non_finite, changing nothing, if a term u_k mu_i d_i would not be finite.
  [[nodiscard]] Status learn(Index j, ConstVectorView u, ConstVectorView d, ConstVectorView mu) noexcept {
    if (const Status s = detail::check_phase_input(shape_, j, u.size()); s != Status::ok) return s;
    HURDLE_REFUSE_IF(d.size() != shape_.sensors || mu.size() != shape_.sensors) return Status::bad_size;
    return learn_prechecked(j, u, d, mu);
  }
  /// learn() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status learn_prechecked(Index j, ConstVectorView u, ConstVectorView d,
                                       ConstVectorView mu) noexcept {
    const Scalar q = u.squaredNorm();
    const Scalar cap = detail::kMaxStepFraction / q;  // u(0) = 1, so ||u|| >= 1
    const Scalar largest = detail::capped_rate_times_error(mu, d, cap, step_);
    // |u_k| <= ||u|| <= max(||u||^2, 1): no max over u needed.
    const Scalar term = std::max(q, 1.0) * largest;
    if (!detail::outer_product_fits(std::max(q, 1.0), largest) || !bound_.take(weights_, shape_.sensors, j, term))
      return Status::non_finite;
    detail::affine_step(weights_, shape_.sensors, j, u, step_);
    return Status::ok;
  }

  /// eta_j, the static rate of Eq. 5.1 (or `fixed_rate`); 0 for j outside [0, n_p).
  Scalar max_rate(Index j) const noexcept { return detail::valid_phase(shape_, j) ? eta_(j) : 0.0; }

  const Matrix& weights() const noexcept { return weights_; }
  const GridShape& shape() const noexcept { return shape_; }
  const Params& params() const noexcept { return params_; }

  template <class Visitor>
  void visit_state(Visitor& visit) {
    bound_.invalidate();  // a visitor may load new weights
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
    visit("correlation", self.correlation_);
    visit("calibrated", self.calibrated_, StateRule::count);
    visit("eta", self.eta_, StateRule::non_negative);
  }

  GridShape shape_;
  Params params_;
  Matrix weights_;      // (n_f + 1) x cells, column block j = phase j
  Matrix correlation_;  // (n_f + 1) x (n_f + 1) n_p: sum of u u^T per phase while calibrating
  Vector calibrated_;   // inputs taken into each phase's calibration (a count, kept as Scalar)
  Vector eta_;          // eta_j per phase
  Vector step_;         // workspace: mu .* d
  Vector work_a_, work_b_;
  detail::WeightBound bound_;  // derived from weights_, not visited
};

static_assert(is_predictor_v<Lms>, "Lms must model hurdle::Predictor (see hurdle/predict/concept.hpp)");

}  // namespace hurdle
