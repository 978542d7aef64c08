// SPDX-License-Identifier: MIT
/// @file
/// Parameters and the bounded update g += F g alpha_gf shared by the gain rules (Eq. 3.22).
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// The part of a gain rule's configuration that Eq. 3.22 fixes.
struct GainBounds {
  /// Below 2 because F >= -1/2, so 1 + F alpha_gf > 0 and g stays positive.
  Scalar rate = 1.5;
  /// At 1 a reputable cell passes its error unscaled; above 1 the Gaussian
  /// rule would amplify the mid-sized errors of a readapting model (F > 0
  /// for |d| < 1.18 sigma) into a stream of false detections.
  Scalar max_gain = 1.0;
  Scalar initial_gain = 1.0;
  /// Repeated F = -1/2 would otherwise underflow g to 0, from which a cell
  /// never recovers.
  Scalar min_gain = 1e-6;

  template <class P, class V, detail::if_params<P, GainBounds> = 0>
  friend void visit_params(P& p, V&& v) {
    v(ParamInfo{"rate", "alpha_gf", "the largest relative change of g per iteration (Eq. 3.22)", "",
                Bounds::between(0, 2)},
      p.rate);
    v(ParamInfo{"max_gain", "gf_max", "the largest gain (Eq. 3.22)", "", Bounds::above(0)}, p.max_gain);
    v(ParamInfo{"initial_gain", "", "g at start, in [min_gain, max_gain]", "", Bounds::above(0)}, p.initial_gain);
    v(ParamInfo{"min_gain", "", "the floor that keeps g in ]0, gf_max]", "", Bounds::above(0)}, p.min_gain);
  }
};

namespace detail {

/// The rules between GainBounds' fields; each field's own range is its
/// description's (visit_params).
inline void check_gain_bounds(const GainBounds& b, const char* where) {
  require(b.min_gain <= b.max_gain, where, "bounds.min_gain", "in (0, max_gain]", b.min_gain);
  require(b.initial_gain >= b.min_gain && b.initial_gain <= b.max_gain, where, "bounds.initial_gain",
          "in [min_gain, max_gain]", b.initial_gain);
}

/// g (1 + F alpha_gf) clamped to [min_gain, max_gain] (Eq. 3.22), coefficient-wise.
template <class G, class F>
auto bounded_gain(const Eigen::ArrayBase<G>& g, const Eigen::ArrayBase<F>& f, const GainBounds& b) noexcept {
  return (g * (1.0 + b.rate * f)).max(b.min_gain).min(b.max_gain);
}

}  // namespace detail
}  // namespace hurdle
