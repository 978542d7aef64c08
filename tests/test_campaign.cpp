// SPDX-License-Identifier: MIT
/// @file
/// Campaign grids and summaries: value lists and ranges, seeds, run order, Wilson intervals, quantiles.
#include "support/catch.hpp"

#if defined(HURDLE_SIM_AVAILABLE)

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "quadruped/campaign.hpp"
#include "quadruped/perturbation.hpp"

using hurdle_test::Approx;
using namespace quadruped::campaign;

TEST_CASE("campaign: a list, a range with a unit, an integer range", "[campaign]") {
  CHECK(expand_values("--distance", "4.0L,4.4L") == std::vector<std::string>{"4.0L", "4.4L"});
  // 3.6 + k 0.2 for k = 0..9: ten values, the last one 5.4 despite rounding.
  const auto d = expand_values("--distance", "3.6L:5.4L:0.2L");
  CHECK(d == std::vector<std::string>{"3.6L", "3.8L", "4L", "4.2L", "4.4L", "4.6L", "4.8L", "5L", "5.2L", "5.4L"});
  CHECK(expand_values("--phases", "16:40:8") == std::vector<std::string>{"16", "24", "32", "40"});
  CHECK(expand_values("--phases", "40:16:-8") == std::vector<std::string>{"40", "32", "24", "16"});
  CHECK(expand_values("--threshold", "0.1:0.1:0.05") == std::vector<std::string>{"0.1"});
  // A list may hold ranges and words.
  CHECK(expand_values("--predictor", "lms,newton") == std::vector<std::string>{"lms", "newton"});
  CHECK(expand_values("--distance", "0.3,0.4:0.5:0.05") == std::vector<std::string>{"0.3", "0.4", "0.45", "0.5"});
}

TEST_CASE("campaign: bad lists and ranges are refused with the option's name", "[campaign]") {
  const auto message = [](const std::string& text) {
    try {
      expand_values("--distance", text, 1000);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  CHECK(message("4L:5L:0L").find("step of 0") != std::string::npos);
  CHECK(message("5L:4L:0.2L").find("wrong sign") != std::string::npos);
  CHECK(message("4L:5:0.2L").find("mixes units") != std::string::npos);
  CHECK(message("4L,,5L").find("empty value") != std::string::npos);
  CHECK(message("4L:5L").find("start:stop:step") != std::string::npos);
  CHECK(message("a:b:c").find("not a number") != std::string::npos);
  CHECK(message("0:1:0.0001").find("more than 1000") != std::string::npos);
  CHECK(message("4L:5L:0L").rfind("--distance", 0) == 0);
}

TEST_CASE("campaign: seeds as ranges and lists", "[campaign]") {
  CHECK(expand_seeds("1-5") == std::vector<std::uint64_t>{1, 2, 3, 4, 5});
  CHECK(expand_seeds("1,5,9") == std::vector<std::uint64_t>{1, 5, 9});
  CHECK(expand_seeds("1-3,20") == std::vector<std::uint64_t>{1, 2, 3, 20});
  CHECK_THROWS_AS(expand_seeds("5-1"), std::invalid_argument);
  CHECK_THROWS_AS(expand_seeds("1-3,2"), std::invalid_argument);  // seed 2 twice
  CHECK_THROWS_AS(expand_seeds("-3"), std::invalid_argument);
  CHECK_THROWS_AS(expand_seeds("1,,2"), std::invalid_argument);
  CHECK_THROWS_AS(expand_seeds("1-2000000"), std::invalid_argument);
}

TEST_CASE("campaign: every point gets its first seed before any gets its second", "[campaign]") {
  Grid g;
  g.scenario = "learn-fixed";
  g.fixed = {"--trials", "30"};
  g.axes = {{"--distance", {"4L", "5L"}}, {"--predictor", {"lms", "newton", "rls"}}};
  g.seeds = {7, 8};
  REQUIRE(g.points() == 6u);
  REQUIRE(g.size() == 12u);
  // Index 4: point 4 = (distance 5L, predictor newton) with the last axis fastest, seed 7.
  CHECK(g.arguments(4) == std::vector<std::string>{"learn-fixed", "--trials", "30", "--distance", "5L", "--predictor",
                                                   "newton", "--seed", "7"});
  CHECK(g.point(4) == nlohmann::json{{"distance", "5L"}, {"predictor", "newton"}, {"seed", 7}});
  // Index 10 = 6 + 4: the same point with the second seed.
  CHECK(g.group(10) == g.group(4));
  CHECK(g.seed(10) == 8u);
  CHECK(Grid::from_json(g.to_json()).to_json() == g.to_json());
}

TEST_CASE("campaign: the Wilson interval by hand", "[campaign]") {
  // 10 of 20: centre (0.5 + z^2/40) / (1 + z^2/20) = 0.5, half-width
  // z / (1 + z^2/20) sqrt(0.25/20 + z^2/1600) = 1.64419 * 0.12207 = 0.20071.
  const Interval half = wilson_interval(10, 20);
  CHECK(half.low == Approx(0.29930).margin(1e-4));
  CHECK(half.high == Approx(0.70070).margin(1e-4));
  // 20 of 20: low = n / (n + z^2) = 20 / 23.8415 = 0.83887, high 1.
  const Interval all = wilson_interval(20, 20);
  CHECK(all.low == Approx(0.83887).margin(1e-4));
  CHECK(all.high == Approx(1.0));
  // 0 of 20 mirrors it.
  const Interval none = wilson_interval(0, 20);
  CHECK(none.low == Approx(0.0).margin(1e-12));
  CHECK(none.high == Approx(1 - 0.83887).margin(1e-4));
  const Interval empty = wilson_interval(0, 0);
  CHECK(empty.low == 0.0);
  CHECK(empty.high == 1.0);
}

TEST_CASE("campaign: quantiles interpolate between order statistics", "[campaign]") {
  CHECK(quantile({3, 1, 2}, 0.5) == Approx(2.0));
  CHECK(quantile({1, 2, 3, 4}, 0.5) == Approx(2.5));
  // h = 9 * 0.9 = 8.1 over 0..9: 8 + 0.1 (9 - 8).
  CHECK(quantile({0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, 0.9) == Approx(8.1));
  CHECK(std::isnan(quantile({}, 0.5)));
}

TEST_CASE("campaign: the summary groups runs by every axis but the seed", "[campaign]") {
  Grid g;
  g.scenario = "learn-fixed";
  g.axes = {{"--distance", {"4L", "5L"}}};
  g.seeds = {1, 2, 3};
  const auto record = [&](std::size_t index, bool success, int signals, int last, bool fell) {
    nlohmann::json result = {{"success", success},       {"learning_signals_total", signals},
                             {"trials_to_learn", last},  {"fell", fell},
                             {"timing", {{"real_time_factor", 10.0 + static_cast<double>(index)}}}};
    return RunRecord{index, {{"index", index}, {"status", "ok"}, {"result", result}}};
  };
  std::vector<RunRecord> runs{record(0, true, 2, 3, false), record(2, true, 1, 1, false), record(4, false, 9, 30, true),
                              record(1, false, 5, 28, false)};
  runs.push_back({3, {{"index", 3}, {"status", "failed"}, {"error", "killed by signal 11"}}});
  // Run 5 (5L, seed 3) is missing: 2 of 3 recorded there.
  const nlohmann::json s = summarize(g, runs);
  REQUIRE(s["groups"].size() == 2u);
  const auto& a = s["groups"][0];  // 4L: runs 0, 2, 4
  CHECK(a["point"] == nlohmann::json{{"distance", "4L"}});
  CHECK(a["runs"] == 3);
  CHECK(a["successes"] == 2);
  CHECK(a["falls"] == 1);
  CHECK(a["rate"].get<double>() == Approx(2.0 / 3));
  CHECK(a["signals"]["median"].get<double>() == Approx(2.0));
  CHECK(a["last_signal_trial"]["p90"].get<double>() == Approx(3 + 0.8 * 27));  // {1, 3, 30}: h = 1.8
  CHECK(a["timing"]["median_real_time_factor"].get<double>() == Approx(12.0));
  const auto& b = s["groups"][1];  // 5L: runs 1 and 3 (failed)
  CHECK(b["runs"] == 2);
  CHECK(b["failed"] == 1);
  CHECK(b["successes"] == 0);
  CHECK(b["expected"] == 3);
  CHECK(s["total"]["runs"] == 5);
  CHECK(s["total"]["successes"] == 2);
  const std::string csv = summary_csv(s);
  CHECK(csv.rfind("distance,runs,expected,failed,successes,rate,wilson_low,wilson_high", 0) == 0);
  CHECK(csv.find("\n4L,3,3,0,2,0.666667,") != std::string::npos);
}

TEST_CASE("campaign: false arming is pooled over a point's strides without the obstacle", "[campaign]") {
  Grid g;
  g.scenario = "learn-fixed";
  g.axes = {{"--distance", {"4L"}}};
  g.seeds = {1, 2};
  const auto record = [](std::size_t index, long strides, long reflexes, long far) {
    nlohmann::json result = {{"success", true},
                             {"false_arming",
                              {{"strides_without_obstacle", strides},
                               {"reflexes_without_obstacle", reflexes},
                               {"reflexes_beyond_2L", far}}}};
    return RunRecord{index, {{"index", index}, {"status", "ok"}, {"result", result}}};
  };
  const nlohmann::json s = summarize(g, {record(0, 60, 1, 0), record(1, 40, 1, 2)});
  const auto& fa = s["groups"][0]["false_arming"];
  CHECK(fa["strides_without_obstacle"] == 100);
  CHECK(fa["reflexes_without_obstacle"] == 2);
  CHECK(fa["per_100_strides"].get<double>() == Approx(2.0));
  // Wilson, 2 of 100, z = 1.96: (0.02 + 0.019208 -+ 1.96 sqrt(0.0196 / 100 + 0.00009604)) / 1.038415
  //   = (0.039208 -+ 0.033495) / 1.038415 = 0.005502 .. 0.070012.
  CHECK(fa["per_100_strides_wilson95"][0].get<double>() == Approx(0.5502).epsilon(1e-3));
  CHECK(fa["per_100_strides_wilson95"][1].get<double>() == Approx(7.001).epsilon(1e-3));
  CHECK(fa["reflexes_beyond_2L"] == 2);
  CHECK(s["total"]["false_arming"]["reflexes_without_obstacle"] == 2);
  CHECK(summary_table(s).find("false arm/100 strides") != std::string::npos);
}

TEST_CASE("campaign: the results table names each campaign's command and total", "[campaign]") {
  Grid g;
  g.scenario = "learn-fixed";
  g.fixed = {"--trials", "30"};
  g.axes = {{"--distance", {"4L", "5L"}}};
  g.seeds = {1, 2, 3, 7};
  CHECK(command_line(g) == "hurdle_quadruped sweep learn-fixed --trials 30 --distance 4L,5L --seeds 1-3,7");
  std::vector<RunRecord> runs;
  for (std::size_t k = 0; k < 8; ++k) {
    // 6 of 8 learned, signals 0..7: median 3.5.
    nlohmann::json result = {{"success", k < 6}, {"learning_signals_total", static_cast<int>(k)}, {"fell", false}};
    runs.push_back({k, {{"index", k}, {"status", "ok"}, {"result", result}}});
  }
  const std::string t = markdown_table({{"lf", summarize(g, runs), "abc1234"}}, false);
  // Wilson, 6 of 8: 0.409 .. 0.929.
  CHECK(t.find("| lf | learn-fixed | --distance 4L..5L (2) --trials 30 | 8 | 6 | 75 % | 41-93 % | 3.5 | 0 | abc1234 |") !=
        std::string::npos);
  CHECK(t.find("`hurdle_quadruped sweep learn-fixed --trials 30 --distance 4L,5L --seeds 1-3,7 --out lf`") !=
        std::string::npos);
  // Runs alternate between the points: 5L has runs 1, 3, 5, 7, of which 1, 3, 5 learned.
  const std::string per_point = markdown_table({{"lf", summarize(g, runs), ""}}, true);
  CHECK(per_point.find("| lf | learn-fixed | --distance 5L --trials 30 | 4 | 3 |") != std::string::npos);
}

TEST_CASE("campaign: a seed draws the world's variations within their spreads", "[campaign][perturb]") {
  using quadruped::draw_world;
  using quadruped::PerturbationParams;
  using quadruped::SignedUniform;
  // Uniform on [-1, 1): mean 0, variance 1/3; over 2e5 draws the standard
  // errors are 0.0013 and 0.0007, so 0.01 is far outside chance.
  SignedUniform u(42);
  double sum = 0, sum2 = 0, lo = 1, hi = -1;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double x = u();
    sum += x, sum2 += x * x, lo = std::min(lo, x), hi = std::max(hi, x);
  }
  CHECK(std::abs(sum / n) < 0.01);
  CHECK(sum2 / n == Approx(1.0 / 3).margin(0.01));
  CHECK(lo >= -1.0);
  CHECK(hi < 1.0);
  PerturbationParams p;
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    const auto d = draw_world(p, seed);
    for (double f : {d.friction, d.servo_gain, d.obstacle_height, d.obstacle_depth}) {
      CHECK(f >= 0.9);
      CHECK(f <= 1.1);
    }
  }
  CHECK(draw_world(p, 7).friction == draw_world(p, 7).friction);
  CHECK(draw_world(p, 7).friction != draw_world(p, 8).friction);
  p.scale = 0;  // --perturb 0: the world as configured
  const auto none = draw_world(p, 7);
  CHECK(none.friction == 1.0);
  CHECK(none.servo_gain == 1.0);
  CHECK(none.obstacle_height == 1.0);
  CHECK(none.obstacle_depth == 1.0);
}

#else

TEST_CASE("campaign: the ODE quadruped example was not built (no ODE)", "[campaign]") { SUCCEED("skipped"); }

#endif
