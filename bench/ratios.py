#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Tables from hurdle_bench's JSON output: per-phase update vs the naive baseline,
fraction of the core's peak, Newton vs LMS, controller ticks, the paired ratios
(pair/), and -O2 vs -O3.

  hurdle_bench --benchmark_repetitions=3 --benchmark_out=o3.json --benchmark_out_format=json
  bench/ratios.py o3.json                       # one build
  bench/ratios.py o3a.json o3b.json             # several runs of one build, pooled
  bench/ratios.py o3.json --o2 o2.json          # and the -O2 / -O3 comparison
  bench/ratios.py new.json --before old.json    # before/after of one build type
  bench/ratios.py ... --stat min                # minima instead of medians

Times are CPU times (the machine is shared, CPU time excludes other
processes' slices); with repetitions the median of the repetitions is used,
tail figures (p99, max) take the largest over the repetitions; --stat min
takes the minimum time (and the largest rate) instead of the median.
"""
import argparse
import json
import statistics
import sys
from collections import defaultdict


def load(paths):
    """Repetitions of every file are pooled (several runs of one build)."""
    runs = defaultdict(list)
    context = {}
    for path in paths:
        with open(path) as f:
            doc = json.load(f)
        context = context or doc.get("context", {})
        for b in doc["benchmarks"]:
            if b.get("run_type") == "aggregate" or b.get("error_occurred"):
                continue
            runs[b.get("run_name", b["name"])].append(b)
    return context, runs


def ns(b):
    unit = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[b.get("time_unit", "ns")]
    return b["cpu_time"] * unit


# How the repetitions of a case are summarised: the median, or (--stat min)
# the minimum, which slow spells of a shared machine do not move.
STAT = statistics.median


def summary(runs, name, key=None):
    rs = runs.get(name)
    if not rs:
        return None
    vals = [ns(r) if key is None else r.get(key) for r in rs]
    vals = [v for v in vals if v is not None]
    if not vals:
        return None
    # Rates (FLOPS, Hz) are best at their largest, times at their smallest.
    return max(vals) if STAT is min and key in ("FLOPS", "Hz") else STAT(vals)


def worst(runs, name, key):
    rs = runs.get(name)
    vals = [r[key] for r in rs or [] if key in r]
    return max(vals) if vals else None


def peaks(runs):
    out = {}
    for probe in ("machine_peak_avx512_fma", "machine_peak_avx2_fma", "machine_peak_sse2"):
        v = summary(runs, probe, "FLOPS")
        if v:
            out[probe.replace("machine_peak_", "")] = v
    clock = summary(runs, "machine_clock", "Hz")
    return out, clock


def fmt(v, digits=0):
    if v is None:
        return "-"
    return f"{v:.{digits}f}"


def phase_table(runs, peak, isa):
    names = sorted({n for n in runs if n.startswith("phase/hurdle/")})
    print("| predictor / rate / gain | size | hurdle ns | naive ns | naive/hurdle | flops | GFLOP/s | "
          f"% peak ({isa}, the build's) | % peak (AVX-512 FMA) | % peak (SSE2) | ns at peak | p99 ns | max ns |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in names:
        parts = n.split("/")
        combo, size = "/".join(parts[2:5]), parts[5]
        h = summary(runs, n)
        b = summary(runs, n.replace("/hurdle/", "/naive/"))
        flops = summary(runs, n, "flops")
        gf = flops / h if h else None  # flop per ns = GFLOP/s
        p512 = peak.get("avx512_fma")
        psse = peak.get("sse2")
        pown = peak.get(isa)
        print(f"| {combo} | {size} | {fmt(h)} | {fmt(b)} | {fmt(b / h if b and h else None, 1)} | {fmt(flops)} | "
              f"{fmt(gf, 2)} | {fmt(100 * gf * 1e9 / pown if pown else None, 1)} | "
              f"{fmt(100 * gf * 1e9 / p512 if p512 else None, 1)} | "
              f"{fmt(100 * gf * 1e9 / psse if psse else None, 1)} | {fmt(flops / p512 * 1e9 if p512 else None, 1)} | "
              f"{fmt(worst(runs, n, 'p99_ns'))} | {fmt(worst(runs, n, 'max_ns'))} |")


def newton_vs_lms(runs):
    print("| rate / gain | size | Newton ns | LMS ns | Newton/LMS | naive Newton / hurdle Newton |")
    print("|---|---|---:|---:|---:|---:|")
    for n in sorted(runs):
        if not n.startswith("phase/hurdle/Newton/"):
            continue
        parts = n.split("/")
        lms = n.replace("/Newton/", "/Lms/")
        h, l, b = summary(runs, n), summary(runs, lms), summary(runs, n.replace("/hurdle/", "/naive/"))
        print(f"| {parts[3]}/{parts[4]} | {parts[5]} | {fmt(h)} | {fmt(l)} | {fmt(h / l if h and l else None, 2)} | "
              f"{fmt(b / h if b and h else None, 1)} |")


def tick_table(runs):
    print("| controller | size | mean ns (CPU, plain loop) | no phase: p50 ns | p99.9 | max | "
          "phase completed: p50 ns | p99 | max | allocations in timed loop |")
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in sorted(runs):
        if not (n.startswith("tick/") and n.endswith("/mean")):
            continue
        _, ctl, size, _ = n.split("/")
        s = n.replace("/mean", "/split")
        allocs = sum(r["allocs"] for r in runs.get(s, [])) if s in runs else None
        print(f"| {ctl} | {size} | {fmt(summary(runs, n))} | {fmt(summary(runs, s, 'plain_p50_ns'))} | "
              f"{fmt(worst(runs, s, 'plain_p999_ns'))} | {fmt(worst(runs, s, 'plain_max_ns'))} | "
              f"{fmt(summary(runs, s, 'phase_p50_ns'))} | {fmt(worst(runs, s, 'phase_p99_ns'))} | "
              f"{fmt(worst(runs, s, 'phase_max_ns'))} | {fmt(allocs)} |")


def paired_table(runs):
    """pair/<first>-<second>/...: the two stages in alternating chunks; second/first per
    chunk pair. The ratio columns are medians over repetitions whatever --stat says:
    a ratio's minimum is not its best estimate."""
    names = sorted(n for n in runs if n.startswith("pair/"))
    if not names:
        return
    print("| pair (first-second) | predictor / rate / gain | size | first ns | second ns | second/first "
          "(median of chunk pairs) | quartiles |")
    print("|---|---|---|---:|---:|---:|---|")

    def med(n, key):
        vals = [r.get(key) for r in runs[n] if r.get(key) is not None]
        return statistics.median(vals) if vals else None

    for n in names:
        parts = n.split("/")
        pair, size = parts[1], parts[-1]
        case = "/".join(parts[2:-1])
        q25, q75 = med(n, "ratio_q25"), med(n, "ratio_q75")
        print(f"| {pair} | {case} | {size} | {fmt(summary(runs, n, 'first_ns'))} | "
              f"{fmt(summary(runs, n, 'second_ns'))} | {fmt(med(n, 'ratio'), 2)} | "
              f"{fmt(q25, 2)}-{fmt(q75, 2)} |")


def ode_table(runs):
    names = sorted(n for n in runs if n.startswith("ode/"))
    if not names:
        return
    print("| ODE step (sense + brain + physics) | ns per 1 ms step (CPU) | brain ns | physics ns | brain share |")
    print("|---|---:|---:|---:|---:|")
    for n in names:
        share = summary(runs, n, "brain_share")
        print(f"| {n} | {fmt(summary(runs, n))} | {fmt(summary(runs, n, 'brain_ns'))} | {fmt(summary(runs, n, 'physics_ns'))} | "
              f"{fmt(100 * share if share is not None else None, 1)} % |")


def compare_builds(o2, o3, labels=("-O2", "-O3")):
    print(f"| benchmark | {labels[0]} ns | {labels[1]} ns | ratio |")
    print("|---|---:|---:|---:|")
    slower = []
    for n in sorted(o3):
        if not (n.startswith("phase/") or n.startswith("tick/") or n.startswith("part/")) or n.endswith("/split"):
            continue
        a, b = summary(o2, n), summary(o3, n)
        if a and b:
            print(f"| {n} | {fmt(a)} | {fmt(b)} | {a / b:.2f} |")
            if n.startswith("phase/hurdle/") and a / b > 1.2:
                slower.append(n)
    print(f"\nhurdle per-phase cases with ratio > 1.2: {len(slower)}" + (": " + ", ".join(slower) if slower else ""))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("json", nargs="+", help="hurdle_bench --benchmark_format=json output(s) of one build")
    ap.add_argument("--o2", nargs="+", help="output(s) of a second build (e.g. -O2) compared against the first")
    ap.add_argument("--before", nargs="+", help="output(s) of an older build of the same flags: before/after table")
    ap.add_argument("--stat", choices=("median", "min"), default="median",
                    help="summary of a case's repetitions (default: median)")
    args = ap.parse_args()
    global STAT
    STAT = min if args.stat == "min" else statistics.median
    ctx, runs = load(args.json)
    print(f"build: {ctx.get('hurdle.build', '?')}; Eigen SIMD: {ctx.get('hurdle.eigen_simd', '?')}; "
          f"host: {ctx.get('host_name', '?')}; {ctx.get('date', '')}\n")
    peak, clock = peaks(runs)
    if clock:
        print(f"clock (dependent adds): {clock / 1e9:.2f} GHz; measured peaks: " +
              ", ".join(f"{k} {v / 1e9:.1f} GFLOP/s" for k, v in peak.items()) + "\n")
    # The instruction set the benchmarks were compiled for (support/main.cpp).
    isa = ctx.get("hurdle.build_isa", "sse2")
    phase_table(runs, peak, isa)
    print()
    newton_vs_lms(runs)
    print()
    tick_table(runs)
    print()
    paired_table(runs)
    print()
    ode_table(runs)
    if args.o2:
        _, o2 = load(args.o2)
        print()
        compare_builds(o2, runs)
    if args.before:
        _, before = load(args.before)
        print()
        compare_builds(before, runs, ("before", "after"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
