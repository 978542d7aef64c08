// SPDX-License-Identifier: MIT
/// @file
/// The weight layout every affine predictor shares, and its prediction.
#pragma once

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
  for (Index i = 0; i < sensors; ++i, w += n) {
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
    for (Index k = 0; k < n; ++k) w[k] += s * x[k];
  }
}

}  // namespace hurdle::detail
