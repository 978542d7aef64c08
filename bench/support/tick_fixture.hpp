// SPDX-License-Identifier: MIT
/// @file
/// A controller warmed up on a walk and fed 1 kHz samples tick after tick: the input of every tick benchmark.
#pragma once

#include <hurdle/controller.hpp>

#include "records.hpp"

namespace hurdle_bench {

inline constexpr hurdle::Scalar kDt = 1e-3;     ///< s, 1 kHz
inline constexpr Index kTicksPerStride = 1000;  ///< HopfCpg's default period, 1 s
inline constexpr Index kSampleStrides = 8;      ///< strides of samples cycled through
inline constexpr Index kWarmupTicks = 60 * kTicksPerStride;

/// `Ctl` is any hurdle::Controller; its grid is `shape`. The samples are
/// prepared and 60 strides walked in the constructor, so tick() only ticks.
template <class Ctl>
struct TickFixture {
  Ctl controller;
  TickSamples samples;
  hurdle::Vector targets = hurdle::Vector::Zero(Ctl::kJointCount);
  Index k = 0;

  explicit TickFixture(const GridShape& shape)
      : controller(params(shape)), samples(shape, kSampleStrides, kTicksPerStride) {
    for (Index t = 0; t < kWarmupTicks; ++t) (void)tick();
  }

  static typename Ctl::Params params(const GridShape& shape) {
    typename Ctl::Params p;
    p.shape = shape;
    return p;
  }

  hurdle::TickResult tick() noexcept {
    hurdle::TickInput in;
    in.dt = kDt;
    // An obstacle ahead on every 4th stride arms the reflex.
    const Index stride = k / kTicksPerStride;
    if (stride % 4 == 2) in.obstacle_distance = 0.3 * (1.0 - static_cast<double>(k % kTicksPerStride) / kTicksPerStride);
    const hurdle::TickResult r = controller.tick(samples.features.col(k), samples.ranges.col(k), in, targets);
    if (++k == samples.size()) k = 0;
    return r;
  }
};

}  // namespace hurdle_bench
