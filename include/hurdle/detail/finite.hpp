// SPDX-License-Identifier: MIT
/// @file
/// Finiteness and magnitude tests of short vectors, and min/max that say what a NaN gives.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <limits>

#include "hurdle/types.hpp"

namespace hurdle::detail {

/// True if every value of v is finite (also for an empty v). x - x is +0 for
/// a finite x and NaN otherwise, so the sum of the differences is 0 exactly
/// when all are finite: one vectorised reduction and one test, not a branch
/// per value.
template <class Derived>
bool all_finite(const Eigen::DenseBase<Derived>& v) noexcept {
  return (v.derived().array() - v.derived().array()).sum() == 0;
}

/// max |v_i|, or +inf if a value is not finite: the magnitude test of a
/// product before it is formed (v not empty). One pass: the maximum that
/// propagates NaN is NaN exactly when a value is NaN, and +inf for an inf.
template <class Derived>
Scalar max_abs_or_inf(const Eigen::DenseBase<Derived>& v) noexcept {
  const Scalar m = v.derived().array().abs().template maxCoeff<Eigen::PropagateNaN>();
  return std::isnan(m) ? std::numeric_limits<Scalar>::infinity() : m;
}

/// Coefficient-wise max(a, b) that gives b where a is NaN, on every SIMD
/// architecture (Eigen's PropagateNumbers; the plain max() leaves it open).
template <class Derived>
auto max_or(const Eigen::ArrayBase<Derived>& a, Scalar b) noexcept {
  using Max = Eigen::internal::scalar_max_op<Scalar, Scalar, Eigen::PropagateNumbers>;
  return a.derived().binaryExpr(Derived::PlainObject::Constant(a.rows(), a.cols(), b), Max());
}

/// Coefficient-wise min(a, b) that gives b where a is NaN (see max_or).
template <class Derived>
auto min_or(const Eigen::ArrayBase<Derived>& a, Scalar b) noexcept {
  using Min = Eigen::internal::scalar_min_op<Scalar, Scalar, Eigen::PropagateNumbers>;
  return a.derived().binaryExpr(Derived::PlainObject::Constant(a.rows(), a.cols(), b), Min());
}

/// e^x coefficient-wise by libm's exp, one value at a time. At x86-64's
/// baseline SSE2, Eigen 3.4's packet exp for double (an emulated floor, a
/// generic ldexp and a division) costs about 3 ns a value against glibc's
/// 1.7, and the gain and map updates take 5-40 values at once.
template <class Derived>
auto exp_of(const Eigen::ArrayBase<Derived>& x) noexcept {
  return x.derived().unaryExpr([](Scalar v) { return std::exp(v); });
}

}  // namespace hurdle::detail
