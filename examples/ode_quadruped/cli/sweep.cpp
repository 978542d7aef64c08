// SPDX-License-Identifier: MIT
/// @file
/// hurdle_quadruped sweep (cli/sweep.hpp): grid, worker processes, runs.jsonl, resume, shards, merge, Slurm.
#include "cli/sweep.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "cli/output_paths.hpp"
#include "cli/run_cli.hpp"
#include "quadruped/campaign.hpp"

namespace quadruped::cli {
namespace {

namespace fs = std::filesystem;
using campaign::Grid;
using campaign::RunRecord;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kMaxRuns = 1000000;

const char* const kSweepHelp = R"(hurdle_quadruped sweep: run a scenario over a grid of settings and seeds.

Usage:
  hurdle_quadruped sweep SCENARIO [scenario options] --seeds SEEDS --out DIR [sweep options]
  hurdle_quadruped sweep merge DIR... --out DIR     merge shards into one campaign
  hurdle_quadruped sweep summary DIR                rewrite and print DIR's summary
  hurdle_quadruped sweep table [--per-point] DIR... print the campaigns' results as a
                                                    Markdown table, with their commands

Any scenario option (hurdle_quadruped --help) may take a list or an inclusive
range; the grid is their cartesian product times the seeds:
  --distance 4.0L,4.4L         a list
  --distance 3.6L:5.4L:0.2L    start:stop:step (a unit letter on all three or none)
  --predictor lms,newton       any option, numbers or words
  --seeds 1-100 | 1,5,9 | 1-10,20

Sweep options:
  --out DIR            campaign directory (required): grid.json, runs.jsonl (one line
                       per finished run, appended as it ends), summary.csv, summary.json.
                       The same command again resumes: runs already in runs.jsonl are
                       skipped. A DIR made by a different grid is refused.
  --jobs N             simulations at once, each in its own process (default: the
                       cores this process may use)
  --shard K/N          run only the runs with index % N == K (K from 0)
  --run-timeout S      a run still going after S seconds is killed and recorded as
                       failed (default 3600; 0: none)
  --emit-slurm FILE    write a script that submits the campaign to Slurm (a job array
                       of --slurm-tasks shards and a merge job that waits for them) and
                       exit; run it with `sh FILE` on the cluster's login node
  --slurm-tasks N      array tasks (default 4)
  --slurm-cpus N       CPUs per task, passed to --jobs (default 2)
  --slurm-time T       time limit per task, sbatch's format (default 24:00:00)
  --slurm-partition P  partition (default: the cluster's default)
  -q, --quiet          no progress on stderr
  -h, --help           this help

A run's success is the scenario's own verdict (its exit status and "success" in
its JSON). A run that crashes, times out or is refused is recorded as failed,
with its message, and the campaign goes on. The summary groups runs by every
grid variable but the seed: runs, successes, rate with its 95 % Wilson
interval, median and 90th percentile of learning signals and of the trial of
the last signal, falls, median real-time factor.
Exit status: 0 when every run of the grid (or shard) is recorded, 2 for bad input.
)";

std::runtime_error bad(const std::string& what) { return std::runtime_error(what); }

std::string self_executable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw bad("cannot find this program's path (/proc/self/exe): " + ec.message());
  return p.string();
}

int usable_cores() {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof set, &set) == 0) return std::max(1, CPU_COUNT(&set));
  return std::max(1u, std::thread::hardware_concurrency());
}

std::string shell_quote(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-+=.,:/@%") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string duration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = std::lround(s);
  char buf[32];
  if (t >= 3600) {
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  } else if (t >= 60) {
    std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  } else {
    std::snprintf(buf, sizeof buf, "%lds", t);
  }
  return buf;
}

std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

/// The last few non-empty lines of a run's stderr: where its error is.
std::string tail_lines(const std::string& text, int count) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty()) lines.push_back(l);
  }
  std::string out;
  for (std::size_t k = lines.size() > static_cast<std::size_t>(count) ? lines.size() - count : 0; k < lines.size(); ++k)
    out += (out.empty() ? "" : " | ") + lines[k];
  return out;
}

struct Shard {
  std::size_t index = 0, count = 1;
  bool active() const { return count > 1; }
  nlohmann::json to_json() const {
    return active() ? nlohmann::json{{"index", index}, {"count", count}} : nlohmann::json(nullptr);
  }
};

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  const auto number = [&](const std::string& s) {
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos || s.size() > 9)
      throw bad("--shard '" + text + "' must be K/N with 0 <= K < N, e.g. 0/4");
    return static_cast<std::size_t>(std::stoul(s));
  };
  if (slash == std::string::npos) throw bad("--shard '" + text + "' must be K/N with 0 <= K < N, e.g. 0/4");
  Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (s.count == 0 || s.index >= s.count) throw bad("--shard '" + text + "' must be K/N with 0 <= K < N, e.g. 0/4");
  return s;
}

int parse_count(const std::string& option, const std::string& text, int low, int high) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || text.size() > 9)
    throw bad(option + " '" + text + "' must be an integer in [" + std::to_string(low) + ", " + std::to_string(high) + "]");
  const long v = std::stol(text);
  if (v < low || v > high)
    throw bad(option + " '" + text + "' must be an integer in [" + std::to_string(low) + ", " + std::to_string(high) + "]");
  return static_cast<int>(v);
}

// ---- the campaign directory --------------------------------------------------

/// DIR/grid.json: the grid and the shard that made DIR.
nlohmann::json campaign_identity(const Grid& grid, const Shard& shard) {
  return {{"grid", grid.to_json()}, {"shard", shard.to_json()}};
}

/// Reads runs.jsonl; drops a last line cut short by a kill (and truncates the
/// file there, so the next append starts on a fresh line).
std::vector<RunRecord> read_runs(const fs::path& file, bool repair) {
  std::vector<RunRecord> runs;
  if (!fs::exists(file)) return runs;
  const std::string text = read_file(file);
  std::size_t start = 0, good_end = 0;
  while (start < text.size()) {
    const auto end = text.find('\n', start);
    if (end == std::string::npos) break;  // no newline: a line cut short
    const std::string line = text.substr(start, end - start);
    if (!line.empty()) {
      nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
      if (j.is_discarded() || !j.contains("index")) {
        throw bad(file.string() + ": line " + std::to_string(runs.size() + 1) + " is not a run record");
      }
      runs.push_back({j["index"].get<std::size_t>(), std::move(j)});
    }
    start = end + 1;
    good_end = start;
  }
  if (repair && good_end < text.size()) fs::resize_file(file, good_end);
  return runs;
}

void write_summary(const fs::path& dir, const Grid& grid, std::vector<RunRecord> runs, bool print) {
  std::sort(runs.begin(), runs.end(), [](const RunRecord& a, const RunRecord& b) { return a.index < b.index; });
  const nlohmann::json summary = campaign::summarize(grid, runs);
  write_file_atomically("--out", (dir / "summary.json").string(), summary.dump(2) + "\n");
  write_file_atomically("--out", (dir / "summary.csv").string(), campaign::summary_csv(summary));
  if (print) std::cout << campaign::summary_table(summary) << std::flush;
}

/// Prepares DIR for `identity`: creates it, refuses one made by another grid.
void open_campaign_dir(const fs::path& dir, const nlohmann::json& identity) {
  prepare_output_dir("--out", dir.string());
  const fs::path grid_file = dir / "grid.json";
  if (fs::exists(grid_file)) {
    const nlohmann::json old = nlohmann::json::parse(read_file(grid_file), nullptr, false);
    if (old.is_discarded() || old != identity) {
      throw bad("--out '" + dir.string() + "' holds a campaign of a different grid (" + grid_file.string() +
                "); give a new directory, or the command that made it to resume it");
    }
  } else {
    if (fs::exists(dir / "runs.jsonl")) {
      throw bad("--out '" + dir.string() + "' has runs.jsonl but no grid.json: not a campaign directory");
    }
    write_file_atomically("--out", grid_file.string(), identity.dump(2) + "\n");
  }
}

// ---- worker processes ----------------------------------------------------------

struct Worker {
  pid_t pid = -1;
  std::size_t index = 0;
  Clock::time_point started;
  fs::path json, err;
  bool timed_out = false;
};

pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const fs::path& err_file) {
  std::vector<std::string> argv_s{exe};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) throw bad(std::string("cannot start a run (fork: ") + std::strerror(errno) + ")");
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_RDWR);
    const int err_fd = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (null_fd < 0 || err_fd < 0) ::_exit(127);
    ::dup2(null_fd, STDIN_FILENO);
    ::dup2(null_fd, STDOUT_FILENO);
    ::dup2(err_fd, STDERR_FILENO);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

nlohmann::json finish_record(const Grid& grid, const Worker& w, int status, double wall_s) {
  nlohmann::json line = {{"index", w.index},
                         {"point", grid.point(w.index)},
                         {"arguments", grid.arguments(w.index)},
                         {"wall_s", wall_s}};
  const std::string err = tail_lines(read_file(w.err), 3);
  std::string failure;
  int exit_code = -1;
  if (w.timed_out) {
    failure = "timed out after " + duration(wall_s) + " (--run-timeout)";
  } else if (WIFSIGNALED(status)) {
    failure = std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  } else if (WIFEXITED(status)) {
    exit_code = WEXITSTATUS(status);
    if (exit_code == 127) failure = "could not be started";
    else if (exit_code != 0 && exit_code != 1) failure = "exit status " + std::to_string(exit_code);
  }
  nlohmann::json result;
  if (failure.empty()) {
    result = nlohmann::json::parse(read_file(w.json), nullptr, false);
    if (result.is_discarded() || !result.is_object()) failure = "wrote no JSON summary";
  }
  line["exit_code"] = exit_code >= 0 ? nlohmann::json(exit_code) : nlohmann::json(nullptr);
  if (failure.empty()) {
    line["status"] = "ok";
    line["result"] = std::move(result);
  } else {
    line["status"] = "failed";
    line["error"] = failure + (err.empty() ? "" : ": " + err);
  }
  return line;
}

void append_line(int fd, const std::string& line) {
  const std::string text = line + "\n";
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw bad(std::string("cannot append to runs.jsonl: ") + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
  ::fdatasync(fd);
}

// ---- the sweep command ------------------------------------------------------------

struct SweepCommand {
  Grid grid;
  Shard shard;
  std::string out;
  int jobs = 0;
  double run_timeout = 3600;
  bool quiet = false;
  std::string emit_slurm;
  int slurm_tasks = 4, slurm_cpus = 2;
  std::string slurm_time = "24:00:00", slurm_partition;
  std::vector<std::string> grid_args;  ///< the scenario and grid options as given, for the Slurm script
};

SweepCommand parse_sweep(int argc, char** argv) {
  SweepCommand c;
  std::string seeds;
  std::set<std::string> seen;
  std::vector<std::pair<std::string, std::string>> options;  // flag, value ("" for flags)
  std::vector<std::string> flags_only;
  const auto value_of = [&](int& k, const std::string& flag, const std::string& arg) {
    const auto eq = arg.find('=');
    if (eq != std::string::npos) return arg.substr(eq + 1);
    if (k + 1 >= argc) throw bad(flag + " needs a value");
    return std::string(argv[++k]);
  };
  for (int k = 2; k < argc; ++k) {
    const std::string arg = argv[k];
    const std::string flag = arg.substr(0, arg.find('='));
    if (arg.empty()) throw bad("an empty argument");
    if (arg[0] != '-') {
      if (!c.grid.scenario.empty()) throw bad("'" + arg + "': only one scenario per sweep (got '" + c.grid.scenario + "' already)");
      c.grid.scenario = arg;
      c.grid_args.push_back(arg);
      continue;
    }
    if (flag != "-q" && flag != "--quiet" && !seen.insert(flag).second) throw bad(flag + " is given twice");
    if (flag == "--seeds") seeds = value_of(k, flag, arg), c.grid_args.push_back("--seeds"), c.grid_args.push_back(seeds);
    else if (flag == "--out") c.out = value_of(k, flag, arg);
    else if (flag == "--jobs") c.jobs = parse_count("--jobs", value_of(k, flag, arg), 1, 4096);
    else if (flag == "--shard") c.shard = parse_shard(value_of(k, flag, arg));
    else if (flag == "--run-timeout") {
      const std::string v = value_of(k, flag, arg);
      char* end = nullptr;
      c.run_timeout = std::strtod(v.c_str(), &end);
      if (v.empty() || *end != '\0' || !(c.run_timeout >= 0) || !std::isfinite(c.run_timeout))
        throw bad("--run-timeout '" + v + "' must be a number of seconds >= 0");
    } else if (flag == "--emit-slurm") c.emit_slurm = value_of(k, flag, arg);
    else if (flag == "--slurm-tasks") c.slurm_tasks = parse_count("--slurm-tasks", value_of(k, flag, arg), 1, 100000);
    else if (flag == "--slurm-cpus") c.slurm_cpus = parse_count("--slurm-cpus", value_of(k, flag, arg), 1, 4096);
    else if (flag == "--slurm-time") c.slurm_time = value_of(k, flag, arg);
    else if (flag == "--slurm-partition") c.slurm_partition = value_of(k, flag, arg);
    else if (flag == "-q" || flag == "--quiet") c.quiet = true;
    else if (flag == "--seed") throw bad("--seed: a sweep takes --seeds (a list or a range, e.g. 1-20)");
    else if (flag == "--json" || flag == "--save" || flag == "--poses" || flag == "--poses-rate") {
      throw bad(flag + ": a sweep writes each run's summary into runs.jsonl under --out; " + flag +
                " is for single runs");
    } else {
      bool takes_value = false;
      if (!is_run_option(flag, takes_value)) {
        throw bad("unknown option " + flag + " (hurdle_quadruped --help lists the scenario options, sweep --help the sweep's)");
      }
      if (takes_value) {
        const std::string v = value_of(k, flag, arg);
        options.emplace_back(flag, v);
        c.grid_args.push_back(flag);
        c.grid_args.push_back(v);
      } else {
        if (arg.find('=') != std::string::npos) throw bad(flag + " is a flag and takes no value");
        flags_only.push_back(flag);
        c.grid_args.push_back(flag);
      }
    }
  }
  if (c.grid.scenario.empty()) throw bad("no scenario given (sweep SCENARIO [options]; sweep --help)");
  if (seeds.empty()) throw bad("--seeds is required, e.g. --seeds 1-20");
  if (c.out.empty()) throw bad("--out DIR is required: the campaign's directory");
  c.grid.seeds = campaign::expand_seeds(seeds, kMaxRuns);
  for (const auto& f : flags_only) c.grid.fixed.push_back(f);
  for (const auto& [flag, value] : options) {
    auto values = campaign::expand_values(flag, value, kMaxRuns);
    if (values.size() == 1) {
      c.grid.fixed.push_back(flag);
      c.grid.fixed.push_back(values.front());
    } else {
      c.grid.axes.push_back({flag, std::move(values)});
    }
  }
  double runs = static_cast<double>(c.grid.seeds.size());
  for (const auto& a : c.grid.axes) runs *= static_cast<double>(a.values.size());
  if (runs > static_cast<double>(kMaxRuns)) {
    throw bad("the grid has " + std::to_string(static_cast<long long>(runs)) + " runs, more than " +
              std::to_string(kMaxRuns) + "; split it into several campaigns");
  }
  // Every value of every axis, parsed as its run would parse it: a bad value
  // is refused now, not in run 5000.
  const auto check = [&](std::size_t axis, std::size_t value) {
    std::vector<std::string> args{c.grid.scenario};
    args.insert(args.end(), c.grid.fixed.begin(), c.grid.fixed.end());
    for (std::size_t k = 0; k < c.grid.axes.size(); ++k) {
      args.push_back(c.grid.axes[k].flag);
      args.push_back(c.grid.axes[k].values[k == axis ? value : 0]);
    }
    args.push_back("--seed");
    args.push_back(std::to_string(c.grid.seeds.front()));
    try {
      parse_run(args);
    } catch (const std::exception& e) {
      const std::string where = axis < c.grid.axes.size()
                                    ? c.grid.axes[axis].flag + " value '" + c.grid.axes[axis].values[value] + "'"
                                    : std::string("the options");
      throw bad(where + ": " + e.what());
    }
  };
  check(c.grid.axes.size(), 0);
  for (std::size_t a = 0; a < c.grid.axes.size(); ++a) {
    for (std::size_t v = 1; v < c.grid.axes[a].values.size(); ++v) check(a, v);
  }
  if (c.jobs == 0) c.jobs = usable_cores();
  return c;
}

int emit_slurm(const SweepCommand& c) {
  const std::string exe = self_executable();
  const std::string out = fs::absolute(c.out).lexically_normal().string();
  std::string grid;
  for (const auto& a : c.grid_args) grid += " " + shell_quote(a);
  const std::string tasks = std::to_string(c.slurm_tasks);
  std::ostringstream s;
  s << "#!/bin/sh\n"
       "# Submits a hurdle_quadruped campaign to Slurm: a job array of " << tasks
    << " shards, then a merge job\n"
       "# that runs when every shard has succeeded. Written by hurdle_quadruped sweep --emit-slurm.\n"
       "# Results: " << out << "/summary.csv (each shard's in " << out << "/shard-K/).\n"
       "set -eu\n"
       "exe=" << shell_quote(exe) << "\n"
       "out=" << shell_quote(out) << "\n"
       "mkdir -p \"$out\"\n"
       "partition=" << (c.slurm_partition.empty() ? "" : shell_quote("--partition=" + c.slurm_partition)) << "\n"
       "array=$(sbatch --parsable $partition --job-name=hurdle-sweep --array=0-" << c.slurm_tasks - 1
    << " --cpus-per-task=" << c.slurm_cpus << " --time=" << shell_quote(c.slurm_time)
    << " --chdir=" << shell_quote(fs::current_path().string()) << " --output=\"$out/slurm-%A_%a.log\" <<EOF\n"
       "#!/bin/sh\n"
       "exec \"$exe\" sweep" << grid << " --shard \\$SLURM_ARRAY_TASK_ID/" << tasks
    << " --jobs \\$SLURM_CPUS_PER_TASK --run-timeout " << c.run_timeout << " --out \"$out/shard-\\$SLURM_ARRAY_TASK_ID\" -q\n"
       "EOF\n"
       ")\n"
       "array=${array%%;*}\n"
       "merge=$(sbatch --parsable $partition --job-name=hurdle-merge --dependency=afterok:$array --time=01:00:00"
       " --chdir=" << shell_quote(fs::current_path().string()) << " --output=\"$out/slurm-merge-%j.log\" <<EOF\n"
       "#!/bin/sh\n"
       "exec \"$exe\" sweep merge";
  for (int k = 0; k < c.slurm_tasks; ++k) s << " \"$out/shard-" << k << "\"";
  s << " --out \"$out\" -q\n"
       "EOF\n"
       ")\n"
       "merge=${merge%%;*}\n"
       "echo \"submitted: array job $array (" << tasks << " tasks), merge job $merge; results in $out/summary.csv\"\n"
       "echo \"$array $merge\" > \"$out/slurm-jobs\"\n";
  check_output_file("--emit-slurm", c.emit_slurm);
  write_file_atomically("--emit-slurm", c.emit_slurm, s.str());
  ::chmod(c.emit_slurm.c_str(), 0755);
  if (!c.quiet)
    std::cerr << "sweep: wrote " << c.emit_slurm << ": " << c.grid.size() << " runs in " << c.slurm_tasks
            << " array tasks of " << c.slurm_cpus << " CPUs; submit with: sh " << c.emit_slurm << '\n';
  return 0;
}

int run_sweep(const SweepCommand& c) {
  const fs::path dir(c.out);
  open_campaign_dir(dir, campaign_identity(c.grid, c.shard));
  const fs::path runs_file = dir / "runs.jsonl";
  std::vector<RunRecord> done = read_runs(runs_file, true);
  std::set<std::size_t> recorded;
  for (const auto& r : done) recorded.insert(r.index);
  std::vector<std::size_t> todo;
  std::size_t in_shard = 0;
  for (std::size_t i = c.shard.index; i < c.grid.size(); i += c.shard.count) {
    ++in_shard;
    if (!recorded.count(i)) todo.push_back(i);
  }
  const fs::path work = dir / ".runs";
  prepare_output_dir("--out", work.string());
  const std::string exe = self_executable();
  const int fd = ::open(runs_file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  if (fd < 0) throw bad("--out: cannot open " + runs_file.string() + ": " + std::strerror(errno));
  if (!c.quiet) {
    std::cerr << "sweep " << c.grid.scenario << ": " << c.grid.size() << " runs (" << c.grid.points() << " points x "
              << c.grid.seeds.size() << " seeds)";
    if (c.shard.active()) std::cerr << ", shard " << c.shard.index << "/" << c.shard.count << ": " << in_shard;
    std::cerr << "; " << (in_shard - todo.size()) << " already in " << runs_file.string() << ", " << todo.size()
              << " to run on " << c.jobs << " jobs\n";
  }
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  const Clock::time_point start = Clock::now();
  std::vector<Worker> running;
  std::size_t next = 0, finished = 0, failed = 0;
  while (next < todo.size() || !running.empty()) {
    while (static_cast<int>(running.size()) < c.jobs && next < todo.size()) {
      Worker w;
      w.index = todo[next++];
      w.json = work / ("run-" + std::to_string(w.index) + ".json");
      w.err = work / ("run-" + std::to_string(w.index) + ".err");
      fs::remove(w.json);
      std::vector<std::string> args = c.grid.arguments(w.index);
      args.insert(args.end(), {"--json", w.json.string(), "-q"});
      w.started = Clock::now();
      w.pid = spawn(exe, args, w.err);
      running.push_back(w);
    }
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid <= 0) {
      const Clock::time_point now = Clock::now();
      for (Worker& w : running) {
        if (c.run_timeout > 0 && !w.timed_out &&
            std::chrono::duration<double>(now - w.started).count() > c.run_timeout) {
          w.timed_out = true;
          ::kill(w.pid, SIGKILL);
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      continue;
    }
    const auto it = std::find_if(running.begin(), running.end(), [pid](const Worker& w) { return w.pid == pid; });
    if (it == running.end()) continue;
    const Worker w = *it;
    running.erase(it);
    const double wall = std::chrono::duration<double>(Clock::now() - w.started).count();
    nlohmann::json line = finish_record(c.grid, w, status, wall);
    const bool ok = line["status"] == "ok";
    append_line(fd, line.dump());
    fs::remove(w.json);
    fs::remove(w.err);
    ++finished;
    if (!ok) ++failed;
    if (!c.quiet) {
      const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
      const double eta = elapsed / static_cast<double>(finished) * static_cast<double>(todo.size() - finished);
      if (!ok) std::cerr << (tty ? "\r\033[K" : "") << "sweep: run " << w.index << " failed: " << line["error"].get<std::string>() << '\n';
      std::cerr << (tty ? "\r\033[K" : "") << "sweep: " << finished << "/" << todo.size() << " done, " << failed
                << " failed, elapsed " << duration(elapsed) << ", ETA " << duration(eta) << (tty ? "" : "\n")
                << std::flush;
    }
  }
  if (!c.quiet && tty) std::cerr << '\n';
  ::close(fd);
  std::error_code ec;
  fs::remove(work, ec);
  write_summary(dir, c.grid, read_runs(runs_file, false), true);
  if (!c.quiet && failed > 0) std::cerr << "sweep: " << failed << " runs failed; their errors are in " << runs_file.string() << '\n';
  return 0;
}

int merge_main(int argc, char** argv) {
  std::vector<std::string> inputs;
  std::string out;
  bool quiet = false;
  for (int k = 3; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--out") {
      if (k + 1 >= argc) throw bad("--out needs a value");
      out = argv[++k];
    } else if (a == "-q" || a == "--quiet") {
      quiet = true;
    } else if (a == "-h" || a == "--help") {
      std::cout << kSweepHelp;
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      throw bad("sweep merge: unknown option " + a);
    } else {
      inputs.push_back(a);
    }
  }
  if (inputs.empty()) throw bad("sweep merge: no shard directories given (sweep merge DIR... --out DIR)");
  if (out.empty()) throw bad("sweep merge: --out DIR is required");
  std::optional<Grid> grid;
  nlohmann::json grid_json;
  std::map<std::size_t, RunRecord> runs;
  std::set<std::size_t> shards;
  std::size_t shard_count = 0, duplicates = 0;
  for (const auto& in : inputs) {
    const fs::path gf = fs::path(in) / "grid.json";
    if (!fs::exists(gf)) throw bad("sweep merge: '" + in + "' is not a campaign directory (no grid.json)");
    const nlohmann::json id = nlohmann::json::parse(read_file(gf), nullptr, false);
    if (id.is_discarded() || !id.contains("grid")) throw bad("sweep merge: " + gf.string() + " is not a grid file");
    if (!grid) {
      grid = Grid::from_json(id["grid"]);
      grid_json = id["grid"];
    } else if (id["grid"] != grid_json) {
      throw bad("sweep merge: '" + in + "' is a campaign of a different grid from '" + inputs.front() + "'");
    }
    if (id["shard"].is_object()) {
      const std::size_t n = id["shard"]["count"].get<std::size_t>();
      if (shard_count != 0 && n != shard_count) throw bad("sweep merge: '" + in + "' is a shard of " + std::to_string(n) + ", the others of " + std::to_string(shard_count));
      shard_count = n;
      shards.insert(id["shard"]["index"].get<std::size_t>());
    }
    for (auto& r : read_runs(fs::path(in) / "runs.jsonl", false)) {
      if (r.index >= grid->size()) throw bad("sweep merge: '" + in + "' has run " + std::to_string(r.index) + ", past the grid's " + std::to_string(grid->size()));
      if (!runs.emplace(r.index, r).second) ++duplicates;
    }
  }
  const nlohmann::json identity = {{"grid", grid_json}, {"shard", nullptr}};
  const fs::path dir(out);
  open_campaign_dir(dir, identity);
  std::string lines;
  std::vector<RunRecord> all;
  for (auto& [index, r] : runs) {
    lines += r.line.dump() + "\n";
    all.push_back(r);
  }
  write_file_atomically("--out", (dir / "runs.jsonl").string(), lines);
  if (!quiet) {
    std::cerr << "sweep merge: " << all.size() << " of " << grid->size() << " runs from " << inputs.size() << " directories";
    if (shard_count > 0) std::cerr << " (shards " << shards.size() << " of " << shard_count << ")";
    if (duplicates > 0) std::cerr << "; " << duplicates << " duplicate runs ignored";
    std::cerr << '\n';
  }
  write_summary(dir, *grid, all, !quiet);
  return 0;
}

int summary_main(int argc, char** argv) {
  if (argc != 4) throw bad("sweep summary DIR: one campaign directory");
  const fs::path dir(argv[3]);
  const fs::path gf = dir / "grid.json";
  if (!fs::exists(gf)) throw bad("sweep summary: '" + dir.string() + "' is not a campaign directory (no grid.json)");
  const nlohmann::json id = nlohmann::json::parse(read_file(gf), nullptr, false);
  if (id.is_discarded() || !id.contains("grid")) throw bad("sweep summary: " + gf.string() + " is not a grid file");
  write_summary(dir, Grid::from_json(id["grid"]), read_runs(dir / "runs.jsonl", false), true);
  return 0;
}

int table_main(int argc, char** argv) {
  bool per_point = false;
  std::vector<campaign::NamedSummary> campaigns;
  for (int k = 3; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--per-point") {
      per_point = true;
      continue;
    }
    if (!a.empty() && a[0] == '-') throw bad("sweep table: unknown option " + a);
    const fs::path dir(a);
    const fs::path sf = dir / "summary.json";
    if (!fs::exists(sf)) throw bad("sweep table: '" + a + "' has no summary.json (run sweep summary DIR first)");
    const nlohmann::json s = nlohmann::json::parse(read_file(sf), nullptr, false);
    if (s.is_discarded() || !s.contains("grid") || !s.contains("total") || !s.contains("groups"))
      throw bad("sweep table: " + sf.string() + " is not a campaign summary");
    // The build of the first run that recorded one: a campaign is one binary.
    std::string build;
    for (const auto& r : read_runs(dir / "runs.jsonl", false)) {
      const nlohmann::json& b = r.line.value("result", nlohmann::json::object()).value("build", nlohmann::json::object());
      if (!b.is_object() || !b.contains("git_commit") || !b["git_commit"].is_string()) continue;
      build = b["git_commit"].get<std::string>().substr(0, 7) + (b.value("git_dirty", false) ? "+" : "");
      break;
    }
    // The directory as given (e.g. band-screen/lms-5-seeds), without a trailing '/'.
    fs::path name = dir.lexically_normal();
    if (name.filename().empty()) name = name.parent_path();
    campaigns.push_back({name.string(), s, build});
  }
  if (campaigns.empty()) throw bad("sweep table: no campaign directories given (sweep table DIR...)");
  std::cout << campaign::markdown_table(campaigns, per_point);
  return 0;
}

}  // namespace

int sweep_main(int argc, char** argv) {
  try {
    for (int k = 2; k < argc; ++k) {
      const std::string a = argv[k];
      if (a == "-h" || a == "--help") {
        std::cout << kSweepHelp;
        return 0;
      }
    }
    if (argc > 2 && std::string(argv[2]) == "merge") return merge_main(argc, argv);
    if (argc > 2 && std::string(argv[2]) == "summary") return summary_main(argc, argv);
    if (argc > 2 && std::string(argv[2]) == "table") return table_main(argc, argv);
    const SweepCommand c = parse_sweep(argc, argv);
    if (!c.emit_slurm.empty()) return emit_slurm(c);
    return run_sweep(c);
  } catch (const std::exception& e) {
    std::cerr << "hurdle_quadruped sweep: " << e.what() << '\n';
    return 2;
  }
}

}  // namespace quadruped::cli
