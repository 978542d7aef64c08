// SPDX-License-Identifier: MIT
/// @file
/// The weight layout every affine predictor shares, and its prediction.
#pragma once

#include "hurdle/detail/lanes.hpp"
#include "hurdle/types.hpp"

namespace hurdle::detail {

/// h = W_j^T u (Eq. 3.3) for the weights of every predictor, stored as an
/// (n_f + 1) x (n_s n_p) matrix whose column block j holds phase j.
/// One dot product per cell over its contiguous column: at n_f + 1 = 9-11
/// inputs and 5-10 cells a plain loop beats Eigen's general matrix-vector
/// kernel, whose call and blocking set-up cost more than the arithmetic.
inline void affine_predict(const Matrix& weights, Index sensors, Index j, ConstVectorView u, VectorView h) noexcept {
  const Index n = weights.rows();
  const Scalar* w = weights.data() + j * sensors * n;
  const Scalar* x = u.data();
  Index i = 0;
#if HURDLE_HAVE_LANES
  // Two cells at a time, one in each lane of detail::Double2: each lane
  // adds its own cell's products in the same order as the scalar loop, so
  // h is the same to the bit, and -O2 (whose vectoriser leaves these loops
  // scalar) runs the same vector code as -O3.
  for (; i + 2 <= sensors; i += 2, w += 2 * n) {
    Double2 sum = {0, 0};
    for (Index k = 0; k < n; ++k) {
      const Double2 wk = {w[k], w[n + k]};
      sum += wk * x[k];
    }
    h(i) = sum[0];
    h(i + 1) = sum[1];
  }
#endif
  for (; i < sensors; ++i, w += n) {
    Scalar sum = 0;
    for (Index k = 0; k < n; ++k) sum += w[k] * x[k];
    h(i) = sum;
  }
}

/// W_j += u step^T for phase j's block of the weights: one axpy per cell.
inline void affine_step(Matrix& weights, Index sensors, Index j, ConstVectorView u, ConstVectorView step) noexcept {
  const Index n = weights.rows();
  Scalar* w = weights.data() + j * sensors * n;
  const Scalar* x = u.data();
  for (Index i = 0; i < sensors; ++i, w += n) {
    const Scalar s = step(i);
    Index k = 0;
#if HURDLE_HAVE_LANES
    // Two inputs at a time in detail::Double2 (see affine_predict):
    // element-wise, so the same results as the scalar loop, at -O2 too.
    for (; k + 2 <= n; k += 2) store2(w + k, load2(w + k) + s * load2(x + k));
#endif
    for (; k < n; ++k) w[k] += s * x[k];
  }
}

}  // namespace hurdle::detail
