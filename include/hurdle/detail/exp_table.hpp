// SPDX-License-Identifier: MIT
/// @file
/// e^x for |x| <= 700 from a 32-entry table of 2^(j/32) and a degree-6 series: inline, without branches, two lanes at once.
#pragma once

#include <cstdint>
#include <cstring>

#include "hurdle/detail/bits.hpp"
#include "hurdle/detail/lanes.hpp"
#include "hurdle/types.hpp"

namespace hurdle::detail {

/// 2^(j/32) for j = 0..31 as hi + lo at [2 j] and [2 j + 1]: hi the double
/// nearest to it, lo the double nearest to the rest (computed with 60-digit
/// decimal arithmetic).
alignas(16) inline constexpr Scalar kExpTable[64] = {
    0x1.0000000000000p+0, 0x0.0p+0,
    0x1.059b0d3158574p+0, 0x1.d73e2a475b465p-55,
    0x1.0b5586cf9890fp+0, 0x1.8a62e4adc610bp-54,
    0x1.11301d0125b51p+0, -0x1.6c51039449b3ap-54,
    0x1.172b83c7d517bp+0, -0x1.19041b9d78a76p-55,
    0x1.1d4873168b9aap+0, 0x1.e016e00a2643cp-54,
    0x1.2387a6e756238p+0, 0x1.9b07eb6c70573p-54,
    0x1.29e9df51fdee1p+0, 0x1.612e8afad1255p-55,
    0x1.306fe0a31b715p+0, 0x1.6f46ad23182e4p-55,
    0x1.371a7373aa9cbp+0, -0x1.63aeabf42eae2p-54,
    0x1.3dea64c123422p+0, 0x1.ada0911f09ebcp-55,
    0x1.44e086061892dp+0, 0x1.89b7a04ef80d0p-59,
    0x1.4bfdad5362a27p+0, 0x1.d4397afec42e2p-56,
    0x1.5342b569d4f82p+0, -0x1.07abe1db13cadp-55,
    0x1.5ab07dd485429p+0, 0x1.6324c054647adp-54,
    0x1.6247eb03a5585p+0, -0x1.383c17e40b497p-54,
    0x1.6a09e667f3bcdp+0, -0x1.bdd3413b26456p-54,
    0x1.71f75e8ec5f74p+0, -0x1.16e4786887a99p-55,
    0x1.7a11473eb0187p+0, -0x1.41577ee04992fp-55,
    0x1.82589994cce13p+0, -0x1.d4c1dd41532d8p-54,
    0x1.8ace5422aa0dbp+0, 0x1.6e9f156864b27p-54,
    0x1.93737b0cdc5e5p+0, -0x1.75fc781b57ebcp-57,
    0x1.9c49182a3f090p+0, 0x1.c7c46b071f2bep-56,
    0x1.a5503b23e255dp+0, -0x1.d2f6edb8d41e1p-54,
    0x1.ae89f995ad3adp+0, 0x1.7a1cd345dcc81p-54,
    0x1.b7f76f2fb5e47p+0, -0x1.5584f7e54ac3bp-56,
    0x1.c199bdd85529cp+0, 0x1.11065895048ddp-55,
    0x1.cb720dcef9069p+0, 0x1.503cbd1e949dbp-56,
    0x1.d5818dcfba487p+0, 0x1.2ed02d75b3707p-55,
    0x1.dfc97337b9b5fp+0, -0x1.1a5cd4f184b5cp-54,
    0x1.ea4afa2a490dap+0, -0x1.e9c23179c2893p-54,
    0x1.f50765b6e4540p+0, 0x1.9d3e12dd8a18bp-54,
};

/// Shared by the scalar and the two-lane form, so both do the same
/// operations: x = (32 m + j) ln2 / 32 + r with k = 32 m + j = round(32 x /
/// ln 2) and |r| <= ln 2 / 64 (Cody-Waite, ln 2 / 32 in two parts, the first
/// with 21 trailing zero bits so k ln2_hi / 32 is exact for |k| < 2^21),
/// e^r - 1 by its Taylor series through r^6 (the first term left out,
/// r^7 / 7!, is below 4e-18), then e^x = 2^m (T_j + (T_j q + T_lo_j)).
/// Assumes round to nearest (as exp_bounded does).
struct ExpTableConstants {
  static constexpr Scalar kShift = 6755399441055744.0;  // 1.5 * 2^52: y + kShift rounds y to an integer
  static constexpr Scalar kInvStep = 46.16624130844683;  // 32 / ln 2 (only picks k; r is exact)
  static constexpr Scalar kStepHi = 0x1.62e42fee00000p-1 / 32;
  static constexpr Scalar kStepLo = 0x1.a39ef35793c76p-33 / 32;
};

template <class Value>
inline Value exp_table_series(Value r) noexcept {
  const Value r2 = r * r;
  const Value high = (1.0 / 24 + r * (1.0 / 120)) + r2 * (1.0 / 720);
  return r + r2 * ((0.5 + r * (1.0 / 6)) + r2 * high);
}

/// e^x for |x| <= 700 (callers clamp), straight-line code with one table
/// load: about a third of exp_bounded's operations, so cheaper than a libm
/// call even two lanes wide without FMA. tests/test_novelty.cpp measures it
/// against glibc's exp: at most 1 ulp apart on [-40, 0].
inline Scalar exp_table(Scalar x) noexcept {
  using C = ExpTableConstants;
  const Scalar t = x * C::kInvStep + C::kShift;
  const Scalar k = t - C::kShift;
  const Scalar r = (x - k * C::kStepHi) - k * C::kStepLo;
  const Scalar q = exp_table_series(r);
  // t's low mantissa bits hold k (two's complement): its low 5 bits are j,
  // the rest, shifted into the exponent field and biased, is 2^m.
  const std::uint64_t b = bits_of(t);
  const std::uint64_t j = b & 31;
  const Scalar scale = scalar_of_bits(((b - j) << 47) + (std::uint64_t{1023} << 52));
  const Scalar hi = kExpTable[2 * j];
  const Scalar lo = kExpTable[2 * j + 1];
  return (hi + (hi * q + lo)) * scale;
}

#if HURDLE_HAVE_LANES
/// exp_table of two values, one per lane, the same operations: identical
/// results to the scalar form.
inline Double2 exp_table2(Double2 x) noexcept {
  using C = ExpTableConstants;
  const Double2 t = x * C::kInvStep + C::kShift;
  const Double2 k = t - C::kShift;
  const Double2 r = (x - k * C::kStepHi) - k * C::kStepLo;
  const Double2 q = exp_table_series(r);
  const Bits2 b = bits2(t);
  const Bits2 j = b & 31;
  const Double2 scale = from_bits2(((b - j) << 47) + (std::uint64_t{1023} << 52));
  const Double2 e0 = load2(kExpTable + 2 * j[0]);
  const Double2 e1 = load2(kExpTable + 2 * j[1]);
  const Double2 hi = {e0[0], e1[0]};
  const Double2 lo = {e0[1], e1[1]};
  return (hi + (hi * q + lo)) * scale;
}
#endif

}  // namespace hurdle::detail
