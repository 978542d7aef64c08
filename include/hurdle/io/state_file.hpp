// SPDX-License-Identifier: MIT
/// @file
/// Saving and loading a Controller's whole learned state (docs/state-file.md).
#pragma once

#if defined(__unix__) || defined(__APPLE__)
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#endif

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <istream>
#include <iterator>
#include <ostream>
#include <string>
#include <type_traits>
#include <utility>

#include "hurdle/io/fingerprint.hpp"
#include "hurdle/io/format.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// The state file of a controller, as bytes (see io::kStateMagic for the
/// layout). Deterministic: equal states give equal bytes.
template <class Ctl>
std::string state_bytes(const Ctl& controller) {
  std::string out;
  out.append(io::kStateMagic.data(), io::kStateMagic.size());
  io::put_u32(out, io::kStateFormatVersion);
  io::put_u32(out, 0);
  const GridShape& shape = controller.shape();
  io::put_u64(out, static_cast<std::uint64_t>(shape.sensors));
  io::put_u64(out, static_cast<std::uint64_t>(shape.phases));
  io::put_u64(out, static_cast<std::uint64_t>(shape.features));
  io::put_u64(out, io::fingerprint(controller.params()));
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
template <class Ctl>
StateResult save_state(const Ctl& controller, std::ostream& out) {
  const std::string bytes = state_bytes(controller);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.flush();
  if (!out) return {StateStatus::io_error, "save_state: the stream failed while writing"};
  return {};
}

/// A controller, for these functions, is anything with shape(), params()
/// (whose visit_params describes every parameter), visit_state(visitor)
/// and, optionally, invalid_state(): hurdle::Controller for any policies.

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
template <class Ctl>
StateResult load_state_bytes(Ctl& controller, const std::string& bytes) {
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
    return {StateStatus::unsupported_version,
            "load_state: format version " + std::to_string(version) + ", this build reads version " +
                std::to_string(io::kStateFormatVersion) + " only (" + io::kStateFormatHistory +
                "); the state must be learned again"};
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
  if (io::get_u64_at(data + 40) != io::fingerprint(controller.params())) {
    return {StateStatus::parameter_mismatch,
            "load_state: parameter fingerprint mismatch: the file was saved by a controller with other "
            "parameters or policies"};
  }
  const std::uint32_t count = io::get_u32_at(data + 48);

  Ctl scratch = controller;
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
  if constexpr (has_invalid_state_v<Ctl>) {
    if (const char* bad = scratch.invalid_state()) {
      return {StateStatus::invalid_value, std::string("load_state: ") + bad + " out of range"};
    }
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
template <class Ctl>
StateResult load_state(Ctl& controller, std::istream& in) {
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
template <class Ctl>
StateResult save_state_file(const Ctl& controller, const std::string& path) {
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
template <class Ctl>
StateResult load_state_file(Ctl& controller, const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {StateStatus::io_error, "load_state_file: cannot open " + path};
  StateResult r = load_state(controller, in);
  if (!r.ok()) r.message += " (" + path + ")";
  return r;
}

}  // namespace hurdle
