// SPDX-License-Identifier: MIT
/// @file
/// Version, assertion macro and feature detection shared by every header.
#pragma once

#include <cassert>

#define HURDLE_VERSION_MAJOR 0
#define HURDLE_VERSION_MINOR 1
#define HURDLE_VERSION_PATCH 0

/// Internal invariant check. Compiled out with NDEBUG like assert(); never
/// used for input validation (constructors throw, update loops return a status).
#ifndef HURDLE_ASSERT
#define HURDLE_ASSERT(cond) assert(cond)
#endif

/// On a per-phase update: every call inside it is inlined. GCC otherwise
/// stops inlining the layers' small kernels into the stage once their
/// checks make them a few instructions longer, and the calls, not the
/// checks, cost 10-20 % of the update (bench/README.md).
#if defined(__GNUC__) || defined(__clang__)
#define HURDLE_FLATTEN __attribute__((flatten))
#else
#define HURDLE_FLATTEN
#endif

/// A refusal branch: the caller's misuse, never the loop's path. Kept out
/// of line so that the checks cost a compare each, not the layout of the
/// update (bench/README.md).
#if defined(__GNUC__) || defined(__clang__)
#define HURDLE_REFUSE_IF(cond) if (__builtin_expect(!!(cond), 0))
#else
#define HURDLE_REFUSE_IF(cond) if (cond)
#endif

/// 1 when C++20 concepts are available: every policy trait is then also
/// exported as a `concept` of the same meaning.
#if defined(__cpp_concepts) && __cpp_concepts >= 201907L && __cplusplus >= 202002L
#define HURDLE_HAS_CONCEPTS 1
#else
#define HURDLE_HAS_CONCEPTS 0
#endif

namespace hurdle {

/// "MAJOR.MINOR.PATCH" of the headers in use.
constexpr const char* version_string() noexcept { return "0.1.0"; }

}  // namespace hurdle
