// SPDX-License-Identifier: MIT
/// @file
/// The weight layout every affine predictor shares, and its prediction.
#pragma once

#include "hurdle/types.hpp"

namespace hurdle::detail {

/// h = W_j^T u (Eq. 3.3) for the weights of every predictor, stored as an
/// (n_f + 1) x (n_s n_p) matrix whose column block j holds phase j.
inline void affine_predict(const Matrix& weights, Index sensors, Index j, ConstVectorView u, VectorView h) noexcept {
  h.noalias() = weights.middleCols(j * sensors, sensors).transpose() * u;
}

}  // namespace hurdle::detail
