// SPDX-License-Identifier: MIT
/// @file
/// A synthetic stride signal: range readings and features that repeat every
/// stride with noise, obstacle spikes in chosen strides and a change of
/// pattern (a gait change) at a chosen stride.
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "hurdle/types.hpp"

namespace hurdle_test {

using hurdle::Index;
using hurdle::Scalar;
using hurdle::Vector;

/// One stride phase as the raw layer would publish it.
struct PhaseSample {
  Index stride = 0;
  Index phase = 0;
  Vector inputs;  ///< [1, x_j]: 4 hip angles (rad) and 4 base touches (0/1)
  Vector ranges;  ///< n_s normalised ranges in [0, 1]
  bool spiked = false;
};

/// Gait-like pattern: the hips swing sinusoidally with the gait's leg
/// phases; a leg touches while its hip is in the stance part of the cycle;
/// the ranges follow the body's bobbing, which depends on the gait.
struct SyntheticGait {
  Scalar duty = 0.75;
  Scalar phase_relation = 0.75;
  Scalar hip_amplitude = 0.3;  // rad
  Scalar bob_amplitude = 0.06;  // normalised range units
  Scalar bob_harmonic = 2.0;    // bobs per stride
};

struct SyntheticStride {
  Index sensors = 10;
  Index phases = 16;
  Scalar noise = 0.01;         ///< relative noise of each range value
  Scalar spike_depth = 0.3;    ///< drop of a range value at an obstacle (nearer surface)
  Index spike_width = 3;       ///< sensors hit in a spiked stride
  std::vector<Index> spike_strides;
  Index change_stride = -1;    ///< stride at which `after` replaces `before`; -1 = never
  SyntheticGait before{};
  SyntheticGait after{0.5, 0.5, 0.4, 0.1, 1.0};
  unsigned seed = 1;

  static constexpr Index features = 8;

  /// The cells an obstacle covers in a spiked stride: sensor i at phase
  /// first_phase + i (the obstacle slides towards the robot as it walks).
  Index spike_sensor_first = 3;
  Index spike_phase_first = 4;
  bool is_spiked_cell(Index i, Index j) const {
    return i >= spike_sensor_first && i < spike_sensor_first + spike_width &&
           j == spike_phase_first + (i - spike_sensor_first);
  }

  bool is_spike_stride(Index s) const {
    for (Index k : spike_strides) if (k == s) return true;
    return false;
  }

  /// Calls f(PhaseSample) for every phase of `strides` strides.
  template <class F>
  void generate(Index strides, F&& f) const {
    std::mt19937 rng(seed);
    std::normal_distribution<Scalar> gauss(0.0, 1.0);
    const Scalar two_pi = 6.283185307179586;
    const Scalar leg_phase[4] = {0.0, 0.5, 0.0, 0.5};  // plus phase_relation on the hind legs
    PhaseSample sample;
    sample.inputs = Vector::Zero(features + 1);
    sample.ranges = Vector::Zero(sensors);
    for (Index s = 0; s < strides; ++s) {
      const SyntheticGait& g = (change_stride >= 0 && s >= change_stride) ? after : before;
      for (Index j = 0; j < phases; ++j) {
        const Scalar t = (static_cast<Scalar>(j) + 0.5) / static_cast<Scalar>(phases);
        sample.stride = s;
        sample.phase = j;
        sample.inputs(0) = 1.0;
        for (int leg = 0; leg < 4; ++leg) {
          Scalar psi = leg_phase[leg] + (leg >= 2 ? g.phase_relation : 0.0);
          Scalar local = t - psi;
          local -= std::floor(local);
          sample.inputs(1 + leg) = g.hip_amplitude * std::cos(two_pi * local) + 0.005 * gauss(rng);
          sample.inputs(5 + leg) = local < g.duty ? 1.0 : 0.0;
        }
        sample.spiked = false;
        for (Index i = 0; i < sensors; ++i) {
          const Scalar base = 0.25 + 0.6 * static_cast<Scalar>(i) / static_cast<Scalar>(sensors);
          Scalar y = base + g.bob_amplitude * std::sin(two_pi * g.bob_harmonic * t + 0.3 * static_cast<Scalar>(i));
          if (is_spike_stride(s) && is_spiked_cell(i, j)) {
            y -= spike_depth;
            sample.spiked = true;
          }
          sample.ranges(i) = y * (1.0 + noise * gauss(rng));
        }
        f(sample);
      }
    }
  }
};

}  // namespace hurdle_test
