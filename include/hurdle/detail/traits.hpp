// SPDX-License-Identifier: MIT
/// @file
/// Detection-idiom helpers for the C++17 policy traits.
#pragma once

#include <type_traits>

#include "hurdle/types.hpp"

namespace hurdle::detail {

/// A visitor that accepts any named member: used to check that a policy
/// exposes its learned state through visit_state().
struct NullStateVisitor {
  template <class T>
  void operator()(const char*, T&) const noexcept {}
};

template <class T>
using remove_cvref_t = std::remove_cv_t<std::remove_reference_t<T>>;

}  // namespace hurdle::detail
