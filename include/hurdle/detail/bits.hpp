// SPDX-License-Identifier: MIT
/// @file
/// The bit pattern of a double, for branch-light tests of exact zeros and for building powers of two.
#pragma once

#include <cstdint>
#include <cstring>

#include "hurdle/types.hpp"

namespace hurdle::detail {

static_assert(sizeof(Scalar) == sizeof(std::uint64_t), "hurdle/detail/bits.hpp assumes a 64-bit Scalar");

/// The IEEE-754 bits of v. (bits_of(v) << 1) == 0 exactly when v is +0 or -0.
inline std::uint64_t bits_of(Scalar v) noexcept {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// The double whose IEEE-754 bits are b.
inline Scalar scalar_of_bits(std::uint64_t b) noexcept {
  Scalar v = 0;
  std::memcpy(&v, &b, sizeof v);
  return v;
}

/// True when the four values at each of x, y and z are all +0 or -0: the
/// OR of their bits with the sign bits shifted out is 0 exactly then (a NaN
/// is never at rest). Under GCC and Clang two lanes at a time in their
/// portable vector types; integer ORs have no long dependency chain.
inline bool all_zero4(const Scalar* x, const Scalar* y, const Scalar* z) noexcept {
#if defined(__GNUC__)
  using LaneBits = std::uint64_t __attribute__((vector_size(16)));
  LaneBits v[6];
  std::memcpy(&v[0], x, 16);
  std::memcpy(&v[1], x + 2, 16);
  std::memcpy(&v[2], y, 16);
  std::memcpy(&v[3], y + 2, 16);
  std::memcpy(&v[4], z, 16);
  std::memcpy(&v[5], z + 2, 16);
  const LaneBits any = ((v[0] | v[1]) | (v[2] | v[3])) | (v[4] | v[5]);
  return ((any[0] | any[1]) << 1) == 0;
#else
  std::uint64_t any = 0;
  for (int l = 0; l < 4; ++l) any |= bits_of(x[l]) | bits_of(y[l]) | bits_of(z[l]);
  return (any << 1) == 0;
#endif
}

}  // namespace hurdle::detail
