// SPDX-License-Identifier: MIT
/// @file
/// The weight layout every affine predictor shares, and its prediction.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "hurdle/detail/finite.hpp"
#include "hurdle/types.hpp"

namespace hurdle::detail {

/// Status of a per-phase call's phase index and input size against the shape:
/// bad_phase, bad_size or ok. Integer compares only, so every call makes it.
constexpr Status check_phase_input(const GridShape& shape, Index j, Index input_size) noexcept {
  HURDLE_REFUSE_IF(!valid_phase(shape, j)) return Status::bad_phase;
  HURDLE_REFUSE_IF(input_size != shape.inputs()) return Status::bad_size;
  return Status::ok;
}

/// True if every a_k b_i is finite, given the largest magnitudes of a and
/// b (+inf for a non-finite one, detail::max_abs_or_inf): the test a rank-1
/// update W += a b^T makes before it writes, so a refusal leaves W as it was.
constexpr bool outer_product_fits(Scalar max_a, Scalar max_b) noexcept {
  return max_a * max_b <= std::numeric_limits<Scalar>::max();
}

/// Phase j's block of the weights: its n_s columns w_ij, side by side.
template <class Weights>
auto phase_block(Weights& weights, Index sensors, Index j) noexcept {
  return weights.middleCols(j * sensors, sensors);
}

/// An upper bound of max |W_j| per phase, so that a step that would carry a
/// weight past DBL_MAX is refused before it is written: |W + t| <= |W| + |t|,
/// so adding each step's max |term| keeps it a bound; one compare and one
/// add per step instead of a pass over the n x n_s block. Derived, not
/// learned state: after a load it is recomputed from the weights.
class WeightBound {
 public:
  explicit WeightBound(Index phases = 0) : bound_(Vector::Zero(phases)) {}
  /// Marks the bound stale (the weights were written from outside).
  void invalidate() noexcept { stale_ = true; }
  /// Room left under DBL_MAX in phase j's weights.
  Scalar room(const Matrix& weights, Index sensors, Index j) noexcept {
    if (stale_) recompute(weights, sensors);
    return std::numeric_limits<Scalar>::max() - bound_(j);
  }
  /// True, and the bound raised, if a step of max |term| fits phase j.
  bool take(const Matrix& weights, Index sensors, Index j, Scalar term) noexcept {
    if (!(term <= room(weights, sensors, j))) return false;
    bound_(j) += term;
    return true;
  }

 private:
  void recompute(const Matrix& weights, Index sensors) noexcept {
    for (Index j = 0; j < bound_.size(); ++j) bound_(j) = max_abs_or_inf(phase_block(weights, sensors, j));
    stale_ = false;
  }
  Vector bound_;
  bool stale_ = false;
};

/// h = W_j^T u (Eq. 3.3) for the weights of every predictor, stored as an
/// (n_f + 1) x (n_s n_p) matrix whose column block j holds phase j. A lazy
/// (coefficient-based) product: one vectorised dot product per cell; at
/// 5-10 cells of 9-11 inputs Eigen's general matrix-vector kernel costs
/// more in set-up than in arithmetic.
inline void affine_predict(const Matrix& weights, Index sensors, Index j, ConstVectorView u, VectorView h) noexcept {
  h.noalias() = phase_block(weights, sensors, j).transpose().lazyProduct(u);
}

/// The largest fraction of an error at the current input that one step of
/// an LMS, NLMS or Newton predictor may remove: inside (0, 2), where a step
/// shrinks that error, with a margin. Rates above it (a huge rate schedule
/// scale or eta) are capped, so a step cannot diverge.
inline constexpr Scalar kMaxStepFraction = 1.5;

/// step = min(mu, cap) .* d * scale over a phase's cells, the scale of each
/// cell's learning step (a NaN rate stays NaN and is then refused).
/// @return max |step|, or +inf if a step is not finite (detail::max_abs_or_inf)
inline Scalar capped_rate_times_error(ConstVectorView mu, ConstVectorView d, Scalar cap, VectorView step,
                                      Scalar scale = 1.0) noexcept {
  step.array() = mu.array().min(cap) * (d.array() * scale);
  return max_abs_or_inf(step);
}

/// W_j += u step^T for phase j's block of the weights (Eqs. 3.10, 3.16).
/// One axpy per cell over its contiguous column, through an unaligned Map:
/// a column of n_f + 1 doubles is 16-byte aligned only every other cell,
/// and a block column would peel a scalar to align each of them.
inline void affine_step(Matrix& weights, Index sensors, Index j, ConstVectorView u, ConstVectorView step) noexcept {
  using Column = Eigen::Map<Eigen::Array<Scalar, Eigen::Dynamic, 1>, Eigen::Unaligned>;
  const Index n = weights.rows();
  Scalar* w = phase_block(weights, sensors, j).data();
  for (Index i = 0; i < sensors; ++i) Column(w + i * n, n) += step(i) * u.array();
}

}  // namespace hurdle::detail
