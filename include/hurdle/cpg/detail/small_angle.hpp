// SPDX-License-Identifier: MIT
/// @file
/// sin and atan of small arguments by their Taylor series, for the CPG's per-stage coupling.
#pragma once

#include "hurdle/types.hpp"

namespace hurdle::detail {

/// Largest |x| for which sin_small() is accurate to rounding.
inline constexpr Scalar kSinSmallBound = 0.5;
/// Largest |t| for which atan_small() is accurate to rounding.
inline constexpr Scalar kAtanSmallBound = 0.1;

/// sin x for |x| <= kSinSmallBound: the Taylor series through x^15 (through
/// x^9 for |x| <= 1/16). The first term left out is below 4.3e-20 |x|, so
/// the error is the rounding of the Horner sum (about 1 ulp); libm's sin is
/// a call of tens of ns, this is 5-8 multiply-adds.
constexpr Scalar sin_small(Scalar x) noexcept {
  const Scalar x2 = x * x;
  if (x2 <= 1.0 / 256) {
    // |x| <= 1/16: through x^9; x^11 / 11! is below 2.3e-20 |x| there.
    Scalar q = 1.0 / 362880.0;
    q = q * x2 - 1.0 / 5040.0;
    q = q * x2 + 1.0 / 120.0;
    q = q * x2 - 1.0 / 6.0;
    return x + x * x2 * q;
  }
  Scalar p = -1.0 / 1307674368000.0;  // -1/15!
  p = p * x2 + 1.0 / 6227020800.0;    // 1/13!
  p = p * x2 - 1.0 / 39916800.0;      // -1/11!
  p = p * x2 + 1.0 / 362880.0;        // 1/9!
  p = p * x2 - 1.0 / 5040.0;          // -1/7!
  p = p * x2 + 1.0 / 120.0;           // 1/5!
  p = p * x2 - 1.0 / 6.0;             // -1/3!
  return x + x * x2 * p;
}

/// atan t for |t| <= kAtanSmallBound: the series t - t^3/3 + ... through t^17
/// (through t^9 for |t| <= 1/64). The first term left out is below 8e-20 |t|.
constexpr Scalar atan_small(Scalar t) noexcept {
  const Scalar t2 = t * t;
  if (t2 <= 1.0 / 4096) {
    // |t| <= 1/64: through t^9; t^11 / 11 is below 8e-20 |t| there.
    Scalar q = 1.0 / 9.0;
    q = q * t2 - 1.0 / 7.0;
    q = q * t2 + 1.0 / 5.0;
    q = q * t2 - 1.0 / 3.0;
    return t + t * t2 * q;
  }
  Scalar p = 1.0 / 17.0;
  p = p * t2 - 1.0 / 15.0;
  p = p * t2 + 1.0 / 13.0;
  p = p * t2 - 1.0 / 11.0;
  p = p * t2 + 1.0 / 9.0;
  p = p * t2 - 1.0 / 7.0;
  p = p * t2 + 1.0 / 5.0;
  p = p * t2 - 1.0 / 3.0;
  return t + t * t2 * p;
}

}  // namespace hurdle::detail
