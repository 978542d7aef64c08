// SPDX-License-Identifier: MIT
/// @file
/// Confidence gain rule: F = beta - 1/2, from the rate schedule's confidence.
#pragma once

#include "hurdle/detail/finite.hpp"
#include "hurdle/novelty/concept.hpp"
#include "hurdle/novelty/gain_params.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Gain factor driven by the cell's confidence beta (section 3.1, "Confidence"):
/// F = beta - 1/2. Because beta reacts only to a persistent error (Eq. 3.19
/// averages N iterations), the gain drops only after several large errors:
/// it lets a gait change's errors through for several strides (Fig. 5.16).
/// Needs a schedule with a confidence (ConfidenceRate): with ConstantRate
/// beta = 0 and every gain would decay to min_gain, never detecting
/// (bench/README.md, "Detection quality"), so DetectionStage refuses that
/// pair at compile time. Models hurdle::GainRule.
class ConfidenceGain {
 public:
  static constexpr const char* name = "ConfidenceGain";
  /// F = beta - 1/2 reads the rate schedule's confidence.
  static constexpr bool needs_confidence = true;

  struct Params {
    GainBounds bounds;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      detail::visit_nested(p.bounds, "bounds", v);
    }
  };

  ConfidenceGain(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    detail::check_shape(shape, name);
    detail::check_params(params, name);
    detail::check_gain_bounds(params.bounds, name);
    gains_ = Vector::Constant(shape.cells(), params.bounds.initial_gain);
  }

  /// bad_phase / bad_size (d or beta not of size n_s), or bad_value for a
  /// non-finite beta, changing nothing.
  [[nodiscard]] Status update(Index j, ConstVectorView d, ConstVectorView beta) noexcept {
    if (!detail::valid_phase(shape_, j)) return Status::bad_phase;
    if (d.size() != shape_.sensors || beta.size() != shape_.sensors) return Status::bad_size;
    return update_prechecked(j, d, beta);
  }
  /// update() for a caller that has checked j and every size against the shape.
  [[nodiscard]] Status update_prechecked(Index j, ConstVectorView, ConstVectorView beta) noexcept {
    if (!detail::all_finite(beta)) return Status::bad_value;
    auto g = gains_.segment(j * shape_.sensors, shape_.sensors).array();
    g = detail::bounded_gain(g, beta.array() - 0.5, params_.bounds);
    return Status::ok;
  }

  const Vector& gains() const noexcept { return gains_; }
  const Params& params() const noexcept { return params_; }

  template <class Visitor>
  void visit_state(Visitor& visit) {
    visit("gains", gains_, StateRule::positive);
  }
  template <class Visitor>
  void visit_state(Visitor& visit) const {
    visit("gains", gains_, StateRule::positive);
  }

 private:
  GridShape shape_;
  Params params_;
  Vector gains_;
};

static_assert(is_gain_rule_v<ConfidenceGain>,
              "ConfidenceGain must model hurdle::GainRule (see hurdle/novelty/concept.hpp)");

}  // namespace hurdle
