// SPDX-License-Identifier: MIT
/// @file
/// e^x for |x| <= 700 inline, without branches or a libm call, within 1 ulp of libm's exp; also two lanes at once.
#pragma once

#include <cstdint>
#include <cstring>

#include "hurdle/detail/bits.hpp"
#include "hurdle/detail/lanes.hpp"
#include "hurdle/types.hpp"

namespace hurdle::detail {

/// The body of exp_bounded for a double (Bits = std::uint64_t) or a vector
/// of doubles (Bits = the same-sized vector of uint64): x = n ln 2 + r with
/// n = round(x / ln 2) and |r| <= ln 2 / 2 (Cody-Waite, ln 2 in two parts,
/// the first with 21 trailing zero bits so n ln2_hi is exact), e^r by its
/// Taylor series through r^13 (the first term left out is below 4.3e-18 of
/// e^r; its higher terms in Estrin's form, for a short dependency chain),
/// times 2^n built from n's bits. Assumes the default rounding mode, round
/// to nearest, for the rounding of n (any other mode still gives
/// |r| <= ln 2, where the series' first omitted term is below 7e-14).
template <class Value, class Bits>
inline Value exp_bounded_impl(Value x) noexcept {
  constexpr Scalar kShift = 6755399441055744.0;  // 1.5 * 2^52: x / ln 2 + kShift rounds to an integer
  constexpr Scalar kLog2e = 1.4426950408889634074;
  constexpr Scalar kLn2Hi = 0x1.62e42fee00000p-1;
  constexpr Scalar kLn2Lo = 0x1.a39ef35793c76p-33;
  const Value t = x * kLog2e + kShift;
  const Value n = t - kShift;
  const Value r = (x - n * kLn2Hi) - n * kLn2Lo;
  // 1 + r + r^2 P(r), P = sum_{m=2}^{13} r^{m-2} / m!, P in Estrin's form:
  // a dependency chain of 4 multiply-adds instead of Horner's 12.
  const Value r2 = r * r;
  const Value r4 = r2 * r2;
  const Value r8 = r4 * r4;
  const Value q0 = 1.0 / 2 + r * (1.0 / 6);
  const Value q1 = 1.0 / 24 + r * (1.0 / 120);
  const Value q2 = 1.0 / 720 + r * (1.0 / 5040);
  const Value q3 = 1.0 / 40320 + r * (1.0 / 362880);
  const Value q4 = 1.0 / 3628800 + r * (1.0 / 39916800);
  const Value q5 = 1.0 / 479001600 + r * (1.0 / 6227020800.0);
  const Value poly = ((q0 + q1 * r2) + (q2 + q3 * r2) * r4) + (q4 + q5 * r2) * r8;
  const Value p = 1 + (r + r2 * poly);
  // t's low mantissa bits hold n (two's complement, |n| < 2^51): shifted
  // into the exponent field and biased, they are the bits of 2^n.
  Bits b;
  std::memcpy(&b, &t, sizeof b);
  b = (b << 52) + (std::uint64_t{1023} << 52);
  Value scale;
  std::memcpy(&scale, &b, sizeof scale);
  return p * scale;
}

/// e^x for |x| <= 700 (the callers clamp to |x| <= 40), straight-line code
/// (see exp_bounded_impl); a libm exp is a call with branches (5-7 ns on
/// the development VM). Measured against glibc's exp on random arguments
/// in [-40, 40]: at most 1 ulp apart (tests/test_learn.cpp).
inline Scalar exp_bounded(Scalar x) noexcept { return exp_bounded_impl<Scalar, std::uint64_t>(x); }

/// exp_bounded of n values, y may be x. Under GCC and Clang two lanes at a
/// time in detail::Double2 (SSE2 on x86-64, NEON on AArch64), at -O2 as at
/// -O3, with the same operations in the same order as the
/// scalar form, so the results are identical.
inline void exp_bounded(Index n, const Scalar* x, Scalar* y) noexcept {
  Index l = 0;
#if HURDLE_HAVE_LANES
  for (; l + 2 <= n; l += 2) store2(y + l, exp_bounded_impl<Double2, Bits2>(load2(x + l)));
#endif
  for (; l < n; ++l) y[l] = exp_bounded(x[l]);
}

}  // namespace hurdle::detail
