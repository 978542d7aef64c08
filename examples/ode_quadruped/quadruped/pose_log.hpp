// SPDX-License-Identifier: MIT
/// @file
/// The pose log (--poses): every body's pose, the obstacle, rays, touches and learning events of a run, gzip'd.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "quadruped/trial.hpp"
#include "quadruped/world.hpp"

namespace quadruped {

/// What the log's header says about the run besides the robot and the world.
struct PoseRunInfo {
  std::string scenario;
  std::uint64_t seed = 0;
  double threshold = 0.0;  ///< detection threshold (Eq. 3.21), normalised units; 0 without a learner
  int phases = 0;          ///< n_p of the learner's grid; 0 without a learner
};

/// The brain's part of one tick, as the log records it.
struct PoseBrainSample {
  bool reflex = false;          ///< the fore-right leg is in its reflex swing
  double bl = 0.0;              ///< the map's output
  double stride_phase = 0.0;    ///< [0, 1)
  int completed_phase = -1;     ///< the phase this tick completed, -1 if none
  /// Detections o of the completed phase, one per sensor (nullptr without a learner).
  const double* detections = nullptr;
};

/// Writes docs/pose-log.md's format: a header with the robot's bodies and
/// geoms as ODE holds them, then frames at a fixed rate and events at the
/// tick they happen. Only reads the world, so a run with a log is the same
/// run as without. Not thread-safe; one per run.
class PoseLog {
 public:
  /// Opens `path` (gzip) and writes the header. `rate_hz` frames per
  /// simulated second, in (0, 1 / dt]. Throws std::runtime_error naming
  /// the file when it cannot be written.
  PoseLog(const std::string& path, double rate_hz, const World& world, const PoseRunInfo& info);
  ~PoseLog();
  PoseLog(const PoseLog&) = delete;
  PoseLog& operator=(const PoseLog&) = delete;

  /// Every tick, after the physics step: a frame when one is due, and the
  /// touch, reflex and detection events of this tick.
  void tick(double time, const PoseBrainSample& brain);
  /// Trial events, stamped with the world's time.
  void trial_start(const TrialStart& start);
  void signal(const TrialResult& trial);
  void trial_end(const TrialResult& trial);
  void stride(const StrideRecord& stride);
  /// Writes the end record (its counts let a reader tell a complete file
  /// from a cut one) and closes the file; the destructor does it too.
  void finish();

  const std::string& path() const { return path_; }
  long frames() const { return frames_; }
  int trials() const { return trials_; }
  int signals() const { return signals_; }

 private:
  void record(std::uint8_t type, const std::vector<unsigned char>& payload);
  void write_frame(double time, const PoseBrainSample& brain);

  std::string path_;
  std::vector<dBodyID> body_ids_;  ///< the header's bodies, in its order
  void* gz_ = nullptr;  // gzFile, kept out of the header so users need not include zlib.h
  const World& w_;
  double rate_;
  long next_frame_ = 0;  ///< index of the next frame due
  long frames_ = 0;
  int trials_ = 0, signals_ = 0;
  int trial_ = -1;
  std::array<std::uint8_t, kLegs> touch_now_{}, touch_seen_{};
  bool reflex_ = false;
  bool finished_ = false;
  std::vector<unsigned char> buf_;
};

/// Touch code of a paw: bit 0 base on the ground, 1 base on the obstacle,
/// 2 fore on the obstacle, 3 back on the obstacle, 4 fore on the ground, 5
/// back on the ground.
std::uint8_t touch_code(const PawTouch& t);

namespace detail {
template <class B, class = void>
struct has_controller : std::false_type {};
template <class B>
struct has_controller<B, std::void_t<decltype(std::declval<const B&>().last_tick()),
                                     decltype(std::declval<const B&>().controller())>> : std::true_type {};
template <class B, class = void>
struct has_inner : std::false_type {};
template <class B>
struct has_inner<B, std::void_t<decltype(std::declval<const B&>().inner())>> : std::true_type {};
}  // namespace detail

/// The corridor's observer that feeds a PoseLog from any brain (a bare CPG,
/// hurdle's controller, or a wrapper with inner()); it passes every hook on
/// to `next` as well, so a scenario keeps its own observer.
template <class Brain>
class PoseObserver : public CorridorObserver {
 public:
  PoseObserver(PoseLog& log, const Brain& brain, CorridorObserver* next) : log_(log), brain_(brain), next_(next) {}

  void on_tick(double t, const SensorFrame& s) override {
    if (next_ != nullptr) next_->on_tick(t, s);
    PoseBrainSample b;
    b.reflex = brain_.reflex_active();
    b.bl = brain_.bl();
    b.stride_phase = brain_.stride_phase();
    fill_detections(brain_, b);
    log_.tick(t, b);
  }
  void on_stride(const StrideRecord& r) override {
    if (next_ != nullptr) next_->on_stride(r);
    log_.stride(r);
  }
  void on_trial_start(const TrialStart& s) override {
    if (next_ != nullptr) next_->on_trial_start(s);
    log_.trial_start(s);
  }
  void on_signal(const TrialResult& r) override {
    if (next_ != nullptr) next_->on_signal(r);
    log_.signal(r);
  }
  void on_trial(const TrialResult& r) override {
    if (next_ != nullptr) next_->on_trial(r);
    log_.trial_end(r);
  }

 private:
  template <class B>
  void fill_detections(const B& b, PoseBrainSample& out) {
    if constexpr (detail::has_controller<B>::value) {
      const auto& r = b.last_tick();
      if (!r.phase_completed) return;
      const auto& c = b.controller();
      const auto j = r.completed_phase;
      const auto& o = c.detection().detections();
      const int ns = static_cast<int>(c.shape().sensors);
      det_.resize(static_cast<std::size_t>(ns));
      for (int i = 0; i < ns; ++i) det_[static_cast<std::size_t>(i)] = o(c.shape().cell(i, j));
      out.completed_phase = static_cast<int>(j);
      out.detections = det_.data();
    } else if constexpr (detail::has_inner<B>::value) {
      fill_detections(b.inner(), out);
    }
  }

  PoseLog& log_;
  const Brain& brain_;
  CorridorObserver* next_;
  std::vector<double> det_;
};

/// A scenario's optional pose log: nothing when `path` is empty, else the
/// log and its observer, installed on the corridor in front of `next`.
template <class Brain>
struct PoseRecording {
  template <class Corridor>
  PoseRecording(const std::string& path, double rate_hz, Corridor& corridor, const Brain& brain,
                CorridorObserver* next, const PoseRunInfo& info) {
    if (path.empty()) return;
    log = std::make_unique<PoseLog>(path, rate_hz, corridor.world(), info);
    observer = std::make_unique<PoseObserver<Brain>>(*log, brain, next);
    corridor.set_observer(observer.get());
  }
  /// Closes the log (its end record marks it complete).
  void finish() {
    if (log) log->finish();
  }
  std::unique_ptr<PoseLog> log;
  std::unique_ptr<PoseObserver<Brain>> observer;
};

}  // namespace quadruped
