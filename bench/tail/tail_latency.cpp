// SPDX-License-Identifier: MIT
/// @file
/// hurdle_tail: the tick's latency distribution over a million ticks on one pinned
/// core, per predictor and size, with the timed loop sealed by seccomp strict mode.
///
/// Each (controller, size, repetition) runs in a forked child that
///   1. pins itself to one core (sched_setaffinity) and locks its pages
///      (mlockall, best effort), builds the controller, walks 60 strides and
///      touches its sample buffer, all before timing;
///   2. enters SECCOMP_MODE_STRICT: from here the kernel kills it with
///      SIGKILL on any system call but read, write, _exit and sigreturn;
///   3. ticks N times at dt = 1 ms back to back, each tick timed with the TSC
///      (no clock_gettime), and reads the global operator-new count before
///      and after the loop (support/alloc_counter.cpp);
///   4. writes its header and the N samples to a pipe and leaves with the
///      raw exit system call (glibc's _exit is exit_group, which strict mode
///      does not allow).
/// The parent reads the samples, reports a child killed by a signal as a
/// failure, and computes the quantiles. A child that finishes has made no
/// system call in its timed loop, since any would have killed it; that it
/// would is shown by --self-test, which makes one (getppid) per tick.
#include <hurdle/controller.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/nlms.hpp>
#include <hurdle/predict/rls.hpp>

#include <linux/seccomp.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "support/alloc_counter.hpp"
#include "support/tick_fixture.hpp"
#include "support/timing.hpp"

namespace hurdle_bench {
namespace {

/// Bit 31 of a sample marks a tick that completed a phase; the low 31 bits
/// are its TSC ticks less the timer's own cost (saturated: 2^31 ticks is ~1 s).
constexpr std::uint32_t kPhaseBit = 0x80000000u;
constexpr std::uint32_t kTickMask = 0x7fffffffu;

struct Options {
  long ticks = 1000000;
  int repetitions = 3;
  int cpu = 1;
  bool seccomp = true;
  bool self_test = false;
  std::string filter;  ///< substring of "<predictor>/<size>"
};

/// What a child sends before its samples.
struct ChildHeader {
  std::uint64_t ticks = 0;
  std::uint64_t allocations = 0;    ///< operator new calls inside the timed loop
  std::uint64_t not_ok = 0;         ///< ticks whose status was not TickStatus::ok
  std::uint64_t phase_ticks = 0;
  std::uint64_t overhead_ticks = 0;  ///< subtracted from every sample
  std::uint64_t loop_ticks = 0;      ///< TSC ticks of the whole timed loop
  std::int32_t cpu = -1;            ///< the core the loop started on (sched_getcpu, before sealing)
  std::int32_t locked = 0;          ///< mlockall succeeded
  std::int32_t sealed = 0;          ///< seccomp strict mode was entered
};

bool write_all(int fd, const void* data, std::size_t size) noexcept {
  const auto* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::write(fd, p, size);
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

bool read_all(int fd, void* data, std::size_t size) {
  auto* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = ::read(fd, p, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<std::size_t>(n);
  }
  return true;
}

[[noreturn]] void raw_exit(int code) noexcept {
  ::syscall(SYS_exit, code);
  __builtin_unreachable();
}

/// The machine's own floor: 1 us of spinning on the TSC, about one tick,
/// touching no memory, so its tail is what interrupts and preemptions alone
/// add to a tick; what a controller tick adds beyond it is its own (or its
/// caches refilled after another process ran).
struct SpinFixture {
  std::uint64_t spin_ticks;
  explicit SpinFixture(const GridShape&) : spin_ticks(static_cast<std::uint64_t>(1000.0 / ns_per_tick())) {}
  hurdle::TickResult tick() noexcept {
    const std::uint64_t until = __rdtsc() + spin_ticks;
    while (__rdtsc() < until) {
    }
    return {};
  }
};

/// The child's whole life; never returns. `Fixture` is TickFixture<Controller> or SpinFixture.
template <class Fixture>
[[noreturn]] void child(const GridShape& shape, const Options& opt, int fd) {
  cpu_set_t set;
  CPU_ZERO(&set);
  CPU_SET(opt.cpu, &set);
  if (::sched_setaffinity(0, sizeof set, &set) != 0) raw_exit(3);
  ChildHeader h;
  h.locked = ::mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
  h.overhead_ticks = timer_overhead_ticks();
  auto fixture = std::make_unique<Fixture>(shape);
  std::vector<std::uint32_t> samples(static_cast<std::size_t>(opt.ticks), 0u);  // zeroed: every page touched
  h.cpu = ::sched_getcpu();
  if (opt.seccomp) {
    if (::prctl(PR_SET_SECCOMP, SECCOMP_MODE_STRICT) != 0) raw_exit(4);
    h.sealed = 1;
  }
  const std::uint64_t overhead = h.overhead_ticks;
  const std::uint64_t allocations_before = allocation_count();
  const std::uint64_t loop_start = tsc_begin();
  for (auto& sample : samples) {
    const std::uint64_t t0 = tsc_begin();
    const hurdle::TickResult r = fixture->tick();
    const std::uint64_t t1 = tsc_end();
    if (opt.self_test) (void)::syscall(SYS_getppid);
    const std::uint64_t dt = t1 - t0 > overhead ? t1 - t0 - overhead : 0;
    sample = static_cast<std::uint32_t>(std::min<std::uint64_t>(dt, kTickMask)) | (r.phase_completed ? kPhaseBit : 0u);
    h.not_ok += r.status != hurdle::TickStatus::ok;
    h.phase_ticks += r.phase_completed;
  }
  h.loop_ticks = tsc_end() - loop_start;
  h.allocations = allocation_count() - allocations_before;
  h.ticks = samples.size();
  const bool ok = write_all(fd, &h, sizeof h) && write_all(fd, samples.data(), samples.size() * sizeof samples[0]);
  raw_exit(ok ? 0 : 5);
}

struct Quantiles {
  double p50 = 0, p99 = 0, p999 = 0, max = 0;
  std::size_t n = 0;
  std::size_t over_10us = 0;  ///< samples above 10 us: interrupts, preemptions
};

Quantiles quantiles(std::vector<std::uint32_t>& v, double ns_per) {
  Quantiles q;
  q.n = v.size();
  if (v.empty()) return q;
  std::sort(v.begin(), v.end());
  const auto at = [&](double p) {
    return static_cast<double>(v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))]) * ns_per;
  };
  q.p50 = at(0.5);
  q.p99 = at(0.99);
  q.p999 = at(0.999);
  q.max = static_cast<double>(v.back()) * ns_per;
  q.over_10us = static_cast<std::size_t>(
      v.end() - std::upper_bound(v.begin(), v.end(), static_cast<std::uint32_t>(10000.0 / ns_per)));
  return q;
}

struct RunResult {
  bool ok = false;
  std::string failure;
  ChildHeader header;
  Quantiles all, phase;
};

template <class Fixture>
RunResult run_once(const GridShape& shape, const Options& opt) {
  RunResult res;
  int fds[2];
  if (::pipe(fds) != 0) {
    res.failure = "pipe failed";
    return res;
  }
  std::fflush(stdout);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::close(fds[0]);
    child<Fixture>(shape, opt, fds[1]);
  }
  ::close(fds[1]);
  std::vector<std::uint32_t> samples;
  bool got = read_all(fds[0], &res.header, sizeof res.header);
  if (got) {
    samples.resize(res.header.ticks);
    got = read_all(fds[0], samples.data(), samples.size() * sizeof samples[0]);
  }
  ::close(fds[0]);
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (WIFSIGNALED(status)) {
    res.failure = std::string("child killed by signal ") + std::to_string(WTERMSIG(status)) +
                  (WTERMSIG(status) == SIGKILL ? " (SIGKILL: a system call under seccomp strict mode)" : "");
    return res;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !got) {
    res.failure = "child exited with " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    return res;
  }
  const double ns_per = ns_per_tick();
  std::vector<std::uint32_t> all, phase;
  all.reserve(samples.size());
  phase.reserve(res.header.phase_ticks);
  for (std::uint32_t s : samples) {
    all.push_back(s & kTickMask);
    if (s & kPhaseBit) phase.push_back(s & kTickMask);
  }
  res.all = quantiles(all, ns_per);
  res.phase = quantiles(phase, ns_per);
  res.ok = true;
  return res;
}

struct Case {
  std::string name;  ///< "<predictor>/<size>"
  RunResult (*run)(const GridShape&, const Options&);
  GridShape shape;
  std::vector<RunResult> runs;
};

template <class P>
void add_cases(std::vector<Case>& cases) {
  for (const BenchSize& size : kBenchSizes) {
    cases.push_back({std::string(P::name) + "/" + size.name, &run_once<TickFixture<hurdle::Controller<P>>>, size.shape, {}});
  }
}

/// A time in us with three significant digits or more.
std::string us(double ns) {
  char buf[32];
  const double u = ns * 1e-3;
  std::snprintf(buf, sizeof buf, u < 10 ? "%.2f" : u < 100 ? "%.1f" : "%.0f", u);
  return buf;
}

/// "median (min-max)" of one field over the repetitions, us.
std::string spread(const std::vector<RunResult>& runs, double Quantiles::*field, Quantiles RunResult::*which) {
  std::vector<double> v;
  for (const auto& r : runs) v.push_back(r.*which.*field);
  std::sort(v.begin(), v.end());
  if (v.empty()) return "-";
  return us(v[v.size() / 2]) + " (" + us(v.front()) + "-" + us(v.back()) + ")";
}

double median_of(const std::vector<RunResult>& runs, double Quantiles::*field, Quantiles RunResult::*which) {
  std::vector<double> v;
  for (const auto& r : runs) v.push_back(r.*which.*field);
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

int usage() {
  std::fprintf(stderr,
               "usage: hurdle_tail [--ticks N] [--repetitions R] [--cpu C] [--filter SUBSTR] [--no-seccomp] "
               "[--self-test]\n");
  return 2;
}

}  // namespace
}  // namespace hurdle_bench

int main(int argc, char** argv) {
  using namespace hurdle_bench;
  Options opt;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    const bool has_value = a + 1 < argc;
    if (arg == "--ticks" && has_value) {
      opt.ticks = std::atol(argv[++a]);
    } else if (arg == "--repetitions" && has_value) {
      opt.repetitions = std::atoi(argv[++a]);
    } else if (arg == "--cpu" && has_value) {
      opt.cpu = std::atoi(argv[++a]);
    } else if (arg == "--filter" && has_value) {
      opt.filter = argv[++a];
    } else if (arg == "--no-seccomp") {
      opt.seccomp = false;
    } else if (arg == "--self-test") {
      opt.self_test = true;
    } else {
      return usage();
    }
  }
  if (opt.ticks <= 0 || opt.repetitions <= 0 || opt.cpu < 0) return usage();
  if (opt.self_test) {
    opt.ticks = std::min(opt.ticks, 1000L);
    opt.repetitions = 1;
  }

  std::vector<Case> cases;
  cases.push_back({"spin-1us", &run_once<SpinFixture>, kBioloid, {}});
  add_cases<hurdle::Lms>(cases);
  add_cases<hurdle::Nlms>(cases);
  add_cases<hurdle::Newton>(cases);
  add_cases<hurdle::Rls>(cases);
  cases.erase(std::remove_if(cases.begin(), cases.end(),
                             [&](const Case& c) { return c.name.find(opt.filter) == std::string::npos; }),
              cases.end());

  // Measured in the parent: the child may not read a clock once sealed.
  const double ns_per = ns_per_tick();
  std::printf("# hurdle_tail: %ld ticks x %d repetitions per case, dt = 1 ms back to back, core %d, seccomp %s%s\n",
              opt.ticks, opt.repetitions, opt.cpu, opt.seccomp ? "strict" : "off",
              opt.self_test ? ", SELF-TEST (one getppid per tick)" : "");
  std::printf("# TSC %.4f ns/tick; build %s\n", ns_per,
#ifdef HURDLE_BENCH_BUILD
              HURDLE_BENCH_BUILD
#else
              "unknown"
#endif
  );
  int failures = 0;
  // Repetitions outermost: a slow spell of the machine falls on one
  // repetition of many cases, not on every repetition of one.
  for (int rep = 0; rep < opt.repetitions; ++rep) {
    for (Case& c : cases) {
      RunResult r = c.run(c.shape, opt);
      const ChildHeader& h = r.header;
      if (!r.ok) {
        ++failures;
        std::printf("%-16s rep %d: FAILED: %s\n", c.name.c_str(), rep, r.failure.c_str());
        continue;
      }
      std::printf(
          "%-16s rep %d: core %d sealed %d locked %d allocs %llu not_ok %llu phase_ticks %llu | all p50 %.0f p99 "
          "%.0f p99.9 %.0f max %.0f | phase p50 %.0f p99 %.0f p99.9 %.0f max %.0f ns | >10us %.0f/s\n",
          c.name.c_str(), rep, h.cpu, h.sealed, h.locked, static_cast<unsigned long long>(h.allocations),
          static_cast<unsigned long long>(h.not_ok), static_cast<unsigned long long>(h.phase_ticks), r.all.p50,
          r.all.p99, r.all.p999, r.all.max, r.phase.p50, r.phase.p99, r.phase.p999, r.phase.max,
          static_cast<double>(r.all.over_10us) / (static_cast<double>(h.loop_ticks) * ns_per * 1e-9));
      std::fflush(stdout);
      if (h.allocations != 0) ++failures;
      c.runs.push_back(std::move(r));
    }
  }

  std::printf("\nus, median (min-max) over %d repetitions of %ld ticks\n\n", opt.repetitions, opt.ticks);
  std::printf("| case | all p50 | all p99 | all p99.9 | all max | phase p50 | phase p99 | phase p99.9 | phase max | "
              "phase p99.9 / p50 | allocs |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : cases) {
    if (c.runs.empty()) continue;
    std::uint64_t allocs = 0;
    for (const auto& r : c.runs) allocs += r.header.allocations;
    const double ratio = median_of(c.runs, &Quantiles::p999, &RunResult::phase) /
                         std::max(1.0, median_of(c.runs, &Quantiles::p50, &RunResult::phase));
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %.2f | %llu |\n", c.name.c_str(),
                spread(c.runs, &Quantiles::p50, &RunResult::all).c_str(),
                spread(c.runs, &Quantiles::p99, &RunResult::all).c_str(),
                spread(c.runs, &Quantiles::p999, &RunResult::all).c_str(),
                spread(c.runs, &Quantiles::max, &RunResult::all).c_str(),
                spread(c.runs, &Quantiles::p50, &RunResult::phase).c_str(),
                spread(c.runs, &Quantiles::p99, &RunResult::phase).c_str(),
                spread(c.runs, &Quantiles::p999, &RunResult::phase).c_str(),
                spread(c.runs, &Quantiles::max, &RunResult::phase).c_str(), ratio,
                static_cast<unsigned long long>(allocs));
  }
  return failures == 0 ? 0 : 1;
}
