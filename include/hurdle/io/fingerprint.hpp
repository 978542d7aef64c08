// SPDX-License-Identifier: MIT
/// @file
/// The parameter fingerprint of a state file: FNV-1a 64 over every parameter and policy name of a controller.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <cstring>
#include <type_traits>

#include "hurdle/controller.hpp"
#include "hurdle/cpg/hopf_cpg.hpp"
#include "hurdle/cpg/reflex.hpp"
#include "hurdle/detection.hpp"
#include "hurdle/learn/stm_map.hpp"
#include "hurdle/novelty/confidence_gain.hpp"
#include "hurdle/novelty/gaussian_gain.hpp"
#include "hurdle/predict/lms.hpp"
#include "hurdle/predict/newton.hpp"
#include "hurdle/predict/nlms.hpp"
#include "hurdle/predict/rate.hpp"
#include "hurdle/predict/rls.hpp"
#include "hurdle/raw/stride_divider.hpp"
#include "hurdle/types.hpp"

namespace hurdle::io {

/// FNV-1a 64-bit hash of a controller's configuration. Reals are hashed by
/// their bit pattern (-0 as +0), integers and enums as i64, vectors as their
/// size then their values, names as their length then their characters, so
/// two configurations hash alike only if every field is equal.
class Fingerprint {
 public:
  void bytes(const void* data, std::size_t size) noexcept {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < size; ++i) {
      hash_ ^= p[i];
      hash_ *= 0x100000001B3ull;
    }
  }
  void u64(std::uint64_t v) noexcept {
    unsigned char b[8];
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    bytes(b, 8);
  }
  void integer(long long v) noexcept { u64(static_cast<std::uint64_t>(v)); }
  void real(double v) noexcept {
    if (v == 0.0) v = 0.0;
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
  }
  template <class E, std::enable_if_t<std::is_enum_v<E>, int> = 0>
  void enumeration(E e) noexcept {
    integer(static_cast<long long>(static_cast<std::underlying_type_t<E>>(e)));
  }
  /// A field or policy name, so that reordered or different policies differ.
  void tag(const char* name) noexcept {
    const std::size_t n = std::strlen(name);
    u64(n);
    bytes(name, n);
  }
  template <class Derived>
  void values(const Eigen::DenseBase<Derived>& m) noexcept {
    integer(static_cast<long long>(m.rows()));
    integer(static_cast<long long>(m.cols()));
    for (Index c = 0; c < m.cols(); ++c)
      for (Index r = 0; r < m.rows(); ++r) real(static_cast<double>(m.derived().coeff(r, c)));
  }
  std::uint64_t value() const noexcept { return hash_; }

 private:
  std::uint64_t hash_ = 0xCBF29CE484222325ull;
};

// One overload per library Params type. A policy of your own needs one too:
// declare `void fingerprint_params(hurdle::io::Fingerprint&, const
// YourPolicy::Params&)` in your policy's namespace (found by ADL). Add every
// field; a field left out lets a file from a controller that differs in it load.

template <class T>
struct always_false : std::false_type {};

template <class T>
void fingerprint_params(Fingerprint&, const T&) {
  static_assert(always_false<T>::value,
                "hurdle::save_state/load_state: no fingerprint_params overload for this policy's Params; "
                "read hurdle/io/state_file.hpp (\"parameter fingerprints\")");
}

inline void fingerprint_params(Fingerprint& f, const Lms::Params& p) {
  f.tag("Lms");
  f.real(p.rate_divisor);
  f.integer(p.calibration_samples);
  f.real(p.fixed_rate);
}
inline void fingerprint_params(Fingerprint& f, const Nlms::Params& p) {
  f.tag("Nlms");
  f.real(p.step);
  f.real(p.epsilon);
}
inline void fingerprint_params(Fingerprint& f, const Newton::Params& p) {
  f.tag("Newton");
  f.real(p.forgetting);
  f.real(p.initial_inverse);
  f.real(p.regularization);
  f.real(p.max_rate);
}
inline void fingerprint_params(Fingerprint& f, const Rls::Params& p) {
  f.tag("Rls");
  f.real(p.min_forgetting);
  f.real(p.initial_inverse);
  f.real(p.regularization);
}
inline void fingerprint_params(Fingerprint& f, const ConstantRate::Params& p) {
  f.tag("ConstantRate");
  f.real(p.scale);
}
inline void fingerprint_params(Fingerprint& f, const ConfidenceRate::Params& p) {
  f.tag("ConfidenceRate");
  f.real(p.alpha1);
  f.real(p.alpha2);
  f.integer(p.window);
}
inline void fingerprint_params(Fingerprint& f, const GainBounds& b) {
  f.real(b.rate);
  f.real(b.max_gain);
  f.real(b.initial_gain);
  f.real(b.min_gain);
}
inline void fingerprint_params(Fingerprint& f, const GaussianGain::Params& p) {
  f.tag("GaussianGain");
  fingerprint_params(f, p.bounds);
  f.real(p.mean);
  f.real(p.sigma);
}
inline void fingerprint_params(Fingerprint& f, const ConfidenceGain::Params& p) {
  f.tag("ConfidenceGain");
  fingerprint_params(f, p.bounds);
}
inline void fingerprint_params(Fingerprint& f, const StmMap::Params& p) {
  f.tag("StmMap");
  f.real(p.tau_act);
  f.real(p.tau_bl);
  f.real(p.stm_time_scale);
  f.real(p.stm_tau_rise);
  f.real(p.stm_tau_decay);
  f.real(p.stm_steepness);
  f.real(p.alpha_stm);
  f.real(p.c);
  f.real(p.min_weight_norm);
  f.real(p.max_weight_norm);
  f.real(p.cooldown);
  f.real(p.memory_floor);
}
// A new StmMap::Params field must be fingerprinted above; this trips when
// one is added (the mirror has the fields listed above, so padding matches).
struct StmMapParamsFingerprinted {
  Scalar fields[12];
};
static_assert(sizeof(StmMap::Params) == sizeof(StmMapParamsFingerprinted), "fingerprint every StmMap::Params field");
inline void fingerprint_params(Fingerprint& f, const HopfCpg::Params& p) {
  f.tag("HopfCpg");
  f.real(p.period);
  f.real(p.gait.duty_factor);
  f.real(p.gait.phase_relation);
  f.enumeration(p.sequence);
  f.real(p.alpha);
  f.real(p.coupling);
  f.real(p.logistic_slope);
  f.enumeration(p.radius_compensation);
  f.enumeration(p.frequency_switch);
  f.enumeration(p.coupling_form);
  f.real(p.max_substep);
  f.real(p.amplitude_time_constant);
  f.real(p.gait_time_constant);
  f.real(p.knee_smoothing);
  f.integer(p.reference_leg);
  f.values(p.hip_amplitude);
  f.values(p.hip_offset);
  f.values(p.knee_amplitude);
  f.values(p.knee_offset);
  f.values(p.hip_sign);
}
inline void fingerprint_params(Fingerprint& f, const StepOverReflex::Params& p) {
  f.tag("StepOverReflex");
  f.integer(p.leg);
  f.real(p.distance_factor);
  f.real(p.hip_boost);
  f.real(p.knee_boost);
  f.real(p.cooldown);
  f.real(p.hip_hold);
  f.real(p.arming_hysteresis);
}
struct StepOverReflexParamsFingerprinted {
  Index leg;
  Scalar reals[6];
};
static_assert(sizeof(StepOverReflex::Params) == sizeof(StepOverReflexParamsFingerprinted),
              "fingerprint every StepOverReflex::Params field");
inline void fingerprint_params(Fingerprint& f, const StrideDivider::Params& p) {
  f.tag("StrideDivider");
  f.enumeration(p.range_scaling);
  f.values(p.range_max);
  f.real(p.range_floor);
  f.values(p.feature_offset);
  f.values(p.feature_scale);
}

/// The fingerprint of a whole controller configuration (every policy's
/// Params and the controller's own fields).
template <class P, class R, class G, class M, class C>
std::uint64_t fingerprint(const typename Controller<P, R, G, M, C>::Params& p) {
  Fingerprint f;
  f.tag("hurdle::Controller");
  f.integer(p.shape.sensors);
  f.integer(p.shape.phases);
  f.integer(p.shape.features);
  fingerprint_params(f, p.raw);
  fingerprint_params(f, p.detection.predictor);
  fingerprint_params(f, p.detection.rate);
  fingerprint_params(f, p.detection.gain);
  f.tag("DetectionStage");
  f.real(p.detection.threshold);
  f.enumeration(p.detection.polarity);
  f.integer(p.detection.warmup_iterations);
  fingerprint_params(f, p.map);
  fingerprint_params(f, p.cpg);
  fingerprint_params(f, p.reflex);
  f.tag("Controller");
  f.enumeration(p.reflex_trigger);
  f.integer(p.reflex_sensors);
  f.real(p.stride_gain);
  f.real(p.max_stride_modulation);
  f.integer(p.reflex_ignores_modulation ? 1 : 0);
  f.real(p.stride_length);
  f.real(p.max_dt);
  f.real(p.min_range);
  f.real(p.max_range);
  f.real(p.max_feature);
  return f.value();
}

}  // namespace hurdle::io
