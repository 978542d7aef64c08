// SPDX-License-Identifier: MIT
/// @file
/// Parameters and the bounded update g += F g alpha_gf shared by the gain rules (Eq. 3.22).
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "hurdle/types.hpp"

namespace hurdle {

/// The part of a gain rule's configuration that Eq. 3.22 fixes.
struct GainBounds {
  /// alpha_gf in (0, 2): the largest relative change of g per iteration.
  /// Below 2 because F >= -1/2, so 1 + F alpha_gf > 0 and g stays positive.
  Scalar rate = 1.5;
  /// gf_max > 0. At 1 a reputable cell passes its error unscaled; above 1
  /// the Gaussian rule would amplify the mid-sized errors of a readapting
  /// model (F > 0 for |d| < 1.18 sigma) into a stream of false detections.
  Scalar max_gain = 1.0;
  Scalar initial_gain = 1.0;  ///< g at start, in [min_gain, max_gain]
  /// Floor that keeps g in ]0, gf_max] for ever (repeated F = -1/2 would
  /// otherwise underflow g to 0, after which the cell could never recover).
  Scalar min_gain = 1e-6;
};

namespace detail {

inline void check_gain_bounds(const GainBounds& b, const char* where) {
  require(b.rate > 0.0 && b.rate < 2.0, where, "rate (alpha_gf)", "in (0, 2)", b.rate);
  require(b.max_gain > 0.0 && std::isfinite(b.max_gain), where, "max_gain (gf_max)", "> 0 and finite", b.max_gain);
  require(b.min_gain > 0.0 && b.min_gain <= b.max_gain, where, "min_gain", "in (0, max_gain]", b.min_gain);
  require(b.initial_gain >= b.min_gain && b.initial_gain <= b.max_gain, where, "initial_gain",
          "in [min_gain, max_gain]", b.initial_gain);
}

/// g (1 + F alpha_gf) clamped to [min_gain, max_gain] (Eq. 3.22), coefficient-wise.
template <class G, class F>
auto bounded_gain(const Eigen::ArrayBase<G>& g, const Eigen::ArrayBase<F>& f, const GainBounds& b) noexcept {
  return (g * (1.0 + b.rate * f)).max(b.min_gain).min(b.max_gain);
}

}  // namespace detail
}  // namespace hurdle
