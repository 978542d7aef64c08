// SPDX-License-Identifier: MIT
/// @file
/// The state file's bytes: header, member records, CRC-32, and the visitors that write and read the records (docs/state-file.md).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>

#include "hurdle/state_rule.hpp"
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

/// The state file format (docs/state-file.md). Every integer is
/// little-endian, every real an IEEE-754 binary64 stored as its 64-bit
/// pattern, little-endian.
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
inline constexpr std::uint32_t kStateFormatVersion = 2;
/// What changed in each version, for the refusal of an older file.
inline constexpr const char* kStateFormatHistory =
    "version 2 names every member by its place in the controller (\"detection.predictor.weights\")";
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

using hurdle::detail::is_eigen_dense;  // state_rule.hpp: a visited member that is an Eigen matrix or vector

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
  void operator()(const char* name, const T& member, StateRule = StateRule::finite) {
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

/// Visitor that reads the records into a controller's members, checking
/// every name, type, size and value; stops at the first problem.
///
/// Value rules, beyond the checksum (which catches accidental damage): every
/// real is finite, and every value obeys the StateRule its owner visits it
/// with (a count is a whole number in [0, 2^53], a phase index in [-1, n_p),
/// a confidence in [0, 1], ...). So even a file edited and re-sealed on
/// purpose cannot make a later tick convert an absurd count or index.
class StateReader {
 public:
  StateReader(const unsigned char* data, std::size_t size, Index phases = 0)
      : p_(data), end_(data + size), phases_(phases) {}

  template <class T>
  void operator()(const char* name, T& member, StateRule rule = StateRule::finite) {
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
          if (!read_element(name, member.coeffRef(r, c), rule)) return;
    } else {
      if (!read_kind(name, member_type_of<Plain>(), rows, cols)) return;
      if (rows != 1 || cols != 1) {
        return fail(StateStatus::layout_mismatch, std::string("member \"") + name + "\" is " + std::to_string(rows) +
                                                      " x " + std::to_string(cols) + ", expected a scalar");
      }
      read_element(name, member, rule);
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
  bool read_element(const char* name, T& v, StateRule rule) {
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
        if (!rule.admits(d, phases_)) {
          fail(StateStatus::invalid_value,
               std::string("member \"") + name + "\" holds " + std::to_string(d) + ", not " + rule.text());
          return false;
        }
        v = static_cast<T>(d);
      } else if constexpr (std::is_enum_v<T>) {
        // Any value of the underlying type is representable; the owner's
        // invalid_state() refuses one outside its enumerators after the load.
        v = static_cast<T>(static_cast<std::underlying_type_t<T>>(static_cast<long long>(bits)));
      } else {
        const auto value = static_cast<long long>(bits);
        if (!rule.admits(static_cast<double>(value), phases_)) {
          fail(StateStatus::invalid_value, std::string("member \"") + name + "\" holds " + std::to_string(value) +
                                               ", not " + rule.text());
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
}  // namespace hurdle
