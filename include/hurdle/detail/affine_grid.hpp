// SPDX-License-Identifier: MIT
/// @file
/// The weight layout every affine predictor shares, and its prediction.
#pragma once

#include <cstring>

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
#if defined(__GNUC__)
  // Two cells at a time, one in each lane of GCC's and Clang's portable
  // vector type (SSE2 on x86-64, NEON on AArch64): each lane adds its own
  // cell's products in the same order as the scalar loop, so h is the same
  // to the bit, and -O2 (whose vectoriser leaves these loops scalar) runs
  // the same vector code as -O3.
  using Lanes = Scalar __attribute__((vector_size(16)));
  for (; i + 2 <= sensors; i += 2, w += 2 * n) {
    Lanes sum = {0, 0};
    for (Index k = 0; k < n; ++k) {
      const Lanes wk = {w[k], w[n + k]};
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
#if defined(__GNUC__)
    // Two inputs at a time in the portable vector type (see affine_predict):
    // element-wise, so the same results as the scalar loop, at -O2 too.
    using Lanes = Scalar __attribute__((vector_size(16)));
    for (; k + 2 <= n; k += 2) {
      Lanes wk;
      Lanes xk;
      std::memcpy(&wk, w + k, sizeof wk);
      std::memcpy(&xk, x + k, sizeof xk);
      wk += s * xk;
      std::memcpy(w + k, &wk, sizeof wk);
    }
#endif
    for (; k < n; ++k) w[k] += s * x[k];
  }
}

}  // namespace hurdle::detail
