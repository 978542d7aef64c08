// SPDX-License-Identifier: MIT
/// @file
/// Campaigns: a grid of scenario settings times seeds, and the rates that summarise its runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace quadruped::campaign {

/// One swept option: its flag as the command line spells it and the values
/// it takes, each as the command line would spell it.
struct Axis {
  std::string flag;                 ///< e.g. "--distance"
  std::vector<std::string> values;  ///< e.g. {"4L", "4.2L"}
};

/// Expands one option's text into its values: a single value, a
/// comma-separated list ("4.0L,4.4L") or an inclusive range start:stop:step
/// ("3.6L:5.4L:0.2L", "16:40:8"). A trailing unit letter (L) must be on all
/// three parts of a range or on none. Throws std::invalid_argument naming
/// `flag` for an empty value, a step of 0 or of the wrong sign, or a range
/// of more than `max_values` values.
std::vector<std::string> expand_values(const std::string& flag, const std::string& text,
                                       std::size_t max_values = 1000000);

/// Expands "1-100", "1,5,9" or a mix ("1-10,20") into seeds, in order,
/// refusing duplicates, empty parts and reversed ranges.
std::vector<std::uint64_t> expand_seeds(const std::string& text, std::size_t max_values = 1000000);

/// The cartesian product of the axes and the seeds. Run `index` takes the
/// point index % points() and seed index / points(): every grid point gets
/// its first seed before any point gets its second, so a campaign stopped
/// early has covered the whole grid evenly.
struct Grid {
  std::string scenario;
  std::vector<std::string> fixed;  ///< options given once, passed to every run as they are
  std::vector<Axis> axes;          ///< only options with more than one value
  std::vector<std::uint64_t> seeds;

  std::size_t points() const;
  std::size_t size() const { return points() * seeds.size(); }
  /// The value index of every axis at run `index`, and the seed.
  std::vector<std::size_t> coordinates(std::size_t index) const;
  std::uint64_t seed(std::size_t index) const { return seeds[index / points()]; }
  /// Arguments of run `index` for hurdle_quadruped, scenario first, without the program name.
  std::vector<std::string> arguments(std::size_t index) const;
  /// {"distance": "4.2L", ..., "seed": 7}: the axes' values and the seed at run `index`.
  nlohmann::json point(std::size_t index) const;
  /// The point without the seed: the group a run is summarised in.
  nlohmann::json group(std::size_t index) const;

  nlohmann::json to_json() const;
  static Grid from_json(const nlohmann::json& j);
};

/// Name of an axis in points and summaries: the flag without its dashes.
std::string axis_name(const std::string& flag);

/// The 95 % Wilson score interval of `successes` out of `n` (z = 1.96);
/// {0, 1} for n = 0.
struct Interval {
  double low = 0.0, high = 1.0;
};
Interval wilson_interval(int successes, int n, double z = 1.959963984540054);

/// The q-quantile by linear interpolation between order statistics
/// (h = (n - 1) q, numpy's default); NaN for no values.
double quantile(std::vector<double> values, double q);

/// One finished run as runs.jsonl keeps it.
struct RunRecord {
  std::size_t index = 0;
  nlohmann::json line;  ///< the whole line: index, point, arguments, status, result
};

/// Groups the records by every axis but the seed, in grid order: runs,
/// failed (crashed, timed out, refused), successes (the scenario's own
/// verdict), success rate and its Wilson interval, median and 90th
/// percentile of the learning signals and of the trial of the last signal,
/// falls; timing (median real-time factor) apart, under "timing", because it
/// is the only part that differs between two runs of the same grid.
nlohmann::json summarize(const Grid& grid, const std::vector<RunRecord>& records);
/// The summary as CSV (one row per group) and as the table printed at the end of a campaign.
std::string summary_csv(const nlohmann::json& summary);
std::string summary_table(const nlohmann::json& summary);

/// The sweep command that makes `grid` (seeds as ranges, e.g. 1-20).
std::string command_line(const Grid& grid);

/// One campaign's summary in a results table: its folder name and summary.json.
struct NamedSummary {
  std::string name;
  nlohmann::json summary;
  std::string build;  ///< the commit its runs were built from, "+" if the tree was dirty; may be empty
};
/// A Markdown table of campaigns, one row per campaign (its total), or, with
/// `per_point`, one per grid point: scenario, settings, runs, successes,
/// rate with its Wilson interval, median signals, falls, build; then each
/// campaign's command.
std::string markdown_table(const std::vector<NamedSummary>& campaigns, bool per_point);

}  // namespace quadruped::campaign
