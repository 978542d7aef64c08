// SPDX-License-Identifier: MIT
/// @file
/// Two doubles at a time in GCC's and Clang's portable vector types, for the per-phase loops over a phase's cells.
#pragma once

#include <cstdint>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "hurdle/types.hpp"

/// 1 when detail::Double2 exists (GCC and Clang); the loops that use it keep
/// a plain scalar form for the cells left over and for other compilers.
#if defined(__GNUC__)
#define HURDLE_HAVE_LANES 1
#else
#define HURDLE_HAVE_LANES 0
#endif

#if HURDLE_HAVE_LANES
namespace hurdle::detail {

// Why: GCC 12 at -O2 (the "very cheap" vectoriser cost model: no loop
// versioning for aliasing, no epilogues) leaves the per-phase loops scalar,
// which -O3 vectorises. Written two cells at a time in the portable vector
// type (SSE2 on x86-64, NEON on AArch64), each lane does its own cell's
// operations in the scalar loop's order, so the results are the same to the
// bit at -O2 and -O3.
using Double2 = Scalar __attribute__((vector_size(16)));
using Bits2 = std::uint64_t __attribute__((vector_size(16)));
/// What a comparison of two Double2 gives: all ones in a lane where it holds.
using Mask2 = decltype(Double2{} < Double2{});

inline Double2 load2(const Scalar* p) noexcept {
  Double2 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

inline void store2(Scalar* p, Double2 v) noexcept { std::memcpy(p, &v, sizeof v); }

inline Bits2 bits2(Double2 v) noexcept {
  Bits2 b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

inline Double2 from_bits2(Bits2 b) noexcept {
  Double2 v;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

/// Per lane: a where the mask is set, b elsewhere (the scalar `m ? a : b`).
inline Double2 select2(Mask2 m, Double2 a, Double2 b) noexcept {
  Bits2 mb;
  std::memcpy(&mb, &m, sizeof mb);
  return from_bits2((mb & bits2(a)) | (~mb & bits2(b)));
}

/// Per lane `a < b ? a : b`, the scalar form's comparison and operand
/// order (so a NaN in either gives b, as in the scalar form). SSE2's MINPD
/// is defined so; elsewhere a select.
inline Double2 min2(Double2 a, Double2 b) noexcept {
#if defined(__SSE2__)
  return _mm_min_pd(a, b);
#else
  return select2(a < b, a, b);
#endif
}

/// Per lane `a > b ? a : b` (MAXPD's definition; see min2).
inline Double2 max2(Double2 a, Double2 b) noexcept {
#if defined(__SSE2__)
  return _mm_max_pd(a, b);
#else
  return select2(a > b, a, b);
#endif
}

/// Per lane v where the mask is set, +0 elsewhere (`m ? v : 0.0`).
inline Double2 keep2(Mask2 m, Double2 v) noexcept {
  Bits2 mb;
  std::memcpy(&mb, &m, sizeof mb);
  return from_bits2(mb & bits2(v));
}

/// Per lane |v| (the sign bit cleared, as std::abs does, NaN included).
inline Double2 abs2(Double2 v) noexcept {
  constexpr std::uint64_t kMagnitude = ~(std::uint64_t{1} << 63);
  return from_bits2(bits2(v) & kMagnitude);
}

}  // namespace hurdle::detail
#endif

namespace hurdle::detail {

/// f(k) for the values a two-lane loop left, k = i..n-1: at most one with
/// lanes, so an `if` and not a loop (GCC's -O3 vectorises a leftover loop
/// it cannot prove runs at most once: code that never pays, in a per-phase
/// update whose code is cold once in ~60 ticks); every value without lanes.
template <class F>
inline void for_leftover(Index i, Index n, F&& f) noexcept {
#if HURDLE_HAVE_LANES
  if (i < n) f(i);
#else
  for (; i < n; ++i) f(i);
#endif
}

}  // namespace hurdle::detail
