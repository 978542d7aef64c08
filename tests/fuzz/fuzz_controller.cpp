// SPDX-License-Identifier: MIT
/// @file
/// libFuzzer harness: fuzzed configurations and sample streams through Controller::tick, and damaged state files through load_state.
//
// Two modes, chosen by the first byte's low bit:
//   stream: a configuration (policies, sizes, every Params field either kept,
//           scaled or replaced by 0 / -1 / NaN / +-Inf / huge / tiny) and then
//           a stream of ticks (features, ranges, dt, paw distance, stride
//           length, learning signals, gait and period changes, including NaN,
//           Inf and out-of-range values). ConfigError at construction is the
//           expected answer to a bad configuration; anything else thrown is a
//           bug. After the stream: no non-finite value anywhere in the learned
//           state (every visit_state member), finite set-points, counters that
//           add up, and a save -> load round trip that reproduces the bytes.
//   file:   a valid state file edited by the input (byte edits, truncation,
//           optionally a re-computed CRC so the edits reach the record parser)
//           and loaded. A refused file must leave the controller unchanged; an
//           accepted one must be finite, save back to the same bytes and keep
//           ticking without undefined behaviour.
// Any violated check calls __builtin_trap(), which libFuzzer reports as a crash.
#include <hurdle/hurdle.hpp>
#include <hurdle/hurdle.hpp>
#include <hurdle/io/state_file.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <type_traits>

namespace {

using hurdle::Index;
using hurdle::Scalar;
using hurdle::Vector;

[[noreturn]] void fail(const char* what, const char* detail = "") {
  std::fprintf(stderr, "hurdle fuzz check failed: %s %s\n", what, detail);
  __builtin_trap();
}

/// Reads the input front to back; past the end every read gives 0.
class Bytes {
 public:
  Bytes(const std::uint8_t* data, std::size_t size) : p_(data), end_(data + size) {}
  bool empty() const { return p_ >= end_; }
  std::size_t left() const { return empty() ? 0 : static_cast<std::size_t>(end_ - p_); }
  std::uint8_t u8() { return empty() ? 0 : *p_++; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  /// Uniform in [lo, hi] from 16 bits.
  Scalar uniform(Scalar lo, Scalar hi) { return lo + (hi - lo) * static_cast<Scalar>(u16()) / 65535.0; }
  /// Index in [lo, hi].
  Index index(Index lo, Index hi) { return lo + static_cast<Index>(u8()) % (hi - lo + 1); }

  /// One of the values that break careless code.
  Scalar special() {
    static constexpr Scalar kValues[] = {0.0,
                                         -0.0,
                                         -1.0,
                                         1.0,
                                         std::numeric_limits<Scalar>::quiet_NaN(),
                                         std::numeric_limits<Scalar>::infinity(),
                                         -std::numeric_limits<Scalar>::infinity(),
                                         1e300,
                                         -1e300,
                                         1e-300,
                                         std::numeric_limits<Scalar>::denorm_min(),
                                         std::numeric_limits<Scalar>::max(),
                                         1e6,
                                         2.0,
                                         0.5,
                                         1e-6};
    return kValues[u8() % (sizeof kValues / sizeof kValues[0])];
  }

  /// A configuration value: mostly the default, sometimes scaled, sometimes special.
  void tweak(Scalar& v) {
    const std::uint8_t k = u8();
    if (k < 176) return;
    if (k < 232) {
      v = v == 0 ? uniform(-1.0, 1.0) : v * uniform(0.05, 4.0);
    } else {
      v = special();
    }
  }
  void tweak(Index& v, Index lo, Index hi) {
    const std::uint8_t k = u8();
    if (k < 200) return;
    v = lo + static_cast<Index>(u8()) % (hi - lo + 1);
  }
  template <class E>
  void tweak_enum(E& e, int count) {
    const std::uint8_t k = u8();
    if (k < 200) return;
    e = static_cast<E>(static_cast<int>(u8()) % (count + 1));  // count itself is out of range
  }

 private:
  const std::uint8_t* p_;
  const std::uint8_t* end_;
};

template <class S>
void require_finite(const S& s, const char* where) {
  auto visit = [&](const char* name, const auto& member, auto&&...) {
    using T = std::decay_t<decltype(member)>;
    if constexpr (hurdle::io::is_eigen_dense<T>::value) {
      if (!member.allFinite()) fail(where, name);
    } else if constexpr (std::is_floating_point_v<T>) {
      if (!std::isfinite(member)) fail(where, name);
    }
  };
  s.visit_state(visit);
}

// ---- configuration ------------------------------------------------------------

void tweak_params(Bytes& b, hurdle::Lms::Params& p) {
  b.tweak(p.rate_divisor);
  b.tweak(p.calibration_samples, -1, 20);
  b.tweak(p.fixed_rate);
}
void tweak_params(Bytes& b, hurdle::Nlms::Params& p) {
  b.tweak(p.step);
  b.tweak(p.epsilon);
}
void tweak_params(Bytes& b, hurdle::Newton::Params& p) {
  b.tweak(p.forgetting);
  b.tweak(p.initial_inverse);
  b.tweak(p.regularization);
  b.tweak(p.max_rate);
}
void tweak_params(Bytes& b, hurdle::Rls::Params& p) {
  b.tweak(p.min_forgetting);
  b.tweak(p.initial_inverse);
  b.tweak(p.regularization);
}
void tweak_params(Bytes& b, hurdle::ConstantRate::Params& p) { b.tweak(p.scale); }
void tweak_params(Bytes& b, hurdle::ConfidenceRate::Params& p) {
  b.tweak(p.alpha1);
  if (b.u8() < 230) p.alpha2 = 1.0 - p.alpha1;  // mostly a valid pair
  b.tweak(p.window, -1, 30);
}
void tweak_bounds(Bytes& b, hurdle::GainBounds& g) {
  b.tweak(g.rate);
  b.tweak(g.max_gain);
  b.tweak(g.initial_gain);
  b.tweak(g.min_gain);
}
void tweak_params(Bytes& b, hurdle::GaussianGain::Params& p) {
  tweak_bounds(b, p.bounds);
  b.tweak(p.mean);
  b.tweak(p.sigma);
}
void tweak_params(Bytes& b, hurdle::ConfidenceGain::Params& p) { tweak_bounds(b, p.bounds); }

template <class C>
typename C::Params make_params(Bytes& b) {
  typename C::Params p;
  p.shape.sensors = b.index(1, 6);
  p.shape.phases = b.index(1, 12);
  p.shape.features = b.index(0, 5);
  if (b.u8() > 250) p.shape.sensors = b.index(-2, 0);
  b.tweak_enum(p.reflex_trigger, 3);
  if (b.u8() > 128) p.obstacle.reach = Vector::Constant(p.shape.sensors > 0 ? p.shape.sensors : 1, 0.001);
  b.tweak(p.stride_gain);
  b.tweak(p.stride_length);
  b.tweak(p.max_dt);
  b.tweak(p.min_range);
  b.tweak(p.max_range);
  b.tweak(p.max_feature);
  // Raw layer.
  b.tweak_enum(p.raw.range_scaling, 2);
  if (b.u8() > 200) p.raw.range_max = Vector::Constant(b.index(0, 6), b.uniform(0.0, 200.0));
  b.tweak(p.raw.range_floor);
  if (b.u8() > 200) p.raw.feature_offset = Vector::Constant(b.index(0, 5), b.uniform(-1.0, 1.0));
  if (b.u8() > 200) p.raw.feature_scale = Vector::Constant(b.index(0, 5), b.uniform(-0.5, 4.0));
  // Detection stage and its policies.
  tweak_params(b, p.detection.predictor);
  tweak_params(b, p.detection.rate);
  tweak_params(b, p.detection.gain);
  b.tweak(p.detection.threshold);
  b.tweak_enum(p.detection.polarity, 2);
  b.tweak(p.detection.warmup_iterations, -1, 40);
  // Learning map.
  auto& m = p.map;
  for (Scalar* v : {&m.tau_act, &m.tau_bl, &m.stm_time_scale, &m.stm_tau_rise, &m.stm_tau_decay, &m.stm_steepness,
                    &m.alpha_stm, &m.c, &m.cooldown})
    b.tweak(*v);
  // CPG and reflex.
  auto& c = p.cpg;
  for (Scalar* v : {&c.period, &c.gait.duty_factor, &c.gait.phase_relation, &c.alpha, &c.coupling, &c.logistic_slope,
                    &c.max_substep, &c.amplitude_time_constant, &c.gait_time_constant, &c.knee_smoothing})
    b.tweak(*v);
  b.tweak_enum(c.sequence, 2);
  b.tweak_enum(c.radius_compensation, 3);
  b.tweak_enum(c.frequency_switch, 2);
  b.tweak_enum(c.coupling_form, 2);
  b.tweak(c.reference_leg, -1, 4);
  for (Index i = 0; i < 4; ++i) {
    b.tweak(c.hip_amplitude(i));
    b.tweak(c.knee_amplitude(i));
    b.tweak(c.hip_offset(i));
  }
  b.tweak(p.reflex.leg, -1, 4);
  b.tweak(p.reflex.distance_factor);
  b.tweak(p.reflex.hip_boost);
  b.tweak(p.reflex.knee_boost);
  b.tweak(p.reflex.cooldown);
  return p;
}

// ---- stream mode --------------------------------------------------------------

template <class C>
void run_stream(Bytes& b) {
  const typename C::Params params = make_params<C>(b);
  C* made = nullptr;
  try {
    made = new C(params);
  } catch (const hurdle::ConfigError&) {
    return;  // the expected answer to a bad configuration
  }
  C& c = *made;
  const hurdle::GridShape shape = c.shape();
  Vector x = Vector::Zero(shape.features);
  Vector y = Vector::Zero(shape.sensors);
  Vector q = Vector::Zero(8);
  Vector wrong = Vector::Zero(shape.features + 1);
  hurdle::TickInput in;
  in.dt = 0.01;  // 100 Hz until the input says otherwise: a stride every ~6 op bytes
  Index counted[5] = {0, 0, 0, 0, 0};
  long ticks = 0;
  // Work budget, so that one input stays well under libFuzzer's timeout: a
  // tick costs ceil(dt / max_substep) RK4 sub-steps (10^6 with dt = 1 s and
  // the smallest max_substep, 1e-6 s).
  double substeps = 0;
  while (!b.empty() && ticks < 200000 && substeps < 1e5) {
    const std::uint8_t op = b.u8();
    const int repeat = 1 + (op >> 4);  // the same sample for up to 16 ticks: strides go by quickly
    // Sample: a stride-shaped signal with fuzzed offsets, or raw fuzz values.
    const Scalar phase = c.cpg().stride_phase();
    for (Index k = 0; k < x.size(); ++k) x(k) = std::cos(6.283185307179586 * (phase + 0.2 * static_cast<Scalar>(k)));
    for (Index i = 0; i < y.size(); ++i) y(i) = 1.0 + 0.5 * std::sin(6.283185307179586 * phase + static_cast<Scalar>(i));
    switch (op & 0x0F) {
      case 0: case 1: case 2: case 3: case 4: case 5:
        break;  // the plain signal
      case 6: if (x.size() > 0) x(b.index(0, 7) % x.size()) += b.uniform(-3.0, 3.0); break;
      case 7: y(b.index(0, 7) % y.size()) = b.uniform(0.0, 3.0); break;  // an obstacle or a gap
      case 8: if (x.size() > 0) x(b.index(0, 7) % x.size()) = b.special(); break;
      case 9: y(b.index(0, 7) % y.size()) = b.special(); break;
      case 10: in.dt = b.u8() < 128 ? b.uniform(0.0005, 0.02) : b.special(); break;
      case 11: in.obstacle_distance = b.u8() < 160 ? b.uniform(-0.1, 0.3) : b.special(); break;
      case 12: in.stride_length = b.u8() < 160 ? b.uniform(0.0, 0.2) : b.special(); break;
      case 13: (void)c.learning_signal(static_cast<int>(b.u8() % 5) - 2); break;
      case 14: {
        const std::uint8_t k = b.u8();
        if (k < 100) {
          (void)c.set_gait(hurdle::Gait{b.uniform(0.0, 1.0), b.uniform(0.0, 1.0)});  // tells the stage too
        } else if (k < 180) {
          (void)c.cpg().set_period(b.u8() < 200 ? b.uniform(0.2, 3.0) : b.special());
        } else if (k < 220) {
          (void)c.cpg().set_amplitudes(static_cast<Index>(b.u8() % 5), b.uniform(-0.1, 1.0), b.special());
        } else {
          (void)c.cpg().set_offsets(static_cast<Index>(b.u8() % 5), b.uniform(-1.0, 1.0), b.uniform(-1.0, 1.0));
        }
        break;
      }
      case 15:
        for (Index k = 0; k < x.size(); ++k) x(k) = b.uniform(-10.0, 10.0);
        for (Index i = 0; i < y.size(); ++i) y(i) = b.uniform(-1.0, 1000.0);
        break;
    }
    for (int r = 0; r < repeat; ++r, ++ticks) {
      if (std::isfinite(in.dt) && in.dt > 0) substeps += std::ceil(std::min(in.dt, 1.0) / params.cpg.max_substep);
      const bool wrong_size = (op & 0x0F) == 12 && r == 0 && (op >> 4) == 15;
      const hurdle::TickResult res = wrong_size ? c.tick(wrong, y, in, q) : c.tick(x, y, in, q);
      const int s = static_cast<int>(res.status);
      if (s < 0 || s > 4) fail("tick status out of range");
      ++counted[s];
      if (!q.allFinite()) fail("non-finite set-point");
      if (res.phase_completed && (res.completed_phase < 0 || res.completed_phase >= shape.phases))
        fail("completed phase out of range");
    }
    if ((ticks & 1023) == 0) require_finite(c, "learned state (during the stream)");
  }
  require_finite(c, "learned state");
  if (c.bad_ticks() != counted[static_cast<int>(hurdle::TickStatus::bad_dt)]) fail("bad_ticks count");
  if (c.out_of_range_samples() != counted[static_cast<int>(hurdle::TickStatus::out_of_range)])
    fail("out_of_range_samples count");
  if (c.rejected_samples() != counted[static_cast<int>(hurdle::TickStatus::rejected_sample)])
    fail("rejected_samples count");

  // The whole state saves and loads back to the same bytes.
  const std::string saved = hurdle::state_bytes(c);
  C copy(params);
  const hurdle::StateResult r = hurdle::load_state_bytes(copy, saved);
  if (!r.ok()) fail("round trip refused:", r.message.c_str());
  if (hurdle::state_bytes(copy) != saved) fail("round trip changed the state");
  delete made;
}

template <class P, class R>
void pick_gain(Bytes& b, std::uint8_t k) {
  // ConfidenceGain needs a rate with a confidence (detection.hpp refuses
  // ConstantRate with it), so the constant rate always gets the Gaussian gain.
  if constexpr (hurdle::rate_has_confidence_v<R>) {
    if (!(k & 1)) return run_stream<hurdle::Controller<P, R, hurdle::ConfidenceGain>>(b);
  }
  run_stream<hurdle::Controller<P, R, hurdle::GaussianGain>>(b);
}
template <class P>
void pick_rate(Bytes& b, std::uint8_t k) {
  if (k & 2) {
    pick_gain<P, hurdle::ConfidenceRate>(b, k);
  } else {
    pick_gain<P, hurdle::ConstantRate>(b, k);
  }
}
void stream_mode(Bytes& b) {
  const std::uint8_t k = b.u8();
  switch ((k >> 2) % 4) {
    case 0: pick_rate<hurdle::Lms>(b, k); break;
    case 1: pick_rate<hurdle::Nlms>(b, k); break;
    case 2: pick_rate<hurdle::Newton>(b, k); break;
    default: pick_rate<hurdle::Rls>(b, k); break;
  }
}

// ---- file mode ----------------------------------------------------------------

void file_mode(Bytes& b) {
  using C = hurdle::Controller<hurdle::Rls, hurdle::ConfidenceRate, hurdle::GaussianGain>;
  static const std::string valid = [] {
    C::Params p;
    p.shape = hurdle::GridShape{2, 3, 1};
    C c(p);
    Vector x = Vector::Constant(1, 0.2), y = Vector::Constant(2, 30.0), q = Vector::Zero(8);
    hurdle::TickInput in;
    in.dt = 0.01;
    for (int n = 0; n < 500; ++n) {
      x(0) = std::sin(0.05 * n);
      (void)c.tick(x, y, in, q);
    }
    return hurdle::state_bytes(c);
  }();
  C::Params p;
  p.shape = hurdle::GridShape{2, 3, 1};
  C c(p);
  const std::string before = hurdle::state_bytes(c);

  std::string file = valid;
  const std::uint8_t flags = b.u8();
  const int edits = b.u8() % 16;
  for (int e = 0; e < edits; ++e) {
    const std::size_t at = b.u16() % file.size();
    const std::uint8_t how = b.u8();
    if (how < 200) {
      file[at] = static_cast<char>(file[at] ^ b.u8());
    } else if (how < 230) {
      file.insert(at, 1, static_cast<char>(b.u8()));
    } else {
      file.erase(at, 1 + b.u8() % 16);
      if (file.size() < 8) file.resize(8, '\0');
    }
  }
  if (flags & 2) file.resize(b.u16() % (file.size() + 1));
  if ((flags & 4) && file.size() >= 4) {
    const std::uint32_t crc =
        hurdle::io::crc32(reinterpret_cast<const unsigned char*>(file.data()), file.size() - 4);
    for (int i = 0; i < 4; ++i) file[file.size() - 4 + i] = static_cast<char>((crc >> (8 * i)) & 0xFFu);
  }
  const hurdle::StateResult r = hurdle::load_state_bytes(c, file);
  if (r.ok()) {
    require_finite(c, "loaded state");
    if (hurdle::state_bytes(c) != file) fail("an accepted file does not save back to itself");
    // And it keeps running without undefined behaviour. Finite set-points are
    // required only of a file whose checksum was not forged: the loader checks
    // structure, finiteness, counts and indices, not the size of learned
    // values, so a deliberately edited and re-sealed file holding, say, an
    // amplitude of 1e300 may legitimately drive the set-points to infinity.
    Vector x = Vector::Constant(1, 0.1), y = Vector::Constant(2, 20.0), q = Vector::Zero(8);
    hurdle::TickInput in;
    for (int n = 0; n < 200; ++n) (void)c.tick(x, y, in, q);
    if (!(flags & 4) && !q.allFinite()) fail("non-finite set-point after loading an intact file");
  } else {
    if (r.message.empty()) fail("a refusal without a message");
    if (hurdle::state_bytes(c) != before) fail("a refused file changed the controller");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Bytes b(data, size);
  if (b.u8() & 1) {
    file_mode(b);
  } else {
    stream_mode(b);
  }
  return 0;
}
