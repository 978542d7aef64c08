// SPDX-License-Identifier: MIT
/// @file
/// Grid expansion, Wilson intervals and campaign summaries (quadruped/campaign.hpp).
#include "quadruped/campaign.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

namespace quadruped::campaign {
namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string::size_type start = 0;
  for (;;) {
    const auto end = text.find(sep, start);
    parts.push_back(text.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) return parts;
    start = end + 1;
  }
}

/// A number with an optional trailing unit letter, e.g. "4.2L" -> {4.2, "L"}.
struct Quantity {
  double value = 0;
  std::string unit;
  bool integral = false;
};

bool parse_quantity(const std::string& text, Quantity& q) {
  std::string number = text;
  q.unit.clear();
  if (!number.empty() && std::isalpha(static_cast<unsigned char>(number.back())) && number.back() != 'e' &&
      number.back() != 'E') {
    q.unit = number.substr(number.size() - 1);
    number.pop_back();
  }
  if (number.empty()) return false;
  errno = 0;
  char* end = nullptr;
  q.value = std::strtod(number.c_str(), &end);
  if (end != number.c_str() + number.size() || errno == ERANGE || !std::isfinite(q.value)) return false;
  q.integral = number.find_first_of(".eE") == std::string::npos;
  return true;
}

std::string format_quantity(double value, bool integral, const std::string& unit) {
  char buf[64];
  if (integral) {
    std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(std::llround(value)));
  } else {
    // 12 significant digits: 3.6 + 3 * 0.2 is "4.2", not 4.2000000000000002.
    std::snprintf(buf, sizeof buf, "%.12g", value);
  }
  return buf + unit;
}

void expand_range(const std::string& flag, const std::string& text, std::size_t max_values,
                  std::vector<std::string>& out) {
  const auto parts = split(text, ':');
  if (parts.size() != 3) {
    throw std::invalid_argument(flag + ": range '" + text + "' must be start:stop:step");
  }
  Quantity start, stop, step;
  if (!parse_quantity(parts[0], start) || !parse_quantity(parts[1], stop) || !parse_quantity(parts[2], step)) {
    throw std::invalid_argument(flag + ": range '" + text + "' has a part that is not a number");
  }
  if (start.unit != stop.unit || start.unit != step.unit) {
    throw std::invalid_argument(flag + ": range '" + text + "' mixes units ('" + start.unit + "', '" + stop.unit +
                                "', '" + step.unit + "'); give the unit on all three parts or on none");
  }
  if (step.value == 0) throw std::invalid_argument(flag + ": range '" + text + "' has a step of 0");
  const double span = stop.value - start.value;
  if (span != 0 && (span > 0) != (step.value > 0)) {
    throw std::invalid_argument(flag + ": range '" + text + "' has a step of the wrong sign (from " + parts[0] +
                                " to " + parts[1] + ")");
  }
  // A relative slack so that 3.6:5.4:0.2 includes 5.4 despite rounding.
  const double steps = std::floor(span / step.value + 1e-9);
  if (!(steps + 1 <= static_cast<double>(max_values))) {
    throw std::invalid_argument(flag + ": range '" + text + "' has more than " + std::to_string(max_values) +
                                " values");
  }
  const bool integral = start.integral && stop.integral && step.integral;
  for (long long k = 0; k <= static_cast<long long>(steps); ++k) {
    out.push_back(format_quantity(start.value + static_cast<double>(k) * step.value, integral, start.unit));
  }
}

std::uint64_t parse_seed(const std::string& text, const std::string& whole) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) {
    throw std::invalid_argument("--seeds: '" + text + "' in '" + whole + "' is not a non-negative integer");
  }
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
  if (errno == ERANGE) throw std::invalid_argument("--seeds: '" + text + "' is too large");
  return v;
}

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string csv_field(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s.find_first_of(",\"\n") == std::string::npos) return s;
    std::string q = "\"";
    for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
    return q + "\"";
  }
  if (v.is_number_float()) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
    return buf;
  }
  return v.dump();
}

}  // namespace

std::string axis_name(const std::string& flag) {
  std::string::size_type k = 0;
  while (k < flag.size() && flag[k] == '-') ++k;
  return flag.substr(k);
}

std::vector<std::string> expand_values(const std::string& flag, const std::string& text, std::size_t max_values) {
  std::vector<std::string> out;
  for (const std::string& part : split(text, ',')) {
    if (part.empty()) {
      throw std::invalid_argument(flag + ": '" + text + "' has an empty value (two commas, or one at an end)");
    }
    if (part.find(':') != std::string::npos) {
      expand_range(flag, part, max_values, out);
    } else {
      out.push_back(part);
    }
    if (out.size() > max_values) {
      throw std::invalid_argument(flag + ": '" + text + "' has more than " + std::to_string(max_values) + " values");
    }
  }
  return out;
}

std::vector<std::uint64_t> expand_seeds(const std::string& text, std::size_t max_values) {
  std::vector<std::uint64_t> seeds;
  std::set<std::uint64_t> seen;
  for (const std::string& part : split(text, ',')) {
    const auto dash = part.find('-');
    std::uint64_t first, last;
    if (dash == std::string::npos) {
      first = last = parse_seed(part, text);
    } else {
      first = parse_seed(part.substr(0, dash), text);
      last = parse_seed(part.substr(dash + 1), text);
      if (last < first) {
        throw std::invalid_argument("--seeds: range '" + part + "' runs backwards; write " + std::to_string(last) +
                                    "-" + std::to_string(first));
      }
    }
    if (last - first >= max_values || seeds.size() + (last - first + 1) > max_values) {
      throw std::invalid_argument("--seeds: '" + text + "' has more than " + std::to_string(max_values) + " seeds");
    }
    for (std::uint64_t s = first;; ++s) {
      if (!seen.insert(s).second) throw std::invalid_argument("--seeds: seed " + std::to_string(s) + " is given twice");
      seeds.push_back(s);
      if (s == last) break;
    }
  }
  return seeds;
}

std::size_t Grid::points() const {
  std::size_t n = 1;
  for (const auto& a : axes) n *= a.values.size();
  return n;
}

std::vector<std::size_t> Grid::coordinates(std::size_t index) const {
  std::size_t p = index % points();
  std::vector<std::size_t> c(axes.size());
  // The last axis varies fastest, as in a nested loop written in axis order.
  for (std::size_t k = axes.size(); k-- > 0;) {
    c[k] = p % axes[k].values.size();
    p /= axes[k].values.size();
  }
  return c;
}

std::vector<std::string> Grid::arguments(std::size_t index) const {
  std::vector<std::string> args{scenario};
  args.insert(args.end(), fixed.begin(), fixed.end());
  const auto c = coordinates(index);
  for (std::size_t k = 0; k < axes.size(); ++k) {
    args.push_back(axes[k].flag);
    args.push_back(axes[k].values[c[k]]);
  }
  args.push_back("--seed");
  args.push_back(std::to_string(seed(index)));
  return args;
}

nlohmann::json Grid::group(std::size_t index) const {
  nlohmann::json g = nlohmann::json::object();
  const auto c = coordinates(index);
  for (std::size_t k = 0; k < axes.size(); ++k) g[axis_name(axes[k].flag)] = axes[k].values[c[k]];
  return g;
}

nlohmann::json Grid::point(std::size_t index) const {
  nlohmann::json p = group(index);
  p["seed"] = seed(index);
  return p;
}

nlohmann::json Grid::to_json() const {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& x : axes) a.push_back({{"flag", x.flag}, {"values", x.values}});
  return {{"scenario", scenario}, {"fixed", fixed}, {"axes", a}, {"seeds", seeds}};
}

Grid Grid::from_json(const nlohmann::json& j) {
  Grid g;
  g.scenario = j.at("scenario").get<std::string>();
  g.fixed = j.at("fixed").get<std::vector<std::string>>();
  for (const auto& a : j.at("axes")) g.axes.push_back({a.at("flag").get<std::string>(), a.at("values").get<std::vector<std::string>>()});
  g.seeds = j.at("seeds").get<std::vector<std::uint64_t>>();
  return g;
}

Interval wilson_interval(int successes, int n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = n, p = successes / nn, z2 = z * z;
  const double centre = (p + z2 / (2 * nn)) / (1 + z2 / nn);
  const double half = z / (1 + z2 / nn) * std::sqrt(p * (1 - p) / nn + z2 / (4 * nn * nn));
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

/// Reflex swings per stride walked without an obstacle, as a proportion with
/// its 95 % Wilson interval, and the swings that lifted off 2 L or more
/// before the obstacle.
nlohmann::json false_arming_json(long strides, long reflexes, long far) {
  const Interval ci = wilson_interval(static_cast<int>(reflexes), static_cast<int>(strides));
  return {{"strides_without_obstacle", strides},
          {"reflexes_without_obstacle", reflexes},
          {"per_100_strides", strides > 0 ? nlohmann::json(100.0 * static_cast<double>(reflexes) / static_cast<double>(strides)) : nlohmann::json(nullptr)},
          {"per_100_strides_wilson95", {100 * ci.low, 100 * ci.high}},
          {"reflexes_beyond_2L", far}};
}

nlohmann::json summarize(const Grid& grid, const std::vector<RunRecord>& records) {
  const std::size_t points = grid.points();
  std::vector<std::vector<const nlohmann::json*>> by_point(points);
  for (const auto& r : records) by_point[r.index % points].push_back(&r.line);
  nlohmann::json groups = nlohmann::json::array();
  int total_runs = 0, total_failed = 0, total_successes = 0;
  long all_clear_strides = 0, all_clear_reflexes = 0, all_far_reflexes = 0;
  bool any_arming = false;
  int all_falls = 0;
  std::vector<double> all_signals;
  for (std::size_t p = 0; p < points; ++p) {
    int runs = 0, failed = 0, successes = 0, falls = 0;
    std::vector<double> signals, last_signal, rtf;
    long clear_strides = 0, clear_reflexes = 0, far_reflexes = 0;
    bool have_arming = false;
    for (const nlohmann::json* line : by_point[p]) {
      ++runs;
      const nlohmann::json& result = line->value("result", nlohmann::json::object());
      if (line->value("status", std::string()) != "ok" || !result.is_object()) {
        ++failed;
        continue;
      }
      if (result.value("success", false)) ++successes;
      if (result.value("fell", false)) ++falls;
      if (result.contains("learning_signals_total")) signals.push_back(result["learning_signals_total"].get<double>());
      if (result.contains("trials_to_learn")) last_signal.push_back(result["trials_to_learn"].get<double>());
      const auto t = result.find("timing");
      if (t != result.end() && t->contains("real_time_factor")) rtf.push_back((*t)["real_time_factor"].get<double>());
      const auto fa = result.find("false_arming");
      if (fa != result.end() && fa->is_object()) {
        have_arming = true;
        clear_strides += fa->value("strides_without_obstacle", 0L);
        clear_reflexes += fa->value("reflexes_without_obstacle", 0L);
        far_reflexes += fa->value("reflexes_beyond_2L", 0L);
      }
    }
    const Interval ci = wilson_interval(successes, runs);
    nlohmann::json g = {{"point", grid.group(p)},
                        {"expected", grid.seeds.size()},
                        {"runs", runs},
                        {"failed", failed},
                        {"successes", successes},
                        {"rate", runs > 0 ? nlohmann::json(static_cast<double>(successes) / runs) : nlohmann::json(nullptr)},
                        {"wilson95", {ci.low, ci.high}},
                        {"signals", {{"median", number_or_null(quantile(signals, 0.5))},
                                     {"p90", number_or_null(quantile(signals, 0.9))}}},
                        {"last_signal_trial", {{"median", number_or_null(quantile(last_signal, 0.5))},
                                               {"p90", number_or_null(quantile(last_signal, 0.9))}}},
                        {"falls", falls},
                        {"timing", {{"median_real_time_factor", number_or_null(quantile(rtf, 0.5))}}}};
    if (have_arming) g["false_arming"] = false_arming_json(clear_strides, clear_reflexes, far_reflexes);
    groups.push_back(g);
    any_arming = any_arming || have_arming;
    all_falls += falls;
    all_signals.insert(all_signals.end(), signals.begin(), signals.end());
    all_clear_strides += clear_strides;
    all_clear_reflexes += clear_reflexes;
    all_far_reflexes += far_reflexes;
    total_runs += runs;
    total_failed += failed;
    total_successes += successes;
  }
  const Interval all = wilson_interval(total_successes, total_runs);
  nlohmann::json summary = {{"grid", grid.to_json()},
          {"rule", "success is the scenario's own verdict (its VERDICT line); a failed run (crash, time-out, "
                   "refused options) counts as a run without success; interval: 95 % Wilson score"},
          {"total", {{"expected", grid.size()},
                     {"runs", total_runs},
                     {"failed", total_failed},
                     {"successes", total_successes},
                     {"rate", total_runs > 0 ? nlohmann::json(static_cast<double>(total_successes) / total_runs)
                                             : nlohmann::json(nullptr)},
                     {"wilson95", {all.low, all.high}},
                     {"signals", {{"median", number_or_null(quantile(all_signals, 0.5))},
                                  {"p90", number_or_null(quantile(all_signals, 0.9))}}},
                     {"falls", all_falls}}},
          {"groups", groups}};
  if (any_arming) summary["total"]["false_arming"] = false_arming_json(all_clear_strides, all_clear_reflexes, all_far_reflexes);
  return summary;
}

std::string summary_csv(const nlohmann::json& summary) {
  std::ostringstream out;
  const Grid grid = Grid::from_json(summary.at("grid"));
  for (const auto& a : grid.axes) out << axis_name(a.flag) << ',';
  out << "runs,expected,failed,successes,rate,wilson_low,wilson_high,signals_median,signals_p90,"
         "last_signal_trial_median,last_signal_trial_p90,falls,median_real_time_factor,"
         "false_arming_per_100_strides,reflexes_beyond_2L\n";
  for (const auto& g : summary.at("groups")) {
    for (const auto& a : grid.axes) out << csv_field(g["point"][axis_name(a.flag)]) << ',';
    out << g["runs"] << ',' << g["expected"] << ',' << g["failed"] << ',' << g["successes"] << ','
        << csv_field(g["rate"]) << ',' << csv_field(g["wilson95"][0]) << ',' << csv_field(g["wilson95"][1]) << ','
        << csv_field(g["signals"]["median"]) << ',' << csv_field(g["signals"]["p90"]) << ','
        << csv_field(g["last_signal_trial"]["median"]) << ',' << csv_field(g["last_signal_trial"]["p90"]) << ','
        << g["falls"] << ',' << csv_field(g["timing"]["median_real_time_factor"]) << ',';
    if (g.contains("false_arming")) {
      out << csv_field(g["false_arming"]["per_100_strides"]) << ',' << g["false_arming"]["reflexes_beyond_2L"];
    } else {
      out << ',';
    }
    out << '\n';
  }
  return out.str();
}

std::string summary_table(const nlohmann::json& summary) {
  const Grid grid = Grid::from_json(summary.at("grid"));
  std::vector<std::string> head;
  for (const auto& a : grid.axes) head.push_back(axis_name(a.flag));
  for (const char* h : {"runs", "fail", "succ", "rate", "95% CI", "signals med/p90", "last med/p90", "falls", "RTF"})
    head.push_back(h);
  bool arming = false;
  for (const auto& g : summary.at("groups")) arming = arming || g.contains("false_arming");
  if (arming) head.push_back("false arm/100 strides");
  std::vector<std::vector<std::string>> rows;
  const auto num = [](const nlohmann::json& v, const char* f) {
    if (v.is_null()) return std::string("-");
    char buf[64];
    std::snprintf(buf, sizeof buf, f, v.get<double>());
    return std::string(buf);
  };
  const auto row_of = [&](const nlohmann::json& g, const nlohmann::json& point) {
    std::vector<std::string> r;
    for (const auto& a : grid.axes) r.push_back(point.is_null() ? "all" : point[axis_name(a.flag)].get<std::string>());
    r.push_back(g["runs"].dump());
    r.push_back(g["failed"].dump());
    r.push_back(g["successes"].dump());
    r.push_back(g["rate"].is_null() ? "-" : num(g["rate"].get<double>() * 100, "%.0f %%"));
    r.push_back(num(g["wilson95"][0].get<double>() * 100, "%.0f") + "-" + num(g["wilson95"][1].get<double>() * 100, "%.0f %%"));
    if (g.contains("last_signal_trial")) {
      r.push_back(num(g["signals"]["median"], "%g") + " / " + num(g["signals"]["p90"], "%g"));
      r.push_back(num(g["last_signal_trial"]["median"], "%g") + " / " + num(g["last_signal_trial"]["p90"], "%g"));
      r.push_back(g["falls"].dump());
      r.push_back(num(g["timing"]["median_real_time_factor"], "%.1f"));
    } else {
      r.insert(r.end(), {"", "", "", ""});
    }
    if (arming) {
      r.push_back(g.contains("false_arming") ? num(g["false_arming"]["per_100_strides"], "%.2f") + " (" +
                                                   g["false_arming"]["reflexes_beyond_2L"].dump() + " beyond 2 L)"
                                             : "");
    }
    return r;
  };
  for (const auto& g : summary.at("groups")) rows.push_back(row_of(g, g["point"]));
  if (!grid.axes.empty()) rows.push_back(row_of(summary.at("total"), nlohmann::json()));
  std::vector<std::size_t> width(head.size());
  for (std::size_t k = 0; k < head.size(); ++k) {
    width[k] = head[k].size();
    for (const auto& r : rows) width[k] = std::max(width[k], r[k].size());
  }
  std::ostringstream out;
  const auto line = [&](const std::vector<std::string>& r) {
    for (std::size_t k = 0; k < r.size(); ++k) {
      out << r[k] << std::string(width[k] - r[k].size() + (k + 1 < r.size() ? 2 : 0), ' ');
    }
    out << '\n';
  };
  line(head);
  for (const auto& r : rows) line(r);
  return out.str();
}


namespace {

std::string seed_ranges(const std::vector<std::uint64_t>& seeds) {
  std::string out;
  for (std::size_t k = 0; k < seeds.size();) {
    std::size_t e = k;
    while (e + 1 < seeds.size() && seeds[e + 1] == seeds[e] + 1) ++e;
    if (!out.empty()) out += ',';
    out += std::to_string(seeds[k]);
    if (e > k) out += "-" + std::to_string(seeds[e]);
    k = e + 1;
  }
  return out;
}

std::string joined(const std::vector<std::string>& v, const char* sep) {
  std::string out;
  for (const auto& x : v) out += (out.empty() ? "" : sep) + x;
  return out;
}

std::string percent(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f", 100 * v);
  return buf;
}

}  // namespace

std::string command_line(const Grid& grid) {
  std::string c = "hurdle_quadruped sweep " + grid.scenario;
  for (const auto& f : grid.fixed) c += " " + f;
  for (const auto& a : grid.axes) c += " " + a.flag + " " + joined(a.values, ",");
  return c + " --seeds " + seed_ranges(grid.seeds);
}

std::string markdown_table(const std::vector<NamedSummary>& campaigns, bool per_point) {
  std::ostringstream out;
  out << "| campaign | scenario | settings | runs | learned | rate | 95 % CI | median signals | falls | built from |\n"
      << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  const auto row = [&](const std::string& name, const std::string& scenario, const std::string& settings,
                       const nlohmann::json& g, const std::string& build) {
    const nlohmann::json& rate = g.at("rate");
    std::string signals = "-";
    if (g.contains("signals") && !g["signals"]["median"].is_null()) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g", g["signals"]["median"].get<double>());
      signals = buf;
    }
    out << "| " << name << " | " << scenario << " | " << (settings.empty() ? "-" : settings) << " | " << g.at("runs")
        << " | " << g.at("successes") << " | " << (rate.is_null() ? "-" : percent(rate.get<double>()) + " %") << " | "
        << percent(g["wilson95"][0].get<double>()) << "-" << percent(g["wilson95"][1].get<double>()) << " % | "
        << signals << " | " << (g.contains("falls") ? g["falls"].dump() : "-") << " | "
        << (build.empty() ? "-" : build) << " |\n";
  };
  for (const auto& c : campaigns) {
    const Grid grid = Grid::from_json(c.summary.at("grid"));
    const std::string fixed = joined(grid.fixed, " ");
    if (per_point && !grid.axes.empty()) {
      for (const auto& g : c.summary.at("groups")) {
        std::vector<std::string> at;
        for (const auto& a : grid.axes) at.push_back(a.flag + " " + g["point"][axis_name(a.flag)].get<std::string>());
        row(c.name, grid.scenario, joined(at, " ") + (fixed.empty() ? "" : " " + fixed), g, c.build);
      }
    } else {
      std::vector<std::string> axes;
      for (const auto& a : grid.axes) {
        axes.push_back(a.flag + " " + a.values.front() + (a.values.size() > 1 ? ".." + a.values.back() : "") + " (" +
                       std::to_string(a.values.size()) + ")");
      }
      row(c.name, grid.scenario, joined(axes, ", ") + (fixed.empty() ? "" : " " + fixed), c.summary.at("total"),
          c.build);
    }
  }
  out << "\nCommands (each campaign's folder is its --out; run them with the build named in its row):\n\n";
  for (const auto& c : campaigns) {
    out << "- " << c.name << ": `" << command_line(Grid::from_json(c.summary.at("grid"))) << " --out " << c.name
        << "`\n";
  }
  return out.str();
}

}  // namespace quadruped::campaign
