// SPDX-License-Identifier: MIT
/// @file
/// The smallest models of each concept, for testing a composition (the Controller) apart from the real policies.
#pragma once

#include <hurdle/cpg/concept.hpp>
#include <hurdle/learn/concept.hpp>
#include <hurdle/novelty/concept.hpp>
#include <hurdle/params.hpp>
#include <hurdle/predict/concept.hpp>
#include <hurdle/predict/rate_concept.hpp>
#include <hurdle/types.hpp>

#include <vector>

namespace hurdle_test {

using hurdle::ConstVectorView;
using hurdle::GridShape;
using hurdle::Index;
using hurdle::Scalar;
using hurdle::Status;
using hurdle::Vector;
using hurdle::VectorView;

inline Status phase_and_size(const GridShape& shape, Index j, Index size, Index expected) noexcept {
  if (j < 0 || j >= shape.phases) return Status::bad_phase;
  return size == expected ? Status::ok : Status::bad_size;
}

/// Expects every range to be `expected`; learns nothing, counts its calls.
class FakePredictor {
 public:
  static constexpr const char* name = "FakePredictor";
  struct Params {
    Scalar expected = 0.5;
    template <class P, class V, hurdle::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(hurdle::ParamInfo{"expected", "", "the range every cell expects", "", hurdle::Bounds::any()}, p.expected);
    }
  };
  FakePredictor(const GridShape& shape, const Params& p)
      : shape_(shape), p_(p), weights_(hurdle::Matrix::Zero(shape.inputs(), shape.cells())) {
    hurdle::check_params(p, name);
  }
  [[nodiscard]] Status observe(Index j, ConstVectorView u) noexcept {
    const Status s = phase_and_size(shape_, j, u.size(), shape_.inputs());
    if (s == Status::ok) ++observed;
    return s;
  }
  [[nodiscard]] Status predict(Index j, ConstVectorView u, VectorView h) const noexcept {
    if (const Status s = phase_and_size(shape_, j, u.size(), shape_.inputs()); s != Status::ok) return s;
    if (h.size() != shape_.sensors) return Status::bad_size;
    h.setConstant(p_.expected);
    return Status::ok;
  }
  [[nodiscard]] Status learn(Index j, ConstVectorView u, ConstVectorView d, ConstVectorView mu) noexcept {
    if (const Status s = phase_and_size(shape_, j, u.size(), shape_.inputs()); s != Status::ok) return s;
    if (d.size() != shape_.sensors || mu.size() != shape_.sensors) return Status::bad_size;
    ++learned;
    return Status::ok;
  }
  Scalar max_rate(Index j) const noexcept { return j >= 0 && j < shape_.phases ? 1.0 : 0.0; }
  const hurdle::Matrix& weights() const noexcept { return weights_; }
  template <class V>
  void visit_state(V& v) const {
    v("weights", weights_);
  }
  template <class V>
  void visit_state(V& v) {
    v("weights", weights_);
  }
  long observed = 0, learned = 0;

 private:
  GridShape shape_;
  Params p_;
  hurdle::Matrix weights_;
};

/// mu = eta, no confidence.
class FakeRate {
 public:
  static constexpr const char* name = "FakeRate";
  struct Params : hurdle::NoParams {};
  FakeRate(const GridShape& shape, const Params&) : shape_(shape), confidence_(Vector::Zero(shape.cells())) {}
  [[nodiscard]] Status update(Index j, ConstVectorView d, Scalar eta, VectorView mu) noexcept {
    if (const Status s = phase_and_size(shape_, j, d.size(), shape_.sensors); s != Status::ok) return s;
    if (mu.size() != shape_.sensors) return Status::bad_size;
    if (!(eta >= 0) || !std::isfinite(eta)) return Status::bad_value;
    mu.setConstant(eta);
    return Status::ok;
  }
  const Vector& confidence() const noexcept { return confidence_; }
  void gait_changed() noexcept { ++gait_changes; }
  template <class V>
  void visit_state(V&) const noexcept {}

  int gait_changes = 0;  ///< calls of gait_changed()

 private:
  GridShape shape_;
  Vector confidence_;
};

/// Every gain 1, always.
class FakeGain {
 public:
  static constexpr const char* name = "FakeGain";
  struct Params : hurdle::NoParams {};
  FakeGain(const GridShape& shape, const Params&) : shape_(shape), gains_(Vector::Ones(shape.cells())) {}
  [[nodiscard]] Status update(Index j, ConstVectorView d, ConstVectorView beta) noexcept {
    if (const Status s = phase_and_size(shape_, j, d.size(), shape_.sensors); s != Status::ok) return s;
    return beta.size() == shape_.sensors ? Status::ok : Status::bad_size;
  }
  const Vector& gains() const noexcept { return gains_; }
  void gait_changed() noexcept { ++gait_changes; }
  template <class V>
  void visit_state(V& v) {
    v("gains", gains_, hurdle::StateRule::positive);
  }
  template <class V>
  void visit_state(V& v) const {
    v("gains", gains_, hurdle::StateRule::positive);
  }

  int gait_changes = 0;  ///< calls of gait_changed()

 private:
  GridShape shape_;
  Vector gains_;
};

/// Records what the controller hands it; its output bl is a parameter.
class FakeMap {
 public:
  static constexpr const char* name = "FakeMap";
  struct Params {
    Scalar bl = 0.0;
    template <class P, class V, hurdle::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(hurdle::ParamInfo{"bl", "bl", "the output, fixed", "", hurdle::Bounds::any()}, p.bl);
    }
  };
  struct Novelty {
    Index phase;
    Vector o;
  };
  FakeMap(const GridShape& shape, const Params& p) : shape_(shape), p_(p), v_(Vector::Zero(shape.cells())) {
    novelties.reserve(1 << 16);
    integrated.reserve(1 << 16);
  }
  [[nodiscard]] Status set_novelty(Index j, ConstVectorView o) noexcept {
    if (const Status s = phase_and_size(shape_, j, o.size(), shape_.sensors); s != Status::ok) return s;
    if (novelties.size() < novelties.capacity()) novelties.push_back({j, o});
    return Status::ok;
  }
  [[nodiscard]] Status integrate(Index j, Scalar dt) noexcept {
    if (j < 0 || j >= shape_.phases) return Status::bad_phase;
    if (!(dt > 0)) return Status::bad_dt;
    if (integrated.size() < integrated.capacity()) integrated.push_back(j);
    return Status::ok;
  }
  [[nodiscard]] bool learn(int delta) noexcept { return delta == 1 || delta == -1; }
  Scalar output() const noexcept { return p_.bl; }
  const Vector& weights() const noexcept { return v_; }
  const Vector& activation() const noexcept { return v_; }
  const Vector& memory() const noexcept { return v_; }
  template <class V>
  void visit_state(V&) const noexcept {}
  std::vector<Novelty> novelties;
  std::vector<Index> integrated;

 private:
  GridShape shape_;
  Params p_;
  Vector v_;
};

static_assert(hurdle::is_predictor_v<FakePredictor>);
static_assert(hurdle::is_rate_schedule_v<FakeRate>);
static_assert(hurdle::is_gain_rule_v<FakeGain>);
static_assert(hurdle::is_learning_map_v<FakeMap>);

}  // namespace hurdle_test
