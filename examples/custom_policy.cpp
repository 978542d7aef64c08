// SPDX-License-Identifier: MIT
// Policies of your own in hurdle's Controller: a predictor and a gain rule
// written here, beside the library's rate schedule, map and CPG. Each
// models its concept (hurdle/predict/concept.hpp, hurdle/novelty/concept.hpp):
// a static name, Params that describe their fields once (visit_params), the
// noexcept update calls that return a Status, and visit_state. With that,
// validation, the state file and the conformance suite work unchanged: the
// program walks a synthetic stride, saves the controller's state, loads it
// into a fresh controller, lets both continue and checks that they agree to
// the bit, then runs hurdle::testing's suite on both policies. Exit 0 if all
// of it holds.
#include <hurdle/hurdle.hpp>
#include <hurdle/testing/conformance.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

namespace mine {

using hurdle::ConstVectorView;
using hurdle::GridShape;
using hurdle::Index;
using hurdle::Scalar;
using hurdle::Status;
using hurdle::VectorView;

/// Expects each cell's range to be the running mean of its phase's ranges:
/// h_ij = m_ij and m_ij += mu_ij d_ij, an LMS on the bias input alone (it
/// ignores the features). Models hurdle::Predictor.
class PhaseMean {
 public:
  static constexpr const char* name = "PhaseMean";

  struct Params {
    Scalar rate = 0.5;

    template <class P, class V, hurdle::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(hurdle::ParamInfo{"rate", "eta", "the largest fraction of an error one step removes", "",
                          hurdle::Bounds::above_up_to(0, 1)},
        p.rate);
    }
  };

  PhaseMean(const GridShape& shape, const Params& params)
      : shape_(shape), params_(params), weights_(hurdle::Matrix::Zero(shape.inputs(), shape.cells())) {
    hurdle::check_params(params, name);  // throws ConfigError naming the field and its bounds
  }

  [[nodiscard]] Status observe(Index j, ConstVectorView u) const noexcept { return check(j, u); }

  [[nodiscard]] Status predict(Index j, ConstVectorView u, VectorView h) const noexcept {
    if (const Status s = check(j, u); s != Status::ok) return s;
    if (h.size() != shape_.sensors) return Status::bad_size;
    h = weights_.row(0).segment(j * shape_.sensors, shape_.sensors).transpose();
    return Status::ok;
  }

  [[nodiscard]] Status learn(Index j, ConstVectorView u, ConstVectorView d, ConstVectorView mu) noexcept {
    if (const Status s = check(j, u); s != Status::ok) return s;
    if (d.size() != shape_.sensors || mu.size() != shape_.sensors) return Status::bad_size;
    if (!d.allFinite() || !mu.allFinite()) return Status::non_finite;
    weights_.row(0).segment(j * shape_.sensors, shape_.sensors) += mu.cwiseProduct(d).transpose();
    return Status::ok;
  }

  Scalar max_rate(Index j) const noexcept { return j >= 0 && j < shape_.phases ? params_.rate : 0.0; }
  const hurdle::Matrix& weights() const noexcept { return weights_; }

  template <class Visitor>
  void visit_state(Visitor& v) {
    v("weights", weights_);
  }
  template <class Visitor>
  void visit_state(Visitor& v) const {
    v("weights", weights_);
  }

 private:
  Status check(Index j, ConstVectorView u) const noexcept {
    if (j < 0 || j >= shape_.phases) return Status::bad_phase;
    return u.size() == shape_.inputs() ? Status::ok : Status::bad_size;
  }

  GridShape shape_;
  Params params_;
  hurdle::Matrix weights_;  // (n_f + 1) x cells; only row 0, the bias, is learned
};

/// A hard gain rule: F = +1/2 for an error within `width`, -1/2 beyond,
/// then Eq. 3.22 within the library's GainBounds. Models hurdle::GainRule.
class HardGain {
 public:
  static constexpr const char* name = "HardGain";

  struct Params {
    hurdle::GainBounds bounds;
    Scalar width = 0.1;

    template <class P, class V, hurdle::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      hurdle::visit_nested(p.bounds, "bounds", v);
      v(hurdle::ParamInfo{"width", "", "errors within it raise the gain", "normalised range", hurdle::Bounds::above(0)},
        p.width);
    }
  };

  HardGain(const GridShape& shape, const Params& params)
      : shape_(shape), params_(params), gains_(hurdle::Vector::Constant(shape.cells(), params.bounds.initial_gain)) {
    hurdle::check_params(params, name);
  }

  [[nodiscard]] Status update(Index j, ConstVectorView d, ConstVectorView beta) noexcept {
    if (j < 0 || j >= shape_.phases) return Status::bad_phase;
    if (d.size() != shape_.sensors || beta.size() != shape_.sensors) return Status::bad_size;
    auto g = gains_.segment(j * shape_.sensors, shape_.sensors).array();
    // A NaN error is not within width: F = -1/2.
    const auto f = (d.array().abs() <= params_.width).template cast<Scalar>() - 0.5;
    g = (g * (1.0 + params_.bounds.rate * f)).max(params_.bounds.min_gain).min(params_.bounds.max_gain);
    return Status::ok;
  }

  const hurdle::Vector& gains() const noexcept { return gains_; }

  template <class Visitor>
  void visit_state(Visitor& v) {
    v("gains", gains_, hurdle::StateRule::positive);
  }
  template <class Visitor>
  void visit_state(Visitor& v) const {
    v("gains", gains_, hurdle::StateRule::positive);
  }

 private:
  GridShape shape_;
  Params params_;
  hurdle::Vector gains_;
};

}  // namespace mine

namespace {

using hurdle::GridShape;
using hurdle::Index;
using Ctl = hurdle::Controller<mine::PhaseMean, hurdle::ConfidenceRate, mine::HardGain>;

/// One tick of a synthetic robot: features follow the stride, the ranges
/// too, with an obstacle's dip on sensor 0 every 5 s.
hurdle::TickResult tick(Ctl& c, double t, hurdle::Vector& q) {
  const double phase = c.cpg().stride_phase();
  hurdle::Vector features(2), ranges(4);
  features << std::cos(6.283185307179586 * phase), std::sin(6.283185307179586 * phase);
  for (Index i = 0; i < 4; ++i) ranges(i) = 1.0 + 0.3 * std::sin(6.283185307179586 * phase + static_cast<double>(i));
  if (std::fmod(t, 5.0) < 0.1) ranges(0) *= 0.5;
  hurdle::TickInput in;
  in.dt = 0.002;
  return c.tick(features, ranges, in, q);
}

int report(const char* what, const hurdle::testing::Problems& problems) {
  for (const std::string& line : problems) std::printf("%s: %s\n", what, line.c_str());
  std::printf("%s: %s\n", what, problems.empty() ? "conforms" : "does not conform");
  return problems.empty() ? 0 : 1;
}

}  // namespace

int main() {
  Ctl::Params p;
  p.shape = GridShape{4, 8, 2};
  p.detection.predictor.rate = 0.3;
  p.detection.gain.width = 0.08;
  Ctl a(p);
  hurdle::Vector qa = hurdle::Vector::Zero(8), qb = hurdle::Vector::Zero(8);
  double t = 0;
  int detected = 0;
  for (; t < 30.0; t += 0.002) {
    const hurdle::TickResult r = tick(a, t, qa);
    if (r.status != hurdle::TickStatus::ok) return 1;
    if (r.phase_completed && a.detection().phase_detections(r.completed_phase).cwiseAbs().maxCoeff() > 0) ++detected;
  }
  std::printf("30 s walked: %d phases with a detection, bl %+.4f\n", detected, a.map().output());

  // Save, load into a fresh controller, continue both: they must agree to the bit.
  const std::string saved = hurdle::state_bytes(a);
  Ctl b(p);
  const hurdle::StateResult loaded = hurdle::load_state_bytes(b, saved);
  std::printf("state: %zu bytes, loaded: %s\n", saved.size(), loaded.ok() ? "ok" : loaded.message.c_str());
  if (!loaded.ok()) return 1;
  bool same = true;
  for (double u = t; u < t + 10.0; u += 0.002) {
    (void)tick(a, u, qa);
    (void)tick(b, u, qb);
    same = same && qa == qb;
  }
  same = same && hurdle::state_bytes(a) == hurdle::state_bytes(b);
  std::printf("10 s more, saved copy and original: %s\n", same ? "identical" : "DIFFERENT");

  int failed = same ? 0 : 1;
  failed += report("PhaseMean", hurdle::testing::check_predictor<mine::PhaseMean>(p.shape));
  failed += report("HardGain", hurdle::testing::check_gain_rule<mine::HardGain>(p.shape));
  return failed == 0 ? 0 : 1;
}
