// SPDX-License-Identifier: MIT
/// @file
/// Eigen aliases, the cell-grid shape and the status codes of the update loops.
#pragma once

#include <Eigen/Core>

#include <stdexcept>
#include <string>
#include <type_traits>

#include "hurdle/config.hpp"

namespace hurdle {

using Scalar = double;
using Index = Eigen::Index;
using Vector = Eigen::Matrix<Scalar, Eigen::Dynamic, 1>;
using Matrix = Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>;
/// Views passed into and out of the update loops: no copies, no allocation.
using VectorView = Eigen::Ref<Vector>;
using ConstVectorView = Eigen::Ref<const Vector>;
using MatrixView = Eigen::Ref<Matrix>;
using ConstMatrixView = Eigen::Ref<const Matrix>;

/// Size of the (range sensor i, stride phase j) cell grid and of the state.
///
/// Cells are stored phase-major: cell (i, j) has flat index j * sensors + i,
/// so the n_s cells of one phase are contiguous and a phase update is a
/// block operation.
struct GridShape {
  Index sensors = 0;   ///< n_s, range sensors, >= 1
  Index phases = 0;    ///< n_p, stride phases, >= 1
  Index features = 0;  ///< n_f, proprioceptive features, >= 0

  constexpr Index cells() const noexcept { return sensors * phases; }
  /// Inputs of one affine predictor: a bias 1 then the n_f features (Eq. 3.3).
  constexpr Index inputs() const noexcept { return features + 1; }
  constexpr Index cell(Index sensor, Index phase) const noexcept { return phase * sensors + sensor; }

  friend constexpr bool operator==(const GridShape& a, const GridShape& b) noexcept {
    return a.sensors == b.sensors && a.phases == b.phases && a.features == b.features;
  }
  friend constexpr bool operator!=(const GridShape& a, const GridShape& b) noexcept { return !(a == b); }
};

/// Outcome of a layer's update call (predictor, rate schedule, gain rule,
/// learning map, CPG, reflex). Anything but ok means nothing was changed.
enum class Status {
  ok,
  bad_size,    ///< a vector argument is not of the size the shape gives it
  bad_phase,   ///< a phase index outside [0, n_p) (or a leg outside [0, 4))
  bad_dt,      ///< dt not finite, not > 0 or above the layer's bound
  bad_value,   ///< a non-finite (or out-of-domain) scalar or vector argument
  non_finite,  ///< the update would have made the learned state non-finite
  bad_order,   ///< a call the model cannot step from in this order (Newton: learn before observe)
};

/// Thrown by constructors for an invalid configuration; the message names
/// the parameter and the bound it broke.
class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

namespace detail {
/// Throws ConfigError("<where>: <name> must be <bound> (got <value>)") unless ok.
template <class T>
void require(bool ok, const char* where, const char* name, const char* bound, const T& value) {
  if (!ok) {
    throw ConfigError(std::string(where) + ": " + name + " must be " + bound + " (got " + std::to_string(value) + ")");
  }
}
/// True if j is a phase of the shape: the check every per-phase call makes.
/// One unsigned compare (n_p >= 1, and a negative j wraps above it), not two.
constexpr bool valid_phase(const GridShape& shape, Index j) noexcept {
  using Unsigned = std::make_unsigned_t<Index>;
  return static_cast<Unsigned>(j) < static_cast<Unsigned>(shape.phases);
}
inline void check_shape(const GridShape& shape, const char* where) {
  require(shape.sensors >= 1, where, "sensors (n_s)", ">= 1", shape.sensors);
  require(shape.phases >= 1, where, "phases (n_p)", ">= 1", shape.phases);
  require(shape.features >= 0, where, "features (n_f)", ">= 0", shape.features);
}
}  // namespace detail

}  // namespace hurdle
