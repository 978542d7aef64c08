// SPDX-License-Identifier: MIT
/// @file
/// Hand counts of the floating-point operations of one per-phase update, per policy.
///
/// Counted: add, subtract, multiply, divide, one each; a fused multiply-add
/// is 2. Not counted: comparisons, min/max/clamp, abs, copies, the
/// finiteness checks, integer bookkeeping. exp() is counted as
/// kExpFlops = 23, the arithmetic of Eigen 3.4's pexp_double (range
/// reduction 1 FMA + 2 mul + 2 sub, x^2, numerator 2 FMA + 1 mul, denominator
/// 3 FMA, 1 sub + 1 div, final FMA, 2^n scaling 1 mul; floor and clamps
/// not counted); the scalar std::exp is charged the same.
///
/// Symbols: s = n_s sensors of the phase, n = n_f + 1 inputs, N = the
/// confidence window. Steady state: the LMS calibration is over (its
/// observe() returns at once) and the window is full (filled = N).
///
/// | step (per phase)                         | flops                                   |
/// |------------------------------------------|-----------------------------------------|
/// | h = W_j^T u                              | s (2n - 1)                              |
/// | d = y - h                                | s                                       |
/// | detection, g d                           | s                                       |
/// | ConstantRate: scale eta                  | 1                                       |
/// | ConfidenceRate: mu = eta (1 - beta)      | 2 s                                     |
/// |   e = mean of N |d| (colwise sum, / N)   | s (N - 1) + s                           |
/// |   eps(n) of Eq. 3.20, from a table        | 0 (a load)                              |
/// |   beta = a1 (1 - e)^2 beta + a2 eps      | 5 s + 1                                 |
/// | Lms learn: mu .* d, W_j += u step^T      | s + 2 n s                               |
/// | Nlms learn: + ||u||^2, eps +, / denom    | s + 2 n s + (2n - 1) + 1 + s            |
/// | Newton observe: g = P u (symmetric)      | 2n^2 - n                                |
/// |   denom = lambda + u.g, -1/denom         | 2n + 1                                  |
/// |   rank-1 on the upper triangle           | n (n + 1) + n                           |
/// |   triangle *= 1/lambda                   | n (n + 1) / 2 + 1                       |
/// |   regulariser: rho, -rho/(1+rho c_k),    | 3 + 3 + n (n + 1) + n                   |
/// |     rank-1 on the upper triangle         |                                         |
/// | Newton learn: P u from observe's g, c    | (5n + 1) + s + 2 n s                    |
/// |   (g / denom - beta (c.u) c), mu .* d,   |                                         |
/// |   rank-1 on W                            |                                         |
/// | Rls learn: mean mu, lambda               | s + 2                                   |
/// |   forgetting update as Newton observe    | (2n^2 - n) + (2n + 1) + n(n+1) + n      |
/// |                                          |   + n(n+1)/2 + 1                        |
/// |   k = g / (lambda + u.g)                 | 2n + n                                  |
/// |   W_j += k d^T                           | 2 n s                                   |
/// |   regulariser                            | 6 + n (n + 1) + n                       |
/// | GaussianGain: x = (d - m)^2 (-1/2s^2)    | 2 + 3 s                                 |
/// |   exp(x) - 1/2, g (1 + rate F), where    | + a s (exp + 1 + 3), a the share of     |
/// |   g < gf_max or F <= 0 (else g is kept)  |   such cells (FlopShape::exp_share)     |
/// | ConfidenceGain: beta - 1/2, g(1 + r F)   | 4 s                                     |
#pragma once

#include <hurdle/novelty/confidence_gain.hpp>
#include <hurdle/novelty/gaussian_gain.hpp>
#include <hurdle/predict/lms.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/nlms.hpp>
#include <hurdle/predict/rate.hpp>
#include <hurdle/predict/rls.hpp>

namespace hurdle_bench {

inline constexpr double kExpFlops = 23.0;

struct FlopShape {
  double s;  ///< sensors
  double n;  ///< inputs, n_f + 1
  double window;
  /// The share of cells whose Gaussian F is evaluated; the others sit at
  /// gf_max with F > 0 and keep g without an exp (GaussianGain::update).
  double exp_share = 1.0;
};

template <class P>
double predictor_flops(const FlopShape& f);
template <>
inline double predictor_flops<hurdle::Lms>(const FlopShape& f) {
  return f.s + 2 * f.n * f.s;
}
template <>
inline double predictor_flops<hurdle::Nlms>(const FlopShape& f) {
  return f.s + 2 * f.n * f.s + (2 * f.n - 1) + 1 + f.s;
}
inline double inverse_update_flops(double n) {
  return (2 * n * n - n) + (2 * n + 1) + (n * (n + 1) + n) + (n * (n + 1) / 2 + 1);
}
inline double regulariser_flops(double n) { return 6 + n * (n + 1) + n; }
template <>
inline double predictor_flops<hurdle::Newton>(const FlopShape& f) {
  return inverse_update_flops(f.n) + regulariser_flops(f.n) + (5 * f.n + 1) + f.s + 2 * f.n * f.s;
}
template <>
inline double predictor_flops<hurdle::Rls>(const FlopShape& f) {
  return (f.s + 2) + inverse_update_flops(f.n) + 3 * f.n + 2 * f.n * f.s + regulariser_flops(f.n);
}

template <class R>
double rate_flops(const FlopShape& f);
template <>
inline double rate_flops<hurdle::ConstantRate>(const FlopShape&) {
  return 1;
}
template <>
inline double rate_flops<hurdle::ConfidenceRate>(const FlopShape& f) {
  return 2 * f.s + (f.s * (f.window - 1) + f.s) + (5 * f.s + 1);
}

template <class G>
double gain_flops(const FlopShape& f);
template <>
inline double gain_flops<hurdle::GaussianGain>(const FlopShape& f) {
  return 2 + 3 * f.s + f.exp_share * f.s * (kExpFlops + 1 + 3);
}
template <>
inline double gain_flops<hurdle::ConfidenceGain>(const FlopShape& f) {
  return 4 * f.s;
}

/// Prediction, error and detection, common to every combination.
inline double stage_flops(const FlopShape& f) { return f.s * (2 * f.n - 1) + f.s + f.s; }

template <class P, class R, class G>
double phase_update_flops(const FlopShape& f) {
  return stage_flops(f) + predictor_flops<P>(f) + rate_flops<R>(f) + gain_flops<G>(f);
}

}  // namespace hurdle_bench
