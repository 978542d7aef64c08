// SPDX-License-Identifier: MIT
/// @file
/// One classical Runge-Kutta step of a system whose stages share an anchor (cpg/hopf_network.hpp).
#pragma once

#include "hurdle/types.hpp"

namespace hurdle::detail {

/// q <- q + h/6 (k1 + 2 k2 + 2 k3 + k4), k_m = f(stage m), the stages taken
/// from q, with f called as f(q, anchor, dq) and anchor = f.anchor(q) of the
/// step's start (what every stage's evaluation may reuse). State is a
/// fixed-size Eigen type: nothing is allocated.
template <class System>
void rk4_step(const System& f, typename System::State& q, Scalar h) noexcept {
  using State = typename System::State;
  const auto anchor = f.anchor(q);
  State k1, k2, k3, k4;
  f(q, anchor, k1);
  f(q + (h / 2) * k1, anchor, k2);
  f(q + (h / 2) * k2, anchor, k3);
  f(q + h * k3, anchor, k4);
  q += (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4);
}

}  // namespace hurdle::detail
