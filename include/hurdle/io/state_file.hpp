// SPDX-License-Identifier: MIT
/// @file
/// Saving and loading a Controller's whole learned state in a versioned, checksummed binary file.
#pragma once

#include <Eigen/Core>

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#endif

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <istream>
#include <iterator>
#include <limits>
#include <ostream>
#include <string>
#include <type_traits>
#include <utility>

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

namespace hurdle {

/// Outcome of save_state / load_state. Anything but `ok` left the
/// controller exactly as it was.
enum class StateStatus {
  ok,
  io_error,             ///< the stream or file could not be read or written
  truncated,            ///< the file is shorter than its header says (or than a header)
  bad_magic,            ///< not a hurdle state file
  unsupported_version,  ///< written by a format version this build cannot read
  corrupt,              ///< checksum mismatch, trailing bytes or a malformed record
  shape_mismatch,       ///< saved for another grid (n_s, n_p, n_f)
  parameter_mismatch,   ///< saved by a controller with other parameters or policies
  layout_mismatch,      ///< a member's name, type or dimensions differ from this controller's
  invalid_value,        ///< a stored value is not finite (or a bool is not 0/1)
};

/// Status plus a message that says what was wrong, e.g. "truncated: 212 of
/// 9484 bytes". Converts to true on success.
struct StateResult {
  StateStatus status = StateStatus::ok;
  std::string message;

  bool ok() const noexcept { return status == StateStatus::ok; }
  explicit operator bool() const noexcept { return ok(); }
};

namespace io {

/// The state file format, version 1. Every integer is little-endian,
/// every real an IEEE-754 binary64 stored as its 64-bit pattern, little-endian.
///
///     offset size  field
///          0    8  magic "HURDLEST"
///          8    4  u32 format version (kStateFormatVersion)
///         12    4  u32 flags, 0
///         16   24  i64 n_s, n_p, n_f (GridShape)
///         40    8  u64 parameter fingerprint (FNV-1a 64 of every Params field
///                  and the policies' names, see fingerprint_params)
///         48    4  u32 member count
///         52    8  u64 byte length of the member records that follow
///         60       member records, in Controller::visit_state order:
///                    u16 name length, the name (ASCII, no terminator)
///                    u8  type (MemberType), u8 0
///                    i64 rows, i64 cols (1, 1 for a scalar)
///                    rows * cols values, column-major: f64 (8 bytes),
///                    i64 (8 bytes) or bool (1 byte, 0 or 1)
///        end    4  u32 CRC-32 (IEEE 802.3, reflected) of every byte before it
inline constexpr std::array<char, 8> kStateMagic = {'H', 'U', 'R', 'D', 'L', 'E', 'S', 'T'};
inline constexpr std::uint32_t kStateFormatVersion = 1;
inline constexpr std::size_t kStateHeaderSize = 60;
/// Files larger than this are refused before anything is read into memory.
inline constexpr std::uint64_t kMaxStateFileSize = std::uint64_t{1} << 32;

/// Element type of a member record.
enum class MemberType : std::uint8_t {
  real = 1,     ///< floating point, stored as f64
  integer = 2,  ///< signed or unsigned integer, stored as i64
  boolean = 3,  ///< bool, one byte 0 or 1
  enumeration = 4,  ///< an enum, its underlying value stored as i64
};

/// CRC-32 (polynomial 0xEDB88320, reflected, init and final xor 0xFFFFFFFF),
/// the checksum of zlib and PNG; detects every single-bit and every burst
/// error up to 32 bits. Call with crc = 0 for the first block.
inline std::uint32_t crc32(const unsigned char* data, std::size_t size, std::uint32_t crc = 0) noexcept {
  struct Table {
    std::uint32_t v[256];
    constexpr Table() : v() {
      for (std::uint32_t i = 0; i < 256; ++i) {
        std::uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
        v[i] = c;
      }
    }
  };
  static constexpr Table table{};
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = table.v[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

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

// ---- parameter fingerprints ------------------------------------------------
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

// ---- member records ----------------------------------------------------------

template <class T, class = void>
struct is_eigen_dense : std::false_type {};
template <class T>
struct is_eigen_dense<T, std::enable_if_t<std::is_base_of_v<Eigen::DenseBase<T>, T>>> : std::true_type {};

/// Element type and how one element is stored.
template <class T>
constexpr MemberType member_type_of() noexcept {
  if constexpr (std::is_same_v<T, bool>) {
    return MemberType::boolean;
  } else if constexpr (std::is_enum_v<T>) {
    return MemberType::enumeration;
  } else if constexpr (std::is_floating_point_v<T>) {
    return MemberType::real;
  } else {
    static_assert(std::is_integral_v<T>,
                  "hurdle state files store reals, integers, bools, enums and Eigen matrices of those only "
                  "(read hurdle/io/state_file.hpp)");
    return MemberType::integer;
  }
}

inline void put_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>(static_cast<unsigned char>(v >> (8 * i))));
}
inline void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>(static_cast<unsigned char>(v >> (8 * i))));
}

/// Appends one element's bytes.
template <class T>
void put_element(std::string& out, const T& v) {
  if constexpr (std::is_same_v<T, bool>) {
    out.push_back(v ? '\1' : '\0');
  } else if constexpr (std::is_enum_v<T>) {
    put_u64(out, static_cast<std::uint64_t>(static_cast<long long>(static_cast<std::underlying_type_t<T>>(v))));
  } else if constexpr (std::is_floating_point_v<T>) {
    const double d = static_cast<double>(v);
    std::uint64_t bits = 0;
    std::memcpy(&bits, &d, sizeof bits);
    put_u64(out, bits);
  } else {
    put_u64(out, static_cast<std::uint64_t>(static_cast<long long>(v)));
  }
}

/// Visitor that serialises every member into a record.
class StateWriter {
 public:
  explicit StateWriter(std::string& out) : out_(out) {}

  template <class T>
  void operator()(const char* name, const T& member) {
    using Plain = std::remove_cv_t<T>;
    const std::size_t n = std::strlen(name);
    out_.push_back(static_cast<char>(n & 0xFFu));
    out_.push_back(static_cast<char>((n >> 8) & 0xFFu));
    out_.append(name, n);
    if constexpr (is_eigen_dense<Plain>::value) {
      using Element = typename Plain::Scalar;
      out_.push_back(static_cast<char>(member_type_of<Element>()));
      out_.push_back('\0');
      put_u64(out_, static_cast<std::uint64_t>(member.rows()));
      put_u64(out_, static_cast<std::uint64_t>(member.cols()));
      for (Index c = 0; c < member.cols(); ++c)
        for (Index r = 0; r < member.rows(); ++r) put_element(out_, member.coeff(r, c));
    } else {
      out_.push_back(static_cast<char>(member_type_of<Plain>()));
      out_.push_back('\0');
      put_u64(out_, 1);
      put_u64(out_, 1);
      put_element(out_, member);
    }
    ++count_;
  }

  std::uint32_t count() const noexcept { return count_; }

 private:
  std::string& out_;
  std::uint32_t count_ = 0;
};

/// True if `name` ends with `suffix`.
inline bool ends_with(const char* name, const char* suffix) noexcept {
  const std::size_t n = std::strlen(name);
  const std::size_t k = std::strlen(suffix);
  return n >= k && std::strcmp(name + n - k, suffix) == 0;
}

/// Visitor that reads the records into a controller's members, checking
/// every name, type, size and value; stops at the first problem.
///
/// Value rules, beyond the checksum (which catches accidental damage): every
/// real is finite; the iteration counts kept as reals (members named
/// *.calibrated, *.updates, *.iterations) are whole numbers in [0, 2^53];
/// every integer is >= 0, except the raw layer's bin and completed phase,
/// which are in [-1, n_p); the reflex state is one of its three values. So
/// even a file edited and re-sealed on purpose cannot make a later tick
/// convert an absurd count or index.
class StateReader {
 public:
  StateReader(const unsigned char* data, std::size_t size, Index phases = 0)
      : p_(data), end_(data + size), phases_(phases) {}

  template <class T>
  void operator()(const char* name, T& member) {
    if (!result_.ok()) return;
    using Plain = std::remove_cv_t<T>;
    ++index_;
    std::string stored;
    if (!read_name(stored)) return;
    if (stored != name) {
      return fail(StateStatus::layout_mismatch,
                  "member " + std::to_string(index_) + " is \"" + stored + "\", expected \"" + name + "\"");
    }
    std::uint64_t rows = 0;
    std::uint64_t cols = 0;
    if constexpr (is_eigen_dense<Plain>::value) {
      using Element = typename Plain::Scalar;
      if (!read_kind(name, member_type_of<Element>(), rows, cols)) return;
      if (rows != static_cast<std::uint64_t>(member.rows()) || cols != static_cast<std::uint64_t>(member.cols())) {
        return fail(StateStatus::layout_mismatch, std::string("member \"") + name + "\" is " + std::to_string(rows) +
                                                      " x " + std::to_string(cols) + ", expected " +
                                                      std::to_string(member.rows()) + " x " +
                                                      std::to_string(member.cols()));
      }
      for (Index c = 0; c < member.cols(); ++c)
        for (Index r = 0; r < member.rows(); ++r)
          if (!read_element(name, member.coeffRef(r, c))) return;
    } else {
      if (!read_kind(name, member_type_of<Plain>(), rows, cols)) return;
      if (rows != 1 || cols != 1) {
        return fail(StateStatus::layout_mismatch, std::string("member \"") + name + "\" is " + std::to_string(rows) +
                                                      " x " + std::to_string(cols) + ", expected a scalar");
      }
      read_element(name, member);
    }
  }

  const StateResult& result() const noexcept { return result_; }
  std::size_t members() const noexcept { return index_; }
  std::size_t remaining() const noexcept { return static_cast<std::size_t>(end_ - p_); }

 private:
  void fail(StateStatus status, std::string message) {
    if (result_.ok()) result_ = {status, std::move(message)};
  }

  bool take(std::size_t n, const char* what) {
    if (remaining() < n) {
      fail(StateStatus::corrupt, std::string("member records end inside ") + what);
      return false;
    }
    return true;
  }

  std::uint64_t get_u64() noexcept {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p_[i]) << (8 * i);
    p_ += 8;
    return v;
  }

  bool read_name(std::string& name) {
    if (!take(2, "a member name")) return false;
    const std::size_t n = static_cast<std::size_t>(p_[0]) | (static_cast<std::size_t>(p_[1]) << 8);
    p_ += 2;
    if (!take(n, "a member name")) return false;
    name.assign(reinterpret_cast<const char*>(p_), n);
    p_ += n;
    return true;
  }

  bool read_kind(const char* name, MemberType expected, std::uint64_t& rows, std::uint64_t& cols) {
    if (!take(18, "a member header")) return false;
    const auto type = static_cast<MemberType>(p_[0]);
    const unsigned reserved = p_[1];
    p_ += 2;
    rows = get_u64();
    cols = get_u64();
    if (type != expected || reserved != 0) {
      fail(StateStatus::layout_mismatch, std::string("member \"") + name + "\" has type " +
                                             std::to_string(static_cast<unsigned>(type)) + ", expected " +
                                             std::to_string(static_cast<unsigned>(expected)));
      return false;
    }
    return true;
  }

  template <class T>
  bool read_element(const char* name, T& v) {
    if constexpr (std::is_same_v<T, bool>) {
      if (!take(1, "a value")) return false;
      const unsigned b = *p_++;
      if (b > 1) {
        fail(StateStatus::invalid_value, std::string("member \"") + name + "\" holds a bool that is not 0 or 1");
        return false;
      }
      v = b == 1;
    } else {
      if (!take(8, "a value")) return false;
      const std::uint64_t bits = get_u64();
      if constexpr (std::is_floating_point_v<T>) {
        double d = 0;
        std::memcpy(&d, &bits, sizeof d);
        if (!std::isfinite(d)) {
          fail(StateStatus::invalid_value, std::string("member \"") + name + "\" holds a non-finite value");
          return false;
        }
        if ((ends_with(name, ".calibrated") || ends_with(name, ".updates") || ends_with(name, ".iterations")) &&
            !(d >= 0.0 && d <= 9007199254740992.0 && d == std::floor(d))) {
          fail(StateStatus::invalid_value,
               std::string("member \"") + name + "\" holds a count that is not a whole number in [0, 2^53]");
          return false;
        }
        v = static_cast<T>(d);
      } else if constexpr (std::is_enum_v<T>) {
        const auto value = static_cast<long long>(bits);
        if constexpr (std::is_same_v<T, StepOverReflex::State>) {
          if (value < static_cast<long long>(StepOverReflex::State::kIdle) ||
              value > static_cast<long long>(StepOverReflex::State::kActive)) {
            fail(StateStatus::invalid_value, std::string("member \"") + name + "\" holds an unknown reflex state");
            return false;
          }
        }
        v = static_cast<T>(static_cast<std::underlying_type_t<T>>(value));
      } else {
        const auto value = static_cast<long long>(bits);
        const bool phase_index = ends_with(name, "raw.bin") || ends_with(name, "raw.completed_phase");
        const bool ok = phase_index ? (value >= -1 && value < static_cast<long long>(phases_)) : value >= 0;
        if (!ok) {
          fail(StateStatus::invalid_value, std::string("member \"") + name + "\" holds " + std::to_string(value) +
                                               (phase_index ? ", not a phase in [-1, n_p)" : ", below 0"));
          return false;
        }
        v = static_cast<T>(value);
      }
    }
    return true;
  }

  const unsigned char* p_;
  const unsigned char* end_;
  Index phases_;
  std::size_t index_ = 0;
  StateResult result_;
};

/// Range rules for loaded members, as the constructors and update calls
/// keep them: counts >= 0, confidences and mean errors in [0, 1], gains
/// > 0. Records the first member that breaks one (name and bound).
struct RangeCheck {
  std::string bad;
  template <class T>
  void operator()(const char* name, const T& m) {
    if (!bad.empty()) return;
    const std::string n(name);
    const auto ends = [&](const char* s) {
      const std::size_t k = std::strlen(s);
      return n.size() >= k && n.compare(n.size() - k, k, s) == 0;
    };
    const bool count = ends(".iterations") || ends(".updates") || ends(".calibrated") || ends("ticks") ||
                       ends("samples") || ends("signals") || ends("phases") || ends("records") || ends(".eta");
    const bool unit = n == "rate.confidence" || n == "rate.mean_error";
    const bool positive = n == "gain.gains";
    if (!count && !unit && !positive) return;
    const auto check = [&](double v) {
      if (count && !(v >= 0)) bad = n + " (>= 0)";
      if (unit && !(v >= 0 && v <= 1)) bad = n + " (in [0, 1])";
      if (positive && !(v > 0)) bad = n + " (> 0)";
    };
    if constexpr (is_eigen_dense<T>::value) {
      for (Index i = 0; i < m.size() && bad.empty(); ++i) check(static_cast<double>(m.data()[i]));
    } else if constexpr (std::is_arithmetic_v<T>) {
      check(static_cast<double>(m));
    }
  }
};

template <class T, class = void>
struct has_invalid_state : std::false_type {};
template <class T>
struct has_invalid_state<T, std::void_t<decltype(std::declval<const T&>().invalid_state())>> : std::true_type {};

/// The first loaded member out of range, "" if none (RangeCheck, then the
/// CPG's and the reflex's own invalid_state()).
template <class Ctl>
std::string out_of_range_member(Ctl& scratch) {
  RangeCheck rc;
  scratch.visit_state(rc);
  if (!rc.bad.empty()) return rc.bad;
  if constexpr (has_invalid_state<typename Ctl::Cpg>::value) {
    if (const char* bad = scratch.cpg().invalid_state()) return bad;
  }
  if (const char* bad = scratch.reflex().invalid_state()) return bad;
  return {};
}

inline std::uint64_t get_u64_at(const unsigned char* p) noexcept {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  return v;
}
inline std::uint32_t get_u32_at(const unsigned char* p) noexcept {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

inline std::string shape_string(long long s, long long p, long long f) {
  return std::to_string(s) + " sensors x " + std::to_string(p) + " phases, " + std::to_string(f) + " features";
}

}  // namespace io

/// The state file of a controller, as bytes (see io::kStateMagic for the
/// layout). Deterministic: equal states give equal bytes.
template <class P, class R, class G, class M, class C>
std::string state_bytes(const Controller<P, R, G, M, C>& controller) {
  std::string out;
  out.append(io::kStateMagic.data(), io::kStateMagic.size());
  io::put_u32(out, io::kStateFormatVersion);
  io::put_u32(out, 0);
  const GridShape& shape = controller.shape();
  io::put_u64(out, static_cast<std::uint64_t>(shape.sensors));
  io::put_u64(out, static_cast<std::uint64_t>(shape.phases));
  io::put_u64(out, static_cast<std::uint64_t>(shape.features));
  io::put_u64(out, io::fingerprint<P, R, G, M, C>(controller.params()));
  const std::size_t count_at = out.size();
  io::put_u32(out, 0);
  io::put_u64(out, 0);
  io::StateWriter writer(out);
  controller.visit_state(writer);
  const std::uint64_t payload = out.size() - io::kStateHeaderSize;
  for (int i = 0; i < 4; ++i) out[count_at + i] = static_cast<char>((writer.count() >> (8 * i)) & 0xFFu);
  for (int i = 0; i < 8; ++i) out[count_at + 4 + i] = static_cast<char>((payload >> (8 * i)) & 0xFFu);
  io::put_u32(out, io::crc32(reinterpret_cast<const unsigned char*>(out.data()), out.size()));
  return out;
}

/// Writes the controller's whole learned state (every visit_state member of
/// every policy, the raw layer's phase in progress, the CPG's oscillators
/// and filters, the reflex and the counters) to `out`.
template <class P, class R, class G, class M, class C>
StateResult save_state(const Controller<P, R, G, M, C>& controller, std::ostream& out) {
  const std::string bytes = state_bytes(controller);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  if (!out) return {StateStatus::io_error, "save_state: the stream failed while writing"};
  return {};
}

/// Loads a state written by save_state / state_bytes. Everything is checked
/// first, into a copy of the controller: the magic, the format version, the
/// exact length, the CRC-32, the grid shape, the parameter fingerprint (a
/// file from a controller with other Params or policies is refused), every
/// member's name, type and dimensions, and every value (io::StateReader's
/// rules: finite reals, whole non-negative counts, indices in range). Only
/// if all of it passes is the copy moved into `controller`; on any error
/// the controller is unchanged and the result says what was wrong.
/// The CRC catches accidental damage (every single-bit error, every burst up
/// to 32 bits); it is not a signature. A file edited on purpose and re-sealed
/// loads if it obeys the value rules, and the sizes of learned values (a
/// weight of 1e300, say) are not bounded, so load state only from files you trust.
template <class P, class R, class G, class M, class C>
StateResult load_state_bytes(Controller<P, R, G, M, C>& controller, const std::string& bytes) {
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  const std::size_t size = bytes.size();
  if (size < io::kStateHeaderSize + 4) {
    // A prefix of the magic is a truncated file; anything else is not ours.
    const std::size_t n = size < io::kStateMagic.size() ? size : io::kStateMagic.size();
    if (std::memcmp(bytes.data(), io::kStateMagic.data(), n) != 0) {
      return {StateStatus::bad_magic, "load_state: not a hurdle state file (bad magic)"};
    }
    return {StateStatus::truncated, "load_state: truncated: " + std::to_string(size) + " bytes, shorter than the " +
                                        std::to_string(io::kStateHeaderSize + 4) + "-byte header and checksum"};
  }
  if (std::memcmp(bytes.data(), io::kStateMagic.data(), io::kStateMagic.size()) != 0) {
    return {StateStatus::bad_magic, "load_state: not a hurdle state file (bad magic)"};
  }
  const std::uint32_t version = io::get_u32_at(data + 8);
  if (version != io::kStateFormatVersion) {
    return {StateStatus::unsupported_version, "load_state: format version " + std::to_string(version) +
                                                  ", this build reads version " +
                                                  std::to_string(io::kStateFormatVersion)};
  }
  const std::uint64_t payload = io::get_u64_at(data + 52);
  if (payload > io::kMaxStateFileSize) {
    return {StateStatus::corrupt, "load_state: corrupt header (member section of " + std::to_string(payload) +
                                      " bytes)"};
  }
  const std::uint64_t expected = io::kStateHeaderSize + payload + 4;
  if (size < expected) {
    return {StateStatus::truncated, "load_state: truncated: " + std::to_string(size) + " of " +
                                        std::to_string(expected) + " bytes"};
  }
  if (size > expected) {
    return {StateStatus::corrupt, "load_state: " + std::to_string(size - expected) + " trailing bytes after the " +
                                      std::to_string(expected) + "-byte state"};
  }
  const std::uint32_t stored_crc = io::get_u32_at(data + size - 4);
  const std::uint32_t crc = io::crc32(data, size - 4);
  if (stored_crc != crc) {
    return {StateStatus::corrupt, "load_state: checksum mismatch (CRC-32 stored " + std::to_string(stored_crc) +
                                      ", computed " + std::to_string(crc) + "): the file is corrupt"};
  }
  if (io::get_u32_at(data + 12) != 0) {
    return {StateStatus::unsupported_version, "load_state: unknown format flags"};
  }
  const auto fs = static_cast<long long>(io::get_u64_at(data + 16));
  const auto fp = static_cast<long long>(io::get_u64_at(data + 24));
  const auto ff = static_cast<long long>(io::get_u64_at(data + 32));
  const GridShape& shape = controller.shape();
  if (fs != shape.sensors || fp != shape.phases || ff != shape.features) {
    return {StateStatus::shape_mismatch, "load_state: the file is for " + io::shape_string(fs, fp, ff) +
                                             ", the controller has " +
                                             io::shape_string(shape.sensors, shape.phases, shape.features)};
  }
  if (io::get_u64_at(data + 40) != io::fingerprint<P, R, G, M, C>(controller.params())) {
    return {StateStatus::parameter_mismatch,
            "load_state: parameter fingerprint mismatch: the file was saved by a controller with other "
            "parameters or policies"};
  }
  const std::uint32_t count = io::get_u32_at(data + 48);

  Controller<P, R, G, M, C> scratch = controller;
  io::StateReader reader(data + io::kStateHeaderSize, static_cast<std::size_t>(payload), shape.phases);
  scratch.visit_state(reader);
  if (!reader.result().ok()) {
    StateResult r = reader.result();
    r.message = "load_state: " + r.message;
    return r;
  }
  if (reader.members() != count) {
    return {StateStatus::layout_mismatch, "load_state: the file has " + std::to_string(count) +
                                              " members, the controller " + std::to_string(reader.members())};
  }
  if (reader.remaining() != 0) {
    return {StateStatus::corrupt,
            "load_state: " + std::to_string(reader.remaining()) + " unread bytes after the last member"};
  }
  // A checksum proves the bytes are the writer's, not that the values are
  // ones a constructor would accept (a re-sealed file with duty factor 0).
  if (const std::string bad = io::out_of_range_member(scratch); !bad.empty()) {
    return {StateStatus::invalid_value, "load_state: " + bad + " out of range"};
  }
  controller = std::move(scratch);
  return {};
}

/// Reads the header, checks it and the declared length against this
/// controller's own state, then reads exactly that many bytes more and
/// checks that the stream ends there (see load_state_bytes). A huge or
/// foreign stream is refused after at most kStateHeaderSize + 1 bytes
/// past what this controller's state takes, and nothing larger than that
/// state is ever allocated.
template <class P, class R, class G, class M, class C>
StateResult load_state(Controller<P, R, G, M, C>& controller, std::istream& in) {
  std::string bytes(io::kStateHeaderSize, '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (in.bad()) return {StateStatus::io_error, "load_state: the stream failed while reading"};
  bytes.resize(static_cast<std::size_t>(in.gcount()));
  if (bytes.size() < io::kStateHeaderSize) return load_state_bytes(controller, bytes);  // names the fault
  const auto* head = reinterpret_cast<const unsigned char*>(bytes.data());
  if (std::memcmp(head, io::kStateMagic.data(), io::kStateMagic.size()) != 0 ||
      io::get_u32_at(head + 8) != io::kStateFormatVersion) {
    return load_state_bytes(controller, bytes);  // bad magic or version, from the header alone
  }
  // This controller's state has a fixed length (its layout is its shape's).
  const std::uint64_t own = state_bytes(controller).size() - io::kStateHeaderSize - 4;
  const std::uint64_t payload = io::get_u64_at(head + 52);
  if (payload != own) {
    return {StateStatus::layout_mismatch, "load_state: the header declares a member section of " +
                                              std::to_string(payload) + " bytes, this controller's is " +
                                              std::to_string(own)};
  }
  bytes.resize(static_cast<std::size_t>(io::kStateHeaderSize + payload + 4));
  in.read(bytes.data() + io::kStateHeaderSize, static_cast<std::streamsize>(payload + 4));
  if (in.bad()) return {StateStatus::io_error, "load_state: the stream failed while reading"};
  const auto got = static_cast<std::size_t>(in.gcount());
  if (got < payload + 4) {
    bytes.resize(io::kStateHeaderSize + got);
    return load_state_bytes(controller, bytes);  // truncated, with the sizes
  }
  if (in.peek() != std::char_traits<char>::eof()) {
    return {StateStatus::corrupt, "load_state: trailing bytes after the " + std::to_string(bytes.size()) +
                                      "-byte state"};
  }
  return load_state_bytes(controller, bytes);
}

/// Saves to `path` through a temporary file renamed over it, so a crash
/// while saving never leaves a half-written state at `path`. POSIX: the
/// temporary is created exclusively next to `path` (mkstemp: O_CREAT |
/// O_EXCL, a unique name, mode 0600, so no existing file or symlink is
/// followed or overwritten), written, fsync'ed, renamed over `path`, and
/// the directory is fsync'ed so the rename itself is durable.
template <class P, class R, class G, class M, class C>
StateResult save_state_file(const Controller<P, R, G, M, C>& controller, const std::string& path) {
  const std::string bytes = state_bytes(controller);
#if defined(__unix__) || defined(__APPLE__)
  std::string tmp = path + ".tmp.XXXXXX";
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) return {StateStatus::io_error, "save_state_file: cannot create a temporary file next to " + path};
  const auto fail = [&](const std::string& what) {
    ::close(fd);
    ::unlink(tmp.c_str());
    return StateResult{StateStatus::io_error, "save_state_file: " + what};
  };
  for (std::size_t done = 0; done < bytes.size();) {
    const ::ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return fail("cannot write " + tmp);
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) return fail("cannot fsync " + tmp);
  if (::close(fd) != 0) {
    ::unlink(tmp.c_str());
    return {StateStatus::io_error, "save_state_file: cannot close " + tmp};
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    ::unlink(tmp.c_str());
    return {StateStatus::io_error, "save_state_file: cannot rename " + tmp + " to " + path};
  }
  const std::size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (dfd < 0) return {StateStatus::io_error, "save_state_file: saved, but cannot open " + dir + " to fsync it"};
  const int synced = ::fsync(dfd);
  ::close(dfd);
  if (synced != 0) return {StateStatus::io_error, "save_state_file: saved, but cannot fsync " + dir};
  return {};
#else
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) return {StateStatus::io_error, "save_state_file: cannot open " + tmp + " for writing"};
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::remove(tmp.c_str());
      return {StateStatus::io_error, "save_state_file: cannot write " + tmp};
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return {StateStatus::io_error, "save_state_file: cannot rename " + tmp + " to " + path};
  }
  return {};
#endif
}

/// Loads from the file at `path` (see load_state_bytes).
template <class P, class R, class G, class M, class C>
StateResult load_state_file(Controller<P, R, G, M, C>& controller, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {StateStatus::io_error, "load_state_file: cannot open " + path};
  StateResult r = load_state(controller, in);
  if (!r.ok()) r.message += " (" + path + ")";
  return r;
}

}  // namespace hurdle
