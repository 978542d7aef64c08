// SPDX-License-Identifier: MIT
/// @file
/// The parameter fingerprint of a state file: FNV-1a 64 over every parameter a configuration describes (visit_params) and its policies' names.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <type_traits>

#include "hurdle/params.hpp"
#include "hurdle/types.hpp"

namespace hurdle::io {

/// FNV-1a 64-bit hash of a configuration, as a parameter visitor: each
/// field's name, then its value. Reals are hashed by their bit pattern (-0
/// as +0), integers, bools and enums as i64, vectors as their size then
/// their values, names as their length then their characters, so two
/// configurations hash alike only if every field and policy is equal.
class Fingerprint {
 public:
  template <class T>
  void operator()(const ParamInfo& info, const T& field) noexcept {
    tag(info.name);
    if constexpr (std::is_same_v<T, PolicyName>) {
      tag(field.value);
    } else if constexpr (std::is_enum_v<T>) {
      integer(static_cast<long long>(static_cast<std::underlying_type_t<T>>(field)));
    } else if constexpr (std::is_same_v<T, bool>) {
      integer(field ? 1 : 0);
    } else if constexpr (std::is_integral_v<T>) {
      integer(static_cast<long long>(field));
    } else if constexpr (std::is_floating_point_v<T>) {
      real(static_cast<double>(field));
    } else {
      integer(static_cast<long long>(field.rows()));
      integer(static_cast<long long>(field.cols()));
      for (Index c = 0; c < field.cols(); ++c)
        for (Index r = 0; r < field.rows(); ++r) real(static_cast<double>(field.derived().coeff(r, c)));
    }
  }

  void bytes(const void* data, std::size_t size) noexcept {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      hash_ ^= p[i];
      hash_ *= 0x100000001B3ull;
    }
  }
  void u64(std::uint64_t v) noexcept {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    bytes(b, 8);
  }
  void integer(long long v) noexcept { u64(static_cast<std::uint64_t>(v)); }
  void real(double v) noexcept {
    if (v == 0.0) v = 0.0;
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
  }
  /// A name: its length, then its characters.
  void tag(const char* name) noexcept {
    const std::size_t n = std::strlen(name);
    u64(n);
    bytes(name, n);
  }
  std::uint64_t value() const noexcept { return hash_; }

 private:
  std::uint64_t hash_ = 0xCBF29CE484222325ull;
};

/// The fingerprint of a configuration: every field its visit_params
/// describes (a Controller's: every layer's and policy's too).
template <class Params>
std::uint64_t fingerprint(const Params& p) noexcept {
  Fingerprint f;
  f.tag("hurdle");
  visit_params(p, f);
  return f.value();
}

}  // namespace hurdle::io
