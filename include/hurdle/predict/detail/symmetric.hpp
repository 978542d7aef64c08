// SPDX-License-Identifier: MIT
/// @file
/// Rank-1 updates of a symmetric inverse Hessian kept in its upper triangle.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "hurdle/detail/finite.hpp"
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

/// g = P u for the symmetric P stored in the upper triangle of the block p,
/// by Eigen's selfadjoint kernel: a column loop of our own is no faster
/// and would reorder P's rounding.
template <class Block>
void symmetric_product(const Block& p, ConstVectorView u, VectorView g) noexcept {
  g.noalias() = upper(p) * u;
}

/// P <- (P + alpha v v^T) * scale on the upper triangle of the block p.
template <class Block>
void upper_rank_update(Block&& p, ConstVectorView v, Scalar alpha, Scalar scale) noexcept {
  const Index n = p.rows();
  const Index ld = p.outerStride();
  Scalar* a = p.data();
  const Scalar* x = v.data();
  for (Index c = 0; c < n; ++c) {
    Scalar* col = a + c * ld;
    const Scalar axc = alpha * x[c];
    if (scale == 1.0) {
      for (Index r = 0; r <= c; ++r) col[r] += axc * x[r];
    } else {
      for (Index r = 0; r <= c; ++r) col[r] = (col[r] + axc * x[r]) * scale;
    }
  }
}

/// Largest |P_ij| over the upper triangle of the block p (+inf if one is
/// not finite): the exact value forget_add_regularise falls back on when its
/// running bound would refuse.
template <class Block>
Scalar upper_max_abs(const Block& p) noexcept {
  Scalar m = 0;
  for (Index c = 0; c < p.cols(); ++c) m = std::max(m, max_abs_or_inf(p.col(c).head(c + 1)));
  return m;
}

/// Two rank-1 updates of P = H^{-1} in one pass over the triangle:
///   forgetting (Sherman-Morrison) for H <- lambda H + u u^T:
///     P <- (P - g g^T / (lambda + u^T g)) / lambda, g = P u;
///   then the regulariser rho e_k e_k^T added to H:
///     P <- P - rho c c^T / (1 + rho c_k), c = P e_k of the forgotten P.
/// Cycling k over the n coordinates keeps H >= delta on every diagonal entry
/// the data do not excite, so P stays bounded under forgetting (no wind-up).
/// Column k of the forgotten P (c) is formed from the old P and g first,
/// with the operations the first update applies to it, so the pass gives
/// what the two updates in sequence give.
/// Refused, P untouched, when the update would not be finite: g not finite,
/// lambda + u^T g not a finite positive number (P no longer positive
/// definite, or u so large that u^T P u overflows), a new entry's bound
/// (|P| + |g|^2 / denom) / lambda + |beta| |c|^2 past DBL_MAX / 4, or the
/// gain g / denom times `partner` (the largest factor the caller multiplies
/// the gain by) past DBL_MAX / 4 or past `room`, what the caller's weights
/// can still take.
/// @param p_bound in: max |P_ij| of the upper triangle or a bound of it
///        (+inf: unknown); out: a bound of the new P's (unchanged if refused).
///        A bound rises by ~1/lambda per update while P need not, so it is
///        recomputed exactly (upper_max_abs) when it alone would refuse.
/// @param g work vector: P_old u on return
/// @param c work vector: c = P e_k of the forgotten P on return (if rho > 0)
/// @return {lambda + u^T g, rho / (1 + rho c_k)} (the second 0 if rho <= 0);
///         {NaN, 0} if refused
template <class Block>
std::pair<Scalar, Scalar> forget_add_regularise(Block&& p, ConstVectorView u, Scalar lambda, Index k, Scalar rho,
                                               VectorView g, VectorView c, Scalar& p_bound, Scalar partner = 0,
                                               Scalar room = std::numeric_limits<Scalar>::max()) noexcept {
  constexpr Scalar kRoom = 0.25 * std::numeric_limits<Scalar>::max();
  constexpr std::pair<Scalar, Scalar> kRefused{std::numeric_limits<Scalar>::quiet_NaN(), 0.0};
  symmetric_product(p, u, g);
  const Scalar denom = lambda + u.dot(g);
  const Scalar gmax = max_abs_or_inf(g);  // +inf if g is not finite
  const Scalar ratio = gmax / denom;
  if (!(denom > 0 && denom <= kRoom && ratio * partner <= kRoom && ratio * partner <= room)) return kRefused;
  const Scalar alpha = -1.0 / denom;
  const Scalar scale = lambda != 1.0 ? 1.0 / lambda : 1.0;
  const Index n = p.rows();
  const Index ld = p.outerStride();
  Scalar* a = p.data();
  const Scalar* x = g.data();
  Scalar* y = c.data();
  Scalar beta = 0.0;
  Scalar regulariser_term = 0.0;  // max |beta c c^T|
  if (rho > 0.0) {
    for (Index i = 0; i < n; ++i) {
      // Entry (min(i, k), max(i, k)) of the forgotten P, as upper_rank_update computes it.
      const Index r = i <= k ? i : k;
      const Index col = i <= k ? k : i;
      const Scalar forgotten = a[col * ld + r] + alpha * x[col] * x[r];
      y[i] = scale == 1.0 ? forgotten : forgotten * scale;
    }
    beta = rho / (1.0 + rho * y[k]);
    const Scalar ymax = max_abs_or_inf(c);
    regulariser_term = std::abs(beta) * ymax * ymax;
  }
  // Every new entry is at most this in magnitude; checked before any is written.
  const auto entry_bound = [&](Scalar pmax) { return (pmax + ratio * gmax) * scale + regulariser_term; };
  Scalar next_bound = entry_bound(p_bound);
  if (!(next_bound <= kRoom)) next_bound = entry_bound(upper_max_abs(p));
  if (!(next_bound <= kRoom)) return kRefused;
  p_bound = next_bound;
  if (rho <= 0.0) {
    upper_rank_update(p, g, alpha, scale);
    return {denom, 0.0};
  }
  for (Index col = 0; col < n; ++col) {
    Scalar* column = a + col * ld;
    const Scalar axc = alpha * x[col];
    const Scalar byc = -beta * y[col];
    if (scale == 1.0) {
      for (Index r = 0; r <= col; ++r) column[r] = (column[r] + axc * x[r]) + byc * y[r];
    } else {
      for (Index r = 0; r <= col; ++r) column[r] = (column[r] + axc * x[r]) * scale + byc * y[r];
    }
  }
  return {denom, beta};
}

/// Smallest forgetting factor of Newton and Rls. Below it P_j grows by
/// 1 / lambda per update in the directions the data leave unexcited and
/// overflows within strides: a sweep of extreme parameters (every policy,
/// 6000 ticks) broke at lambda = 1e-12 and held at 1e-6.
inline constexpr Scalar kMinForgetting = 1e-6;
/// Largest initial_inverse p0 and regularization delta of Newton and Rls:
/// the rank-1 updates form g g^T with g ~ p0 u, and the regulariser rho
/// ~ delta / lambda^(n-1); the same sweep broke at p0 = 1e300 and delta =
/// DBL_MAX and held at 1e12 for both.
inline constexpr Scalar kMaxInverseScale = 1e12;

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
