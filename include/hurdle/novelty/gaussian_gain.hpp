// SPDX-License-Identifier: MIT
/// @file
/// Gaussian gain rule: F = -1/2 + exp(-(d - mu)^2 / (2 sigma^2)) (Eq. 3.23).
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "hurdle/detail/finite.hpp"
#include "hurdle/novelty/concept.hpp"
#include "hurdle/novelty/gain_params.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Gain factor driven by the size of each error: a cell whose error is near
/// mu gains reputation (F -> +1/2), one with a large error loses it at once
/// (F -> -1/2). It reacts within one iteration, which is what suppresses
/// the burst of errors after a gait change. Models hurdle::GainRule.
class GaussianGain {
 public:
  static constexpr const char* name = "GaussianGain";

  struct Params {
    GainBounds bounds;
    Scalar mean = 0.0;
    Scalar sigma = 0.1;
    /// The F of the one Eq. 3.22 step every cell takes when the gait
    /// changes (gait_changed()): -1/2, the F of an error far from mu, treats
    /// the change as a surprise in every cell before its errors arrive; 0
    /// is the dissertation, which has no such step (docs/departures.md).
    Scalar factor_at_gait_change = -0.5;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      detail::visit_nested(p.bounds, "bounds", v);
      v(ParamInfo{"mean", "mu", "the error the Gaussian favours (Eq. 3.23)", "normalised range", Bounds::any()},
        p.mean);
      v(ParamInfo{"sigma", "sigma", "the Gaussian's width (Eq. 3.23)", "normalised range", Bounds::above(0)}, p.sigma);
      v(ParamInfo{"factor_at_gait_change", "F", "F of the Eq. 3.22 step taken when the gait changes (0: none)", "",
                  Bounds::in(-0.5, 0.5)},
        p.factor_at_gait_change);
    }
  };

  GaussianGain(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, name);
    detail::check_params(params, name);
    detail::check_gain_bounds(params.bounds, name);
    gains_ = Vector::Constant(shape.cells(), params.bounds.initial_gain);
  }

  /// Below this exponent, e^x < 2^-55 and -1/2 + e^x rounds to -1/2 exactly,
  /// as it does for every smaller x: the floor changes no F, and a NaN
  /// error (a NaN exponent) lands on it.
  static constexpr Scalar kExponentFloor = -40.0;

  /// Above this exponent e^x > 1/2 (e^-0.6931 = 0.50002), so F > 0: a
  /// cell already at gf_max stays there, whatever the exact F.
  static constexpr Scalar kPositiveFactor = -0.6931;

  /// x = -(d - mu)^2 / (2 sigma^2), floored at kExponentFloor, coefficient-wise.
  template <class D>
  auto exponent_of(const Eigen::ArrayBase<D>& d) const noexcept {
    const Scalar inv_two_sigma2 = 0.5 / (params_.sigma * params_.sigma);
    return detail::max_or(-(d - params_.mean).square() * inv_two_sigma2, kExponentFloor);
  }

  /// F = e^x - 1/2 (Eq. 3.23), coefficient-wise, in [-1/2, 1/2].
  template <class D>
  auto factor_of(const Eigen::ArrayBase<D>& d) const noexcept {
    return detail::exp_of(exponent_of(d)) - 0.5;
  }

  /// F(d) of Eq. 3.23 for one error, as update() computes it.
  Scalar factor(Scalar d) const noexcept { return factor_of(Eigen::Array<Scalar, 1, 1>(d))(0); }

  /// bad_phase / bad_size (d or beta not of size n_s), changing nothing. A
  /// non-finite error is the largest surprise, F = -1/2.
  [[nodiscard]] Status update(Index j, ConstVectorView d, ConstVectorView beta) noexcept {
    HURDLE_REFUSE_IF(!detail::valid_phase(shape_, j)) return Status::bad_phase;
    HURDLE_REFUSE_IF(d.size() != shape_.sensors || beta.size() != shape_.sensors) return Status::bad_size;
    return update_prechecked(j, d, beta);
  }
  /// update() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status update_prechecked(Index j, ConstVectorView d, ConstVectorView) noexcept {
    auto g = gains_.segment(j * shape_.sensors, shape_.sensors).array();
    // Eq. 3.22 with the F of Eq. 3.23. Where g = gf_max and F > 0 the clamp
    // gives gf_max for any F, so e^x is not taken there: that is most cells
    // of a learned model, and e^x is most of this update's cost. Select is
    // evaluated coefficient by coefficient, one branch each.
    const auto x = exponent_of(d.array());
    g = (g >= params_.bounds.max_gain && x > kPositiveFactor)
            .select(g, detail::bounded_gain(g, detail::exp_of(x) - 0.5, params_.bounds));
    return Status::ok;
  }

  /// The gait has changed: one step of Eq. 3.22 with F = factor_at_gait_change
  /// in every cell, g (1 + alpha_gf F) within the bounds.
  void gait_changed() noexcept {
    using Factors = Eigen::Array<Scalar, Eigen::Dynamic, 1>;
    const auto factor = Factors::Constant(gains_.size(), params_.factor_at_gait_change);
    gains_.array() = detail::bounded_gain(gains_.array(), factor, params_.bounds);
  }

  const Vector& gains() const noexcept { return gains_; }
  const Params& params() const noexcept { return params_; }

  template <class Visitor>
  void visit_state(Visitor& visit) {
    visit("gains", gains_, StateRule::positive);
  }
  template <class Visitor>
  void visit_state(Visitor& visit) const {
    visit("gains", gains_, StateRule::positive);
  }

 private:
  GridShape shape_;
  Params params_;
  Vector gains_;
};

static_assert(is_gain_rule_v<GaussianGain>, "GaussianGain must model hurdle::GainRule (see hurdle/novelty/concept.hpp)");

}  // namespace hurdle
