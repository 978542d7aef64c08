// SPDX-License-Identifier: MIT
/// @file
/// Replaces every form of the global operator new/delete with counting ones,
/// so a test can show that an update loop allocates nothing. Include it in
/// exactly one translation unit of a test executable. The whole set is
/// replaced (plain, array, nothrow, aligned, sized): replacing only some
/// makes AddressSanitizer report alloc-dealloc mismatches.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace hurdle_test {
/// Global allocations counted while `counting_allocations` is true.
inline std::atomic<long> allocations{0};
inline std::atomic<bool> counting_allocations{true};

namespace detail {
inline void* counted_alloc(std::size_t size, std::size_t align = 0) {
  if (counting_allocations.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  void* p = nullptr;
  if (align > alignof(std::max_align_t)) {
    if (posix_memalign(&p, align, size == 0 ? 1 : size) != 0) p = nullptr;
  } else {
    p = std::malloc(size == 0 ? 1 : size);
  }
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
inline void* counted_alloc_nothrow(std::size_t size) noexcept {
  try {
    return counted_alloc(size);
  } catch (...) {
    return nullptr;
  }
}
}  // namespace detail
}  // namespace hurdle_test

// Out of line: GCC otherwise inlines malloc()/free() into new- and
// delete-expressions and warns that they do not match each other.
#if defined(__GNUC__)
#define HURDLE_TEST_NOINLINE __attribute__((noinline))
#else
#define HURDLE_TEST_NOINLINE
#endif

HURDLE_TEST_NOINLINE void* operator new(std::size_t n) { return hurdle_test::detail::counted_alloc(n); }
HURDLE_TEST_NOINLINE void* operator new[](std::size_t n) { return hurdle_test::detail::counted_alloc(n); }
HURDLE_TEST_NOINLINE void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  return hurdle_test::detail::counted_alloc_nothrow(n);
}
HURDLE_TEST_NOINLINE void* operator new[](std::size_t n, const std::nothrow_t&) noexcept {
  return hurdle_test::detail::counted_alloc_nothrow(n);
}
HURDLE_TEST_NOINLINE void* operator new(std::size_t n, std::align_val_t a) {
  return hurdle_test::detail::counted_alloc(n, static_cast<std::size_t>(a));
}
HURDLE_TEST_NOINLINE void* operator new[](std::size_t n, std::align_val_t a) {
  return hurdle_test::detail::counted_alloc(n, static_cast<std::size_t>(a));
}
HURDLE_TEST_NOINLINE void operator delete(void* p) noexcept { std::free(p); }
HURDLE_TEST_NOINLINE void operator delete[](void* p) noexcept { std::free(p); }
HURDLE_TEST_NOINLINE void operator delete(void* p, std::size_t) noexcept { std::free(p); }
HURDLE_TEST_NOINLINE void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
HURDLE_TEST_NOINLINE void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
HURDLE_TEST_NOINLINE void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
HURDLE_TEST_NOINLINE void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
HURDLE_TEST_NOINLINE void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
