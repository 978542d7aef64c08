// SPDX-License-Identifier: MIT
/// @file
/// State files: layout, round trip, save -> load -> continue bit for bit, and rejection of every damaged or foreign file.
#include <hurdle/hurdle.hpp>
#include <hurdle/io/state_file.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/status.hpp"
#include "support/catch.hpp"

namespace {

using hurdle::ConfidenceGain;
using hurdle::ConfidenceRate;
using hurdle::ConstantRate;
using hurdle::Controller;
using hurdle::GaussianGain;
using hurdle::GridShape;
using hurdle::HopfCpg;
using hurdle::Index;
using hurdle::Lms;
using hurdle::Newton;
using hurdle::Nlms;
using hurdle::Rls;
using hurdle::Scalar;
using hurdle::StateStatus;
using hurdle::StmMap;
using hurdle::TickInput;
using hurdle::TickStatus;
using hurdle::Vector;

constexpr Scalar kTwoPi = 6.283185307179586;

/// A noisy walking stream read off the controller's own stride phase: hip
/// features, ranges that bob with the stride, an obstacle (nearer ranges on
/// the first two sensors) every 7th stride, a paw distance that arms the
/// reflex now and then, learning signals and a varying dt.
class Stream {
 public:
  Stream(Index sensors, Index features, unsigned seed)
      : rng_(seed), x_(Vector::Zero(features)), y_(Vector::Zero(sensors)), q_(Vector::Zero(8)) {}

  template <class C>
  hurdle::TickResult step(C& c) {
    const Scalar phase = c.cpg().stride_phase();
    const Scalar t = static_cast<Scalar>(n_) * 0.01;
    const long stride = static_cast<long>(t);
    for (Index k = 0; k < x_.size(); ++k) {
      x_(k) = 0.3 * std::cos(kTwoPi * (phase + 0.25 * static_cast<Scalar>(k))) + 0.005 * gauss_(rng_);
    }
    for (Index i = 0; i < y_.size(); ++i) {
      Scalar y = 40.0 + 30.0 * static_cast<Scalar>(i) / static_cast<Scalar>(y_.size()) +
                 5.0 * std::sin(2.0 * kTwoPi * phase + 0.3 * static_cast<Scalar>(i));
      if (stride % 7 == 6 && i < 2 && phase > 0.3 && phase < 0.5) y -= 20.0;
      y_(i) = y * (1.0 + 0.01 * gauss_(rng_));
    }
    TickInput in;
    in.dt = 0.004 + 0.002 * static_cast<Scalar>(n_ % 4);
    in.obstacle_distance = (n_ % 900) < 40 ? 0.05 : std::numeric_limits<Scalar>::quiet_NaN();
    if (n_ % 600 == 300) (void)c.learning_signal((n_ / 600) % 2 == 0 ? 1 : -1);
    ++n_;
    return c.tick(x_, y_, in, q_);
  }

  const Vector& targets() const { return q_; }

 private:
  std::mt19937 rng_;
  std::normal_distribution<Scalar> gauss_{0.0, 1.0};
  Vector x_, y_, q_;
  long n_ = 0;
};

template <class C>
typename C::Params small_params() {
  typename C::Params p;
  p.shape = GridShape{3, 8, 2};
  return p;
}

bool bitwise_equal(const Vector& a, const Vector& b) {
  return a.size() == b.size() &&
         std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(Scalar)) == 0;
}

std::uint32_t u32_at(const std::string& s, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}
std::uint64_t u64_at(const std::string& s, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}
void set_u32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + i] = static_cast<char>((v >> (8 * i)) & 0xFFu);
}
void set_u64(std::string& s, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) s[at + i] = static_cast<char>((v >> (8 * i)) & 0xFFu);
}
/// Rewrites the trailing CRC so that only the deliberate edit is wrong.
void reseal(std::string& s) {
  set_u32(s, s.size() - 4,
          hurdle::io::crc32(reinterpret_cast<const unsigned char*>(s.data()), s.size() - 4));
}

/// Offset of the first value of the member record called `name`.
std::size_t value_offset(const std::string& s, const std::string& name) {
  std::size_t at = hurdle::io::kStateHeaderSize;
  while (at + 2 <= s.size() - 4) {
    const std::size_t n = static_cast<unsigned char>(s[at]) | (static_cast<std::size_t>(static_cast<unsigned char>(s[at + 1])) << 8);
    const std::string stored = s.substr(at + 2, n);
    const auto type = static_cast<unsigned char>(s[at + 2 + n]);
    const std::uint64_t rows = u64_at(s, at + 4 + n);
    const std::uint64_t cols = u64_at(s, at + 12 + n);
    const std::size_t values = at + 20 + n;
    if (stored == name) return values;
    at = values + static_cast<std::size_t>(rows * cols) * (type == 3 ? 1 : 8);
  }
  FAIL("no member " << name);
  return 0;
}

template <class C>
void check_round_trip_and_continue() {
  const auto params = small_params<C>();
  C original(params);
  Stream stream(params.shape.sensors, params.shape.features, 11);
  for (int n = 0; n < 3210; ++n) (void)stream.step(original);  // ~16 strides, stops mid-phase
  REQUIRE(original.detection().iterations().sum() > 50);

  std::stringstream file;
  REQUIRE(hurdle::save_state(original, file).ok());
  const std::string saved = file.str();

  C restored(params);  // a fresh process: nothing learned
  REQUIRE(hurdle::state_bytes(restored) != saved);
  const hurdle::StateResult r = hurdle::load_state(restored, file);
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK(hurdle::state_bytes(restored) == saved);

  // Both now see the same future: set-points and state stay bit-identical.
  Stream a(params.shape.sensors, params.shape.features, 99);
  Stream b(params.shape.sensors, params.shape.features, 99);
  Index phases = 0;
  for (int n = 0; n < 4000; ++n) {
    const auto ra = a.step(original);
    const auto rb = b.step(restored);
    REQUIRE(ra.status == rb.status);
    REQUIRE(ra.phase_completed == rb.phase_completed);
    phases += ra.phase_completed ? 1 : 0;
    REQUIRE(bitwise_equal(a.targets(), b.targets()));
  }
  CHECK(phases > 100);
  CHECK(original.reflex().fired_count() > 0);
  CHECK(hurdle::state_bytes(original) == hurdle::state_bytes(restored));
}

}  // namespace

namespace user {
/// A CPG policy of one's own, with its own Params (derived from HopfCpg's):
/// its name and visit_params are all that io needs of it.
class SlowCpg {
 public:
  static constexpr const char* name = "SlowCpg";
  struct Params : hurdle::HopfCpg::Params {
    Scalar slowdown = 1.0;

    template <class P, class V, hurdle::detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      using Base = std::conditional_t<std::is_const_v<P>, const hurdle::HopfCpg::Params, hurdle::HopfCpg::Params>;
      visit_params(static_cast<Base&>(p), v);
      v(hurdle::ParamInfo{"slowdown", "", "how much slower the CPG's time runs", "", hurdle::Bounds::above(0)},
        p.slowdown);
    }
  };
  explicit SlowCpg(const Params& p) : cpg_(p), slowdown_(p.slowdown) {}
  hurdle::Status step(Scalar dt) noexcept { return cpg_.step(dt / slowdown_); }
  Scalar stride_phase() const noexcept { return cpg_.stride_phase(); }
  bool in_swing(Index leg) const noexcept { return cpg_.in_swing(leg); }
  hurdle::Status joint_targets(hurdle::VectorView q) const noexcept { return cpg_.joint_targets(q); }
  hurdle::Status set_stride_modulation(Scalar a) noexcept { return cpg_.set_stride_modulation(a); }
  hurdle::Status set_leg_boost(Index leg, Scalar hip, Scalar knee) noexcept { return cpg_.set_leg_boost(leg, hip, knee); }
  template <class V>
  void visit_state(V&& v) {
    cpg_.visit_state(v);
  }
  template <class V>
  void visit_state(V&& v) const {
    cpg_.visit_state(v);
  }

 private:
  hurdle::HopfCpg cpg_;
  Scalar slowdown_;
};

}  // namespace user

TEST_CASE("a policy of one's own takes part through its name and visit_params", "[io]") {
  using C = Controller<Lms, ConfidenceRate, GaussianGain, StmMap, user::SlowCpg>;
  auto p = small_params<C>();
  p.cpg.slowdown = 1.5;
  C a(p);
  Stream s(3, 2, 3);
  for (int n = 0; n < 800; ++n) (void)s.step(a);
  const std::string file = hurdle::state_bytes(a);
  C b(p);
  CHECK(hurdle::load_state_bytes(b, file).ok());
  CHECK(hurdle::state_bytes(b) == file);
  auto q = p;
  q.cpg.slowdown = 2.0;  // differs only in the policy's own field
  C other(q);
  CHECK(hurdle::load_state_bytes(other, file).status == StateStatus::parameter_mismatch);
}

TEST_CASE("CRC-32 and FNV-1a 64 match their published check values", "[io]") {
  const char* digits = "123456789";
  CHECK(hurdle::io::crc32(reinterpret_cast<const unsigned char*>(digits), 9) == 0xCBF43926u);
  CHECK(hurdle::io::crc32(nullptr, 0) == 0u);
  hurdle::io::Fingerprint empty;
  CHECK(empty.value() == 0xCBF29CE484222325ull);
  hurdle::io::Fingerprint a;
  a.bytes("a", 1);
  CHECK(a.value() == 0xAF63DC4C8601EC8Cull);
  hurdle::io::Fingerprint zero, negative_zero;
  zero.real(0.0);
  negative_zero.real(-0.0);
  CHECK(zero.value() == negative_zero.value());
}

TEST_CASE("the state file has the documented layout", "[io]") {
  using C = Controller<>;
  C c(small_params<C>());
  Stream s(3, 2, 1);
  for (int n = 0; n < 500; ++n) (void)s.step(c);
  const std::string f = hurdle::state_bytes(c);
  CHECK(f.substr(0, 8) == "HURDLEST");
  CHECK(u32_at(f, 8) == 2u);
  CHECK(u32_at(f, 12) == 0u);
  CHECK(u64_at(f, 16) == 3u);
  CHECK(u64_at(f, 24) == 8u);
  CHECK(u64_at(f, 32) == 2u);
  CHECK(u64_at(f, 52) == f.size() - 64);
  CHECK(u32_at(f, f.size() - 4) ==
        hurdle::io::crc32(reinterpret_cast<const unsigned char*>(f.data()), f.size() - 4));

  // Members are the controller's visit_state, in order, with their types and sizes.
  std::uint32_t members = 0;
  auto count = [&](const char*, const auto&, auto&&...) { ++members; };
  c.visit_state(count);
  CHECK(u32_at(f, 48) == members);
  // detection.predictor.weights is (n_f + 1) x cells = 3 x 24 reals, and holds the weights.
  const std::size_t w = value_offset(f, "detection.predictor.weights");
  CHECK(static_cast<unsigned char>(f[w - 18]) == 1);  // MemberType::real
  CHECK(u64_at(f, w - 16) == 3u);
  CHECK(u64_at(f, w - 8) == 24u);
  const auto& weights = c.detection().predictor().weights();
  REQUIRE(weights.cwiseAbs().maxCoeff() > 0);
  for (Index k = 0; k < weights.size(); ++k) {
    Scalar v = 0;
    const std::uint64_t bits = u64_at(f, w + 8 * static_cast<std::size_t>(k));
    std::memcpy(&v, &bits, sizeof v);
    CHECK(v == weights.data()[k]);
  }
  // The reflex, a bool and a counter are in it too.
  CHECK(u64_at(f, value_offset(f, "ticks")) == 500u);
  CHECK(static_cast<unsigned char>(f[value_offset(f, "reflex.was_in_swing") - 18]) == 3);
}

TEST_CASE("save, load into a fresh controller, continue: bit-identical to never stopping", "[io]") {
  SECTION("Lms, confidence rate, Gaussian gain") { check_round_trip_and_continue<Controller<Lms, ConfidenceRate, GaussianGain>>(); }
  SECTION("Lms, confidence rate, confidence gain") { check_round_trip_and_continue<Controller<Lms, ConfidenceRate, ConfidenceGain>>(); }
  SECTION("Nlms, confidence rate, confidence gain") { check_round_trip_and_continue<Controller<Nlms, ConfidenceRate, ConfidenceGain>>(); }
  SECTION("Newton, confidence rate, Gaussian gain") { check_round_trip_and_continue<Controller<Newton, ConfidenceRate, GaussianGain>>(); }
  SECTION("Newton, constant rate, Gaussian gain") { check_round_trip_and_continue<Controller<Newton, ConstantRate, GaussianGain>>(); }
  SECTION("Rls, confidence rate, Gaussian gain") { check_round_trip_and_continue<Controller<Rls, ConfidenceRate, GaussianGain>>(); }
  SECTION("Rls, confidence rate, confidence gain") { check_round_trip_and_continue<Controller<Rls, ConfidenceRate, ConfidenceGain>>(); }
}

TEST_CASE("file-path save and load", "[io]") {
  using C = Controller<>;
  C c(small_params<C>());
  Stream s(3, 2, 5);
  for (int n = 0; n < 1500; ++n) (void)s.step(c);
  const std::string path = "hurdle_test_io_state.bin";
  REQUIRE(hurdle::save_state_file(c, path).ok());
  C d(small_params<C>());
  const auto r = hurdle::load_state_file(d, path);
  INFO(r.message);
  REQUIRE(r.ok());
  CHECK(hurdle::state_bytes(d) == hurdle::state_bytes(c));
  std::remove(path.c_str());

  const auto missing = hurdle::load_state_file(d, "no/such/dir/state.bin");
  CHECK(missing.status == StateStatus::io_error);
  CHECK(missing.message.find("no/such/dir/state.bin") != std::string::npos);
  CHECK(hurdle::save_state_file(c, "no/such/dir/state.bin").status == StateStatus::io_error);
  CHECK(hurdle::state_bytes(d) == hurdle::state_bytes(c));
}

TEST_CASE("every truncation of a state file is rejected and leaves the controller unchanged", "[io]") {
  using C = Controller<Newton, ConfidenceRate, GaussianGain>;
  C source(small_params<C>());
  Stream s(3, 2, 21);
  for (int n = 0; n < 2000; ++n) (void)s.step(source);
  const std::string file = hurdle::state_bytes(source);

  C target(small_params<C>());
  Stream t(3, 2, 22);
  for (int n = 0; n < 700; ++n) (void)t.step(target);
  const std::string before = hurdle::state_bytes(target);
  REQUIRE(before != file);

  std::size_t rejected = 0;
  for (std::size_t len = 0; len < file.size(); ++len) {
    std::istringstream in(file.substr(0, len));
    const auto r = hurdle::load_state(target, in);
    if (!r.ok()) ++rejected;
    if (r.status != StateStatus::truncated) {
      INFO("length " << len << ": " << r.message);
      CHECK(r.status == StateStatus::truncated);
    }
  }
  CHECK(rejected == file.size());
  CHECK(hurdle::state_bytes(target) == before);
  WARN("truncations rejected: " << rejected << " of " << file.size());

  // One byte too many is refused as well.
  const auto longer = hurdle::load_state_bytes(target, file + '\0');
  CHECK(longer.status == StateStatus::corrupt);
  CHECK(hurdle::state_bytes(target) == before);
  // And the intact file loads.
  CHECK(hurdle::load_state_bytes(target, file).ok());
  CHECK(hurdle::state_bytes(target) == file);
}

TEST_CASE("single-bit flips of a state file are rejected and leave the controller unchanged", "[io]") {
  using C = Controller<Rls, ConfidenceRate, ConfidenceGain>;
  C source(small_params<C>());
  Stream s(3, 2, 31);
  for (int n = 0; n < 2000; ++n) (void)s.step(source);
  const std::string file = hurdle::state_bytes(source);

  C target(small_params<C>());
  const std::string before = hurdle::state_bytes(target);

  // Every bit of the header and of the CRC, then a spread sample of the rest.
  std::vector<std::size_t> bits;
  for (std::size_t b = 0; b < 8 * hurdle::io::kStateHeaderSize; ++b) bits.push_back(b);
  for (std::size_t b = 8 * (file.size() - 4); b < 8 * file.size(); ++b) bits.push_back(b);
  std::mt19937 rng(7);
  std::uniform_int_distribution<std::size_t> any(8 * hurdle::io::kStateHeaderSize, 8 * (file.size() - 4) - 1);
  for (int k = 0; k < 3000; ++k) bits.push_back(any(rng));

  std::size_t rejected = 0;
  for (const std::size_t b : bits) {
    std::string damaged = file;
    damaged[b / 8] = static_cast<char>(damaged[b / 8] ^ (1 << (b % 8)));
    const auto r = hurdle::load_state_bytes(target, damaged);
    if (!r.ok()) ++rejected;
    if (r.ok()) {
      FAIL_CHECK("bit " << b << " flipped and still loaded");
    }
  }
  CHECK(rejected == bits.size());
  CHECK(hurdle::state_bytes(target) == before);
  WARN("single-bit flips rejected: " << rejected << " of " << bits.size());
}

TEST_CASE("a file from another configuration or a damaged record is refused by name", "[io]") {
  using C = Controller<>;
  C source(small_params<C>());
  Stream s(3, 2, 41);
  for (int n = 0; n < 1000; ++n) (void)s.step(source);
  const std::string file = hurdle::state_bytes(source);

  auto expect_refused = [&](auto& target, const std::string& bytes, StateStatus status, const char* word) {
    const std::string before = hurdle::state_bytes(target);
    const auto r = hurdle::load_state_bytes(target, bytes);
    INFO(r.message);
    CHECK(r.status == status);
    CHECK(r.message.find(word) != std::string::npos);
    CHECK(hurdle::state_bytes(target) == before);
  };

  SECTION("another grid") {
    auto p = small_params<C>();
    p.shape = GridShape{4, 8, 2};
    C other(p);
    expect_refused(other, file, StateStatus::shape_mismatch, "3 sensors x 8 phases, 2 features");
  }
  SECTION("another parameter value") {
    auto p = small_params<C>();
    p.detection.threshold = 0.11;
    C other(p);
    expect_refused(other, file, StateStatus::parameter_mismatch, "fingerprint");
    auto q = small_params<C>();
    q.cpg.period = 1.01;
    C other_cpg(q);
    expect_refused(other_cpg, file, StateStatus::parameter_mismatch, "fingerprint");
    auto m = small_params<C>();
    m.raw.feature_scale = Vector::Constant(2, 2.0);
    C other_raw(m);
    expect_refused(other_raw, file, StateStatus::parameter_mismatch, "fingerprint");
  }
  SECTION("another policy") {
    using G = Controller<Lms, ConfidenceRate, ConfidenceGain>;
    G other(small_params<G>());
    expect_refused(other, file, StateStatus::parameter_mismatch, "policies");
  }
  SECTION("not a state file") {
    C target(small_params<C>());
    std::string bytes = file;
    bytes[0] = 'X';
    expect_refused(target, bytes, StateStatus::bad_magic, "magic");
    expect_refused(target, "hello", StateStatus::bad_magic, "magic");
    expect_refused(target, "", StateStatus::truncated, "truncated");
  }
  SECTION("a newer format version") {
    C target(small_params<C>());
    std::string bytes = file;
    set_u32(bytes, 8, 3);
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::unsupported_version, "version 3");
  }
  SECTION("a version 1 file, from before the member names' one scheme") {
    C target(small_params<C>());
    std::string bytes = file;
    set_u32(bytes, 8, 1);
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::unsupported_version, "learned again");
  }
  SECTION("a renamed member, even with a valid checksum") {
    C target(small_params<C>());
    std::string bytes = file;
    const std::size_t at = value_offset(bytes, "detection.gain.gains") - 18 - std::strlen("detection.gain.gains");
    bytes[at] = 'G';
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::layout_mismatch, "\"Getection.gain.gains\"");
  }
  SECTION("a member of another size, even with a valid checksum") {
    C target(small_params<C>());
    std::string bytes = file;
    const std::size_t at = value_offset(bytes, "cpg.x");
    set_u64(bytes, at - 16, 2);  // rows 4 -> 2: the records after it no longer line up
    set_u64(bytes, at - 8, 2);
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::layout_mismatch, "expected 4 x 1");
  }
  SECTION("a NaN in the learned state, even with a valid checksum") {
    C target(small_params<C>());
    std::string bytes = file;
    const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
    std::uint64_t bits = 0;
    std::memcpy(&bits, &nan, sizeof bits);
    set_u64(bytes, value_offset(bytes, "detection.predictor.weights") + 8, bits);
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::invalid_value, "detection.predictor.weights");
  }
  SECTION("an absurd count or index, even with a valid checksum") {
    C target(small_params<C>());
    auto with_real = [&](const char* name, Scalar v) {
      std::string bytes = file;
      std::uint64_t bits = 0;
      std::memcpy(&bits, &v, sizeof bits);
      set_u64(bytes, value_offset(bytes, name), bits);
      reseal(bytes);
      return bytes;
    };
    expect_refused(target, with_real("detection.rate.iterations", 2.7e241), StateStatus::invalid_value,
                   "detection.rate.iterations");
    expect_refused(target, with_real("detection.predictor.calibrated", -1.0), StateStatus::invalid_value,
                   "detection.predictor.calibrated");
    expect_refused(target, with_real("detection.iterations", 2.5), StateStatus::invalid_value, "whole number");
    std::string bytes = file;
    set_u64(bytes, value_offset(bytes, "raw.bin"), 8);  // n_p = 8
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::invalid_value, "raw.bin");
    bytes = file;
    set_u64(bytes, value_offset(bytes, "ticks"), static_cast<std::uint64_t>(-5));
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::invalid_value, "\"ticks\" holds -5");
    bytes = file;
    set_u64(bytes, value_offset(bytes, "reflex.state"), 3);
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::invalid_value, "reflex.state");
  }
  SECTION("a bool that is neither 0 nor 1") {
    C target(small_params<C>());
    std::string bytes = file;
    bytes[value_offset(bytes, "reflex.was_in_swing")] = 2;
    reseal(bytes);
    expect_refused(target, bytes, StateStatus::invalid_value, "reflex.was_in_swing");
  }
}

TEST_CASE("a failing output stream is reported", "[io]") {
  using C = Controller<>;
  C c(small_params<C>());
  std::ostringstream out;
  out.setstate(std::ios::badbit);
  const auto r = hurdle::save_state(c, out);
  CHECK(r.status == StateStatus::io_error);
  CHECK_FALSE(static_cast<bool>(r));
}
