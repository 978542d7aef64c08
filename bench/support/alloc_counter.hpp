// SPDX-License-Identifier: MIT
/// @file
/// Counts every global operator new of the benchmark binary (replaced in alloc_counter.cpp).
#pragma once

#include <atomic>
#include <cstdint>

namespace hurdle_bench {

/// Global allocations (any form of operator new) since the program started.
std::uint64_t allocation_count() noexcept;

}  // namespace hurdle_bench
