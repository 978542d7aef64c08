// SPDX-License-Identifier: MIT
/// @file
/// Pools of realistic inputs, prepared before any timed loop: phase records for the
/// detection stage and per-tick samples for the controller.
#pragma once

#include <hurdle/types.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

namespace hurdle_bench {

using hurdle::GridShape;
using hurdle::Index;
using hurdle::Matrix;
using hurdle::Scalar;

/// The two grids every benchmark times (bench/README.md): Bioloid, 10
/// sensors x 16 phases, 8 features; AIBO, 5 x 40, 10 features.
struct BenchSize {
  const char* name;
  GridShape shape;
};
inline constexpr BenchSize kBenchSizes[] = {{"bioloid", GridShape{10, 16, 8}}, {"aibo", GridShape{5, 40, 10}}};
inline constexpr GridShape kBioloid = kBenchSizes[0].shape;
inline constexpr GridShape kAibo = kBenchSizes[1].shape;

/// Per-phase benchmarks: distinct records cycled through (strides of every
/// phase), and the strides run before timing (LMS calibration over,
/// confidence at its steady state).
inline constexpr Index kPoolStrides = 64;
inline constexpr Index kWarmupStrides = 200;

inline constexpr Scalar kTwoPi = 6.283185307179586;
/// Leg phase offsets of a lateral-sequence walk (LF, RF, LH, RH), fractions of a stride.
inline constexpr Scalar kLegOffset[4] = {0.0, 0.5, 0.75, 0.25};
inline constexpr Scalar kDuty = 0.75;

/// Feature k of a walking robot at stride phase phi in [0, 1): 4 hip swings
/// in [0.1, 0.9], 4 base touches in {0, 1} (stance), then pitch and roll
/// near 0.5 (AIBO); from k = 10 on (the larger grids of grid_bench.cpp),
/// joint signals with a harmonic and an offset of their own, so that no two
/// features are equal. Normalised as the raw layer would.
inline Scalar walk_feature(Index k, Scalar phi) {
  if (k < 4) return 0.5 + 0.4 * std::sin(kTwoPi * (phi + kLegOffset[k]));
  if (k < 8) {
    const Scalar leg = phi + kLegOffset[k - 4];
    return leg - std::floor(leg) < kDuty ? 1.0 : 0.0;
  }
  if (k == 8) return 0.5 + 0.05 * std::sin(2 * kTwoPi * phi);
  if (k == 9) return 0.5 + 0.05 * std::cos(kTwoPi * phi);
  const auto m = static_cast<Scalar>(k - 10);
  return 0.5 + 0.3 * std::sin(kTwoPi * ((1.0 + std::fmod(m, 3.0)) * phi + 0.137 * m));
}

/// Normalised range of sensor i at phase phi: the floor seen by a ray
/// further ahead for larger i, swayed by the gait.
inline Scalar floor_range(Index i, Index sensors, Scalar phi) {
  const Scalar base = 0.3 + 0.5 * (sensors > 1 ? static_cast<Scalar>(i) / static_cast<Scalar>(sensors - 1) : 0.0);
  return base + 0.05 * std::sin(kTwoPi * phi + 0.3 * static_cast<Scalar>(i));
}

/// Completed-phase records, stride after stride: column k is phase k mod n_p of
/// stride k / n_p. u = [1, x_j] with x_j the phase average of the features (with
/// sensor noise), y_j the normalised ranges; every 8th stride an obstacle
/// passes under the rays (nearer ranges on a band of cells).
struct PhaseRecords {
  Matrix inputs;  ///< (n_f + 1) x K
  Matrix ranges;  ///< n_s x K
  Index phases = 0;

  Index size() const noexcept { return inputs.cols(); }
  Index phase(Index k) const noexcept { return k % phases; }

  PhaseRecords(const GridShape& shape, Index strides, std::uint64_t seed = 42) : phases(shape.phases) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<Scalar> noise(0.0, 1.0);
    const Index count = strides * shape.phases;
    inputs.resize(shape.inputs(), count);
    ranges.resize(shape.sensors, count);
    constexpr int kSub = 8;  // ticks averaged per phase
    for (Index k = 0; k < count; ++k) {
      const Index stride = k / shape.phases;
      const Index j = k % shape.phases;
      inputs(0, k) = 1.0;
      for (Index f = 0; f < shape.features; ++f) {
        Scalar sum = 0;
        for (int s = 0; s < kSub; ++s) {
          const Scalar phi = (static_cast<Scalar>(j) + (s + 0.5) / kSub) / static_cast<Scalar>(shape.phases);
          sum += walk_feature(f, phi);
        }
        inputs(f + 1, k) = std::clamp(sum / kSub + 0.005 * noise(rng), 0.0, 1.0);
      }
      const Scalar phi = (static_cast<Scalar>(j) + 0.5) / static_cast<Scalar>(shape.phases);
      const bool obstacle = stride % 8 == 4;
      for (Index i = 0; i < shape.sensors; ++i) {
        Scalar y = floor_range(i, shape.sensors, phi) + 0.01 * noise(rng);
        // The obstacle is seen by far rays early in the stride and near rays later.
        const Index band = shape.sensors - 1 - i * shape.phases / (2 * std::max<Index>(shape.sensors, 1));
        if (obstacle && std::abs(j - band) <= 1) y -= 0.25;
        ranges(i, k) = std::clamp(y, 0.0, 1.0);
      }
    }
  }
};

/// Per-tick raw samples for the controller at 1 kHz: `strides` strides of
/// `ticks_per_stride` ticks; features as above, ranges in metres (0.05-0.55 m),
/// with noise; an obstacle every 4th stride.
struct TickSamples {
  Matrix features;  ///< n_f x K
  Matrix ranges;    ///< n_s x K

  Index size() const noexcept { return features.cols(); }

  TickSamples(const GridShape& shape, Index strides, Index ticks_per_stride, std::uint64_t seed = 7) {
    std::mt19937_64 rng(seed);
    std::normal_distribution<Scalar> noise(0.0, 1.0);
    const Index count = strides * ticks_per_stride;
    features.resize(shape.features, count);
    ranges.resize(shape.sensors, count);
    for (Index t = 0; t < count; ++t) {
      const Index stride = t / ticks_per_stride;
      const Scalar phi = static_cast<Scalar>(t % ticks_per_stride) / static_cast<Scalar>(ticks_per_stride);
      for (Index f = 0; f < shape.features; ++f) features(f, t) = walk_feature(f, phi) + 0.01 * noise(rng);
      const bool obstacle = stride % 4 == 2;
      for (Index i = 0; i < shape.sensors; ++i) {
        Scalar r = 0.05 + 0.5 * floor_range(i, shape.sensors, phi) + 0.005 * noise(rng);
        if (obstacle && std::abs(phi - 0.5) < 0.1) r -= 0.1;
        ranges(i, t) = std::max(r, 0.01);
      }
    }
  }
};

}  // namespace hurdle_bench
