// SPDX-License-Identifier: MIT
/// @file
/// Rank-1 updates of a symmetric inverse Hessian kept in its upper triangle.
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "hurdle/types.hpp"

namespace hurdle::detail {

/// Inverse Hessians of the Newton and RLS predictors live in the upper
/// triangle only: every product reads them through selfadjointView, so the
/// matrix is symmetric by construction and rounding cannot make it drift
/// asymmetric (the textbook update P = (P - k (Px)^T) / lambda does, and
/// reaches NaN within 10^6 updates at lambda = 0.999).
template <class Block>
auto upper(Block&& p) {
  return p.template selfadjointView<Eigen::Upper>();
}

/// Forgetting-factor inverse update for H <- lambda H + u u^T (Sherman-Morrison):
/// P <- (P - g g^T / (lambda + u^T g)) / lambda with g = P u.
/// @param g work vector, size of u; holds P u (the old P) on return
template <class Block>
void forget_and_add(Block&& p, ConstVectorView u, Scalar lambda, VectorView g) noexcept {
  g.noalias() = upper(p) * u;
  const Scalar denom = lambda + u.dot(g);
  upper(p).rankUpdate(g, -1.0 / denom);
  if (lambda != 1.0) {
    p.template triangularView<Eigen::Upper>() *= 1.0 / lambda;
  }
}

/// Adds rho e_k e_k^T to H (a rank-1 regulariser on one coordinate):
/// P <- P - rho c c^T / (1 + rho c_k), c = P e_k.
/// Cycling k over the n coordinates keeps H >= delta on every diagonal entry
/// the data do not excite, so P stays bounded under forgetting (no wind-up).
/// @param c work vector of size n
template <class Block>
void add_diagonal_regulariser(Block&& p, Index k, Scalar rho, VectorView c) noexcept {
  if (rho <= 0.0) return;
  const Index n = p.rows();
  for (Index i = 0; i < n; ++i) c(i) = i <= k ? p(i, k) : p(k, i);
  upper(p).rankUpdate(c, -rho / (1.0 + rho * c(k)));
}

/// The rho that keeps the floor at delta: coordinate k gets rho once every n
/// updates and decays by lambda in between, so just before its next turn it
/// holds rho lambda^(n-1) / (1 - lambda^n); setting that to delta gives
/// rho = delta (1 - lambda^n) / lambda^(n-1). 0 without forgetting.
inline Scalar regulariser_size(Scalar delta, Scalar lambda, Index n) noexcept {
  if (delta <= 0.0 || lambda >= 1.0) return 0.0;
  const Scalar lambda_n1 = std::pow(lambda, static_cast<Scalar>(n - 1));
  return delta * (1.0 - lambda_n1 * lambda) / lambda_n1;
}

/// n_p inverse Hessians side by side, each p0 I: an n x (n n_p) matrix.
inline Matrix stacked_identities(Index n, Index phases, Scalar p0) {
  Matrix p = Matrix::Zero(n, n * phases);
  for (Index j = 0; j < phases; ++j) p.middleCols(j * n, n).diagonal().setConstant(p0);
  return p;
}

/// Phase j's inverse Hessian as a full symmetric matrix (allocates; for
/// inspection, not the loop).
inline Matrix full_block(const Matrix& stacked, Index j) {
  const Index n = stacked.rows();
  return Matrix(upper(stacked.middleCols(j * n, n)));
}

}  // namespace hurdle::detail
