// SPDX-License-Identifier: MIT
/// @file
/// One tick of a run of STM-map cells, without data-dependent branches, for StmMap::integrate.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <cstring>

#include "hurdle/detail/exp_bounded.hpp"
#include "hurdle/detail/lanes.hpp"
#include "hurdle/types.hpp"

namespace hurdle::detail {

/// How e^{-y} of the STM step is evaluated (StmCellStep::decay).
enum class StmDecay {
  series5,  ///< y <= 1/512: Taylor series through y^5, first term left out < 8e-20
  series8,  ///< y <= 1/64: through y^8, first term left out < 8e-20
  exp,      ///< longer ticks: detail::exp_bounded (within 1 ulp of libm's exp)
};

/// What one tick of StmMap::integrate applies to every cell; fixed over a tick.
struct StmCellStep {
  Scalar act_decay = 1;  ///< e^{-dt / tau_act}
  Scalar dt = 0;         ///< the tick, s
  Scalar rise = 1;       ///< T_s r, s
  Scalar span = 0;       ///< T_s (D - r), s
  Scalar k = 0;          ///< steepness k of (3.26)
  Scalar floor = 0;      ///< memory_floor
  StmDecay decay = StmDecay::exp;
};

/// |d| beyond which the logistic of (3.26) is 0 or 1 in double: e^{-40} = 4e-18.
inline constexpr Scalar kStmSaturatedKd = 40;

/// y = dt / tau_stm beyond which the STM step's e^{-y} is taken as e^{-700}
/// (1e-304): exp_bounded holds only for |x| <= 700, and a tick thousands of
/// times tau_stm (a tiny stm_time_scale) would otherwise give garbage. The
/// memory then lands on the activation, as e^{-y} = 0 would put it.
inline constexpr Scalar kStmMaxDecayExponent = 700;

/// `a < b ? a : b`, for a double or, with lanes, per lane (min2).
inline Scalar lane_min(Scalar a, Scalar b) noexcept { return a < b ? a : b; }
#if HURDLE_HAVE_LANES
inline Double2 lane_min(Double2 a, Double2 b) noexcept { return min2(a, b); }
#endif

/// The STM step of stm_cells_step for one Value (a double, or a vector of
/// doubles with Bits its same-sized vector of uint64): from e = -d' and
/// the new activation a, memory m <- a + (m - a) e^{-y}.
template <class Value, class Bits>
inline void stm_lanes_step(const StmCellStep& c, const Scalar* a_in, Scalar* m_io, const Scalar* e_in) noexcept {
  Value a;
  Value m;
  Value e;
  std::memcpy(&a, a_in, sizeof a);
  std::memcpy(&m, m_io, sizeof m);
  std::memcpy(&e, e_in, sizeof e);
  e = exp_bounded_impl<Value, Bits>(e);
  const Value y = c.dt * (1 + e) / (c.rise * (1 + e) + c.span * e);
  Value f;
  // The series as 1 - g, g = y - y^2 (1/2 - y/6 + ...) in Estrin's form: g is
  // exact to a relative rounding or two, so e^{-y} gets one rounding (of
  // 1 - g), as Horner's form would give. That matters: a saturated cell
  // sees the same y tick after tick, so e^{-y}'s rounding error is a bias
  // that the memory accumulates, not noise that averages out.
  if (c.decay == StmDecay::series5) {
    const Value y2 = y * y;
    f = 1 - (y - y2 * ((1.0 / 2 - y * (1.0 / 6)) + y2 * (1.0 / 24 - y * (1.0 / 120))));
  } else if (c.decay == StmDecay::series8) {
    const Value y2 = y * y;
    const Value y4 = y2 * y2;
    f = 1 - (y - y2 * (((1.0 / 2 - y * (1.0 / 6)) + y2 * (1.0 / 24 - y * (1.0 / 120))) +
                       y4 * ((1.0 / 720 - y * (1.0 / 5040)) + y2 * (1.0 / 40320))));
  } else {
    f = exp_bounded_impl<Value, Bits>(-lane_min(y, Value{} + kStmMaxDecayExponent));
  }
  m = a + (m - a) * f;
  std::memcpy(m_io, &m, sizeof m);
}

/// Advances n cells stored contiguously (held input o, activation act,
/// memory stm) by one tick, as StmMap::integrate documents (Eqs. 3.24-3.26):
///   act <- o + (act - o) e^{-dt/tau_act}
///   stm <- act + (stm - act) e^{-y},  y = dt / tau_stm,
///   tau_stm = T_s (r + (D - r) / (1 + e^d)),  d = k (act - stm).
/// The logistic comes from E = e^{-d'} with d' = d clamped to [-40, 40]:
///   y = dt (1 + E) / (r' (1 + E) + s' E)      (r' = T_s r, s' = T_s (D - r)),
/// which is (3.26) with its denominator multiplied out, for either sign of d
/// (E <= 1 in rise, E < e^40 in decay, so nothing overflows), and, beyond
/// |d| = 40, tau_stm within a relative 4e-18 (D/r) of T_s r or T_s D (the
/// logistic's own rounding). A cell at rest (o, act, stm all 0) stays at
/// exactly 0, and so does a resting memory (stm = act: the step moves it by
/// (stm - act) e^{-y} = 0). E is detail::exp_bounded (within 1 ulp of
/// libm's exp); y <= dt / (T_s r) is small, so E's error reaches e^{-y}
/// only scaled by y (1e-3 at 1 ms ticks and the defaults). Values whose
/// magnitude falls below `floor` become exactly 0.
///
/// No branch depends on the data, and the work is split into passes over
/// all n cells (Eigen's packets for the linear parts, two lanes at a time
/// for the rest under GCC and Clang), so the CPU overlaps the cells' long
/// dependency chains (an exp, a division, a series) instead of waiting on
/// one cell at a time, and -O2 runs the same vector code as -O3.
/// @param scratch  n values of workspace
inline void stm_cells_step(const StmCellStep& c, Index n, const Scalar* o, Scalar* act, Scalar* stm,
                           Scalar* scratch) noexcept {
  using Cells = Eigen::Map<Eigen::Array<Scalar, Eigen::Dynamic, 1>>;
  using ConstCells = Eigen::Map<const Eigen::Array<Scalar, Eigen::Dynamic, 1>>;
  const ConstCells held(o, n);
  Cells a(act, n);
  Cells m(stm, n);
  Cells e(scratch, n);
  a = held + (a - held) * c.act_decay;
  e = -(c.k * (a - m)).max(-kStmSaturatedKd).min(kStmSaturatedKd);
  Index l = 0;
#if HURDLE_HAVE_LANES
  for (; l + 2 <= n; l += 2) stm_lanes_step<Double2, Bits2>(c, act + l, stm + l, scratch + l);
#endif
  for (; l < n; ++l) stm_lanes_step<Scalar, std::uint64_t>(c, act + l, stm + l, scratch + l);
  a = (a.abs() < c.floor).select(0, a);
  m = (m.abs() < c.floor).select(0, m);
}

}  // namespace hurdle::detail
