// SPDX-License-Identifier: MIT
/// @file
/// Gaussian gain rule: F = -1/2 + exp(-(d - mu)^2 / (2 sigma^2)) (Eq. 3.23).
#pragma once

#include <cmath>

#include "hurdle/novelty/concept.hpp"
#include "hurdle/novelty/gain_params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Gain factor driven by the size of each error: a cell whose error is near
/// mu gains reputation (F -> +1/2), one with a large error loses it at once
/// (F -> -1/2). It reacts within one iteration, which is what suppresses
/// the burst of errors after a gait change. Models hurdle::GainRule.
class GaussianGain {
 public:
  struct Params {
    GainBounds bounds;
    Scalar mean = 0.0;   ///< mu of Eq. 3.23, normalised range units
    Scalar sigma = 0.1;  ///< sigma of Eq. 3.23, > 0, normalised range units
  };

  GaussianGain(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, "GaussianGain");
    detail::check_gain_bounds(params.bounds, "GaussianGain");
    detail::require(params.sigma > 0.0 && std::isfinite(params.sigma), "GaussianGain", "sigma", "> 0 and finite",
                    params.sigma);
    detail::require(std::isfinite(params.mean), "GaussianGain", "mean", "finite", params.mean);
    gains_ = Vector::Constant(shape.cells(), params.bounds.initial_gain);
  }

  /// F(d) of Eq. 3.23, in [-1/2, 1/2].
  Scalar factor(Scalar d) const noexcept {
    const Scalar z = (d - params_.mean) / params_.sigma;
    return -0.5 + std::exp(-0.5 * z * z);
  }

  void update(Index j, ConstVectorView d, ConstVectorView) noexcept {
    // One scalar exp per cell: libm's (with its FMA path where the CPU has
    // one) is faster here than Eigen's SSE2 vector exp over 5-10 values.
    const Scalar inv_two_sigma2 = 0.5 / (params_.sigma * params_.sigma);
    Scalar* g = gains_.data() + j * shape_.sensors;
    for (Index i = 0; i < shape_.sensors; ++i) {
      const Scalar dm = d(i) - params_.mean;
      g[i] = detail::bounded_gain(g[i], std::exp(-(dm * dm) * inv_two_sigma2) - 0.5, params_.bounds);
    }
  }

  const Vector& gains() const noexcept { return gains_; }
  const Params& params() const noexcept { return params_; }

  template <class Visitor>
  void visit_state(Visitor& visit) {
    visit("gain.gains", gains_);
  }
  template <class Visitor>
  void visit_state(Visitor& visit) const {
    visit("gain.gains", gains_);
  }

 private:
  GridShape shape_;
  Params params_;
  Vector gains_;
};

static_assert(is_gain_rule_v<GaussianGain>, "GaussianGain must model hurdle::GainRule (see hurdle/novelty/concept.hpp)");

}  // namespace hurdle
