// SPDX-License-Identifier: MIT
/// @file
/// The conformance suite of hurdle/testing/conformance.hpp over every model of each concept, the fakes included.
#include <hurdle/hurdle.hpp>
#include <hurdle/testing/conformance.hpp>

#include <cstdint>
#include <string>

#include "support/catch.hpp"
#include "support/counting_new.hpp"  // counts every global allocation: the update calls make none
#include "support/fake_policies.hpp"

using namespace hurdle;

namespace {

const testing::AllocationCounter kAllocations = [] {
  return static_cast<std::uint64_t>(hurdle_test::allocations.load());
};

/// The grids the suite runs on: the Bioloid's, the AIBO's and the smallest.
const GridShape kShapes[] = {GridShape{10, 16, 8}, GridShape{5, 40, 10}, GridShape{1, 1, 0}};

void expect_none(const testing::Problems& problems) {
  for (const std::string& line : problems) FAIL_CHECK(line);
  CHECK(problems.empty());
}

}  // namespace

TEMPLATE_TEST_CASE("every Predictor conforms: bounds, refusals, no allocation, state", "[conformance][predict]", Lms,
                   Nlms, Newton, Rls, hurdle_test::FakePredictor) {
  for (const GridShape& shape : kShapes) {
    INFO(shape.sensors << " x " << shape.phases << ", " << shape.features << " features");
    expect_none(testing::check_predictor<TestType>(shape, {}, kAllocations));
  }
}

// DetectionStage takes the prechecked path for the library's models (a
// signature slip would silently fall back to the checked calls) and the
// checked one for the fakes, which have no prechecked calls.
static_assert(predictor_has_prechecked_calls_v<Lms> && predictor_has_prechecked_calls_v<Nlms> &&
              predictor_has_prechecked_calls_v<Newton> && predictor_has_prechecked_calls_v<Rls> &&
              !predictor_has_prechecked_calls_v<hurdle_test::FakePredictor>);
static_assert(rate_has_prechecked_update_v<ConstantRate> && rate_has_prechecked_update_v<ConfidenceRate> &&
              !rate_has_prechecked_update_v<hurdle_test::FakeRate>);
static_assert(gain_has_prechecked_update_v<GaussianGain> && gain_has_prechecked_update_v<ConfidenceGain> &&
              !gain_has_prechecked_update_v<hurdle_test::FakeGain>);

TEMPLATE_TEST_CASE("every RateSchedule conforms", "[conformance][predict]", ConstantRate, ConfidenceRate,
                   hurdle_test::FakeRate) {
  for (const GridShape& shape : kShapes) expect_none(testing::check_rate_schedule<TestType>(shape, {}, kAllocations));
}

TEMPLATE_TEST_CASE("every GainRule conforms", "[conformance][novelty]", GaussianGain, ConfidenceGain,
                   hurdle_test::FakeGain) {
  for (const GridShape& shape : kShapes) expect_none(testing::check_gain_rule<TestType>(shape, {}, kAllocations));
}

TEMPLATE_TEST_CASE("every LearningMap conforms", "[conformance][learn]", StmMap) {
  for (const GridShape& shape : kShapes) expect_none(testing::check_learning_map<TestType>(shape, {}, kAllocations));
}

TEMPLATE_TEST_CASE("every PatternGenerator conforms", "[conformance][cpg]", HopfCpg) {
  expect_none(testing::check_pattern_generator<TestType>({}, kAllocations));
}

namespace {
/// A predictor that describes a bound it does not enforce.
struct Lax : hurdle_test::FakePredictor {
  static constexpr const char* name = "Lax";
  struct Params : hurdle_test::FakePredictor::Params {
    Scalar rate = 0.5;
    template <class P, class V, hurdle::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"rate", "", "described but not checked", "", Bounds::in(0, 1)}, p.rate);
    }
  };
  Lax(const GridShape& shape, const Params& p) : FakePredictor(shape, p) {}
};
}  // namespace

TEST_CASE("the suite finds what it checks: a described bound left unchecked", "[conformance]") {
  const testing::Problems problems = testing::check_predictor<Lax>(GridShape{2, 2, 1});
  CHECK_FALSE(problems.empty());
  bool names_rate = false;
  for (const std::string& line : problems) names_rate = names_rate || line.find("rate = ") == 0;
  CHECK(names_rate);
}

namespace {
/// A predictor whose prechecked predict expects something else than its checked one.
struct Divergent : hurdle_test::FakePredictor {
  static constexpr const char* name = "Divergent";
  using FakePredictor::FakePredictor;
  [[nodiscard]] Status observe_prechecked(Index j, ConstVectorView u) noexcept { return observe(j, u); }
  [[nodiscard]] Status predict_prechecked(Index, ConstVectorView, VectorView h) const noexcept {
    h.setConstant(0.25);
    return Status::ok;
  }
  [[nodiscard]] Status learn_prechecked(Index j, ConstVectorView u, ConstVectorView d, ConstVectorView mu) noexcept {
    return learn(j, u, d, mu);
  }
};
static_assert(predictor_has_prechecked_calls_v<Divergent>);
}  // namespace

TEST_CASE("the suite finds what it checks: prechecked calls that differ from the checked ones", "[conformance]") {
  CHECK(testing::check_predictor<hurdle_test::FakePredictor>(GridShape{2, 2, 1}).empty());
  const testing::Problems problems = testing::check_predictor<Divergent>(GridShape{2, 2, 1});
  bool names_it = false;
  for (const std::string& line : problems) names_it = names_it || line.find("prechecked calls differ") != std::string::npos;
  CHECK(names_it);
}
