// SPDX-License-Identifier: MIT
/// @file
/// Largest eigenvalue of a small symmetric positive semi-definite matrix.
#pragma once

#include <cmath>

#include "hurdle/types.hpp"

namespace hurdle::detail {

/// Largest eigenvalue of the symmetric PSD matrix r by power iteration with
/// a Rayleigh-quotient stop. Used instead of an eigen-solver because it runs
/// in the update loop during rate calibration and must not allocate.
/// @param v, w work vectors of size r.rows(); v is overwritten
inline Scalar largest_eigenvalue(ConstMatrixView r, VectorView v, VectorView w) noexcept {
  const Index n = r.rows();
  if (n == 0) return 0.0;
  // A start vector with unequal entries is not orthogonal to the dominant
  // eigenvector of any matrix met here (PSD correlation matrices have a
  // dominant eigenvector with entries of one sign).
  for (Index i = 0; i < n; ++i) v(i) = 1.0 + 0.01 * static_cast<Scalar>(i);
  v.normalize();
  Scalar lambda = 0.0;
  for (int iter = 0; iter < 500; ++iter) {
    w.noalias() = r * v;
    const Scalar next = v.dot(w);
    const Scalar norm = w.norm();
    if (!(norm > 0.0)) return 0.0;
    v = w / norm;
    if (std::abs(next - lambda) <= 1e-14 * std::abs(next)) return next;
    lambda = next;
  }
  return lambda;
}

}  // namespace hurdle::detail
