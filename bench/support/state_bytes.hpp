// SPDX-License-Identifier: MIT
/// @file
/// The bytes of a component's learned state, summed over the members its visit_state() names.
#pragma once

#include <hurdle/types.hpp>

#include <cstddef>
#include <type_traits>

namespace hurdle_bench {

/// Counts Eigen members by their coefficients and anything else by sizeof;
/// workspace vectors (not visited) and the objects' own headers are left
/// out, so this is the memory that grows with the grid.
struct StateBytes {
  std::size_t bytes = 0;
  template <class T>
  void operator()(const char*, const T& member, hurdle::StateRule = hurdle::StateRule::finite) noexcept {
    if constexpr (std::is_base_of_v<Eigen::EigenBase<T>, T>) {
      bytes += static_cast<std::size_t>(member.size()) * sizeof(typename T::Scalar);
    } else {
      bytes += sizeof(T);
    }
  }
};

template <class Part>
std::size_t state_bytes(const Part& part) {
  StateBytes v;
  part.visit_state(v);
  return v.bytes;
}

}  // namespace hurdle_bench
