// SPDX-License-Identifier: MIT
/// @file
/// Detection runs: one walk's phase samples fed to several detection stages side by side.
#pragma once

#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <hurdle/types.hpp>
#include <nlohmann/json.hpp>

#include "quadruped/scenario.hpp"

namespace quadruped {

/// One detection stage fed with the walk's phase samples, type-erased so
/// that stages with different policies sit in one list (not a hot path).
struct SideStage {
  virtual ~SideStage() = default;
  virtual void update(hurdle::Index j, hurdle::ConstVectorView u, hurdle::ConstVectorView y) = 0;
  virtual const hurdle::Vector& predictions() const = 0;
  virtual const hurdle::Vector& errors() const = 0;
  virtual const hurdle::Vector& rates() const = 0;
  virtual const hurdle::Vector& detections() const = 0;
  virtual const hurdle::Vector& confidence() const = 0;
  virtual const hurdle::Vector& gains() const = 0;
  virtual void gait_changed() = 0;  ///< DetectionStage::gait_changed
  std::string name, predictor, schedule, gain;
};

/// The predictor/schedule comparison of Figs. 5.5-5.14 (and beyond: NLMS, RLS).
std::vector<std::unique_ptr<SideStage>> predictor_stages(const hurdle::GridShape& shape, const LearnerSettings& ls);

/// The gain comparison of Figs. 5.15-5.16: LMS with the confidence rate.
std::vector<std::unique_ptr<SideStage>> gain_stages(const hurdle::GridShape& shape, const LearnerSettings& ls);

/// A phase sample as one stage saw it.
struct PhaseRecord {
  int stride = 0, phase = 0;
  std::vector<double> d, o;
  std::vector<char> hit;  ///< the ray met the obstacle during the phase
};

/// What happens at the start of stride k of a detection run (k counts from
/// the first stride of the warm-up).
struct StreamPlan {
  std::string name;
  int strides = 120;
  std::function<const char*(int k)> gait;  ///< "walk", "slow-walk", "trot" or nullptr to keep
  std::function<bool(int k)> approach;     ///< place an obstacle ahead at this stride
  double place_distance = 0.45;            ///< m ahead of the fore-right paw
  double remove_distance = 0.04;           ///< m: the obstacle is taken away here, before any contact
};

/// What a detection run hands to its judge.
struct StreamRun {
  double L = 0.0;
  Timing timing{};
  bool fell = false;
  int approaches = 0;
  int contacts = 0;  ///< approaches in which the robot touched the obstacle before it was removed
  std::vector<std::pair<int, std::string>> switches;  ///< stride, new gait
  std::vector<std::vector<PhaseRecord>> records;        ///< per stage
  std::vector<std::string> names;
};

/// Walks plan.strides strides with the default controller driving the CPG
/// (it learns nothing: no learning signal is ever sent, so bl stays 0; the
/// step-over reflex is kept off) and feeds each completed phase to every
/// stage. Writes --out's CSV logs and --poses, progress to `err`.
StreamRun run_stream(const Options& o, const StreamPlan& plan, std::vector<std::unique_ptr<SideStage>>& stages,
                     std::ostream& err);

/// Mean |d| over one stride's cells that did not see the obstacle, per
/// stride 0..strides (NaN for a stride without such cells).
std::vector<double> stride_errors(const std::vector<PhaseRecord>& recs, int strides);

/// Obstacle cells: the cells whose ray met the obstacle in that phase.
struct ObstacleStats {
  int cells = 0, detected = 0, false_detections = 0;
  double spike_error = 0.0;  ///< mean d at obstacle cells (negative: nearer)
  double absorbed = 0.0;     ///< sum of next-stride d over sum of -d at strong obstacle cells
  int absorbed_cells = 0;
};

/// The obstacle cells of strides [from_stride, to_stride) and the
/// detections elsewhere (false detections).
ObstacleStats obstacle_stats(const std::vector<PhaseRecord>& recs, int from_stride, int to_stride);

/// Mean of the finite e[k], from <= k < to; NaN if there is none.
double mean_over(const std::vector<double>& e, int from, int to);

/// `v` as JSON, null if it is not finite.
nlohmann::json json_number(double v);

/// The keys every detection run's summary starts with.
nlohmann::json run_json(const Options& o, const std::string& name, const StreamRun& run);

}  // namespace quadruped
