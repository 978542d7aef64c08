#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Tables and a plot from hurdle_bench's grid/ output (grid_bench.cpp).

  hurdle_bench --benchmark_filter='grid/' --benchmark_repetitions=3 \
      --benchmark_out=grid.json --benchmark_out_format=json
  bench/grid.py grid.json [more.json ...] --l2 1048576 --table bench/figures/grid.md --plot bench/figures/grid.png

Prints the LMS goal (ns per cell from the smallest grid to the largest whose
state fits in L2, at each n_f), the complexity fits and a condensed table;
--table writes every configuration, --plot ns per cell against the state's
bytes, one panel per n_f, one line per predictor. CPU times, the median of
the repetitions.
"""
import argparse
import json
import re
import statistics
from collections import defaultdict

NAME = re.compile(r"grid/(phase|tick)/(\w+)/ns:(\d+)/np:(\d+)/nf:(\d+)")


def load(paths):
    """Every file's runs are pooled (separate processes of one build); the fits are the last file's."""
    runs = defaultdict(list)
    fits = {}
    docs = []
    for path in paths:
        with open(path) as f:
            docs.append(json.load(f))
    for b in (b for doc in docs for b in doc["benchmarks"]):
        if b.get("error_occurred"):
            continue
        if b.get("run_type") == "aggregate":
            if b.get("aggregate_name") in ("BigO", "RMS"):
                fits[(b["name"].split("_")[0], b["aggregate_name"])] = b
            continue
        m = NAME.fullmatch(b.get("run_name", b["name"]))
        if m:
            kind, pred, ns, np_, nf = m.groups()
            runs[(kind, pred, int(ns), int(np_), int(nf))].append(b)
    return docs[0].get("context", {}), runs, fits


def ns_time(b):
    unit = {"ns": 1.0, "us": 1e3, "ms": 1e6, "s": 1e9}[b.get("time_unit", "ns")]
    return b["cpu_time"] * unit


def summarise(runs):
    out = {}
    for key, bs in runs.items():
        t = statistics.median(ns_time(b) for b in bs)
        out[key] = {"ns": t, "bytes": bs[0].get("state_bytes", 0), "flops": bs[0].get("flops", 0)}
        if key[0] == "phase":
            out[key]["per_cell"] = t / key[2]
    return out


def kib(b):
    return f"{b / 1024:.0f}" if b >= 10240 else f"{b / 1024:.1f}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("json", nargs="+")
    ap.add_argument("--l2", type=int, default=1 << 20, help="L2 bytes per core (getconf LEVEL2_CACHE_SIZE)")
    ap.add_argument("--table", help="write every configuration as a Markdown table here")
    ap.add_argument("--plot", help="write the PNG here")
    args = ap.parse_args()
    _, runs, fits = load(args.json)
    s = summarise(runs)
    preds = [p for p in ("Lms", "Nlms", "Newton", "Rls") if any(k[1] == p for k in s)]
    grids = sorted({k[2:] for k in s})

    print(f"L2 = {args.l2} bytes")
    for nf in sorted({g[2] for g in grids}):
        fit = [g for g in grids if g[2] == nf and ("phase", "Lms") + g in s
               and s[("phase", "Lms") + g]["bytes"] <= args.l2]
        if not fit:
            continue
        small = min(fit, key=lambda g: g[0] * g[1])
        large = max(fit, key=lambda g: g[0] * g[1])
        per = [s[("phase", "Lms") + g]["per_cell"] for g in fit]
        a, b = s[("phase", "Lms") + small]["per_cell"], s[("phase", "Lms") + large]["per_cell"]
        print(f"Lms n_f={nf}: {len(fit)} grids fit in L2; ns/cell smallest {small} {a:.2f}, largest {large} {b:.2f}"
              f" (ratio {b / a:.2f}); max/min over the fitting grids {max(per) / min(per):.2f}")
    for p in preds:
        big, rms = fits.get((f"grid/phase/{p}", "BigO")), fits.get((f"grid/phase/{p}", "RMS"))
        if big and rms:
            unit = {"ns": 1.0, "us": 1e3, "ms": 1e6}[big.get("time_unit", "ns")]
            print(f"fit {p}: time = {big['cpu_coefficient'] * unit:.3f} ns x flops, RMS {rms['rms'] * 100:.0f} %")

    header = "| n_s | n_p | n_f | " + " | ".join(f"KiB {p}" for p in preds) + " | " + \
        " | ".join(f"ns/cell {p}" for p in preds) + " | " + " | ".join(f"tick ns {p}" for p in preds) + " |"
    sep = "|" + "---|" * (3 + 3 * len(preds))

    def row(g):
        cells = [str(v) for v in g]
        cells += [kib(s[("phase", p) + g]["bytes"]) if ("phase", p) + g in s else "-" for p in preds]
        cells += [f"{s[('phase', p) + g]['per_cell']:.1f}" if ("phase", p) + g in s else "-" for p in preds]
        cells += [f"{s[('tick', p) + g]['ns']:.0f}" if ("tick", p) + g in s else "-" for p in preds]
        return "| " + " | ".join(cells) + " |"

    if args.table:
        with open(args.table, "w") as f:
            f.write(f"<!-- bench/grid.py {' '.join(args.json)}: CPU time, median of the runs -->\n")
            f.write(header + "\n" + sep + "\n")
            for g in grids:
                f.write(row(g) + "\n")
    print(header)
    print(sep)
    for g in grids:
        if g[1] == 40 or (g[0], g[1], g[2]) in ((5, 16, 8), (160, 64, 32)):
            print(row(g))

    if args.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        nfs = sorted({g[2] for g in grids})
        fig, axes = plt.subplots(1, len(nfs), figsize=(4.2 * len(nfs), 3.8), sharey=True)
        for ax, nf in zip(axes if len(nfs) > 1 else [axes], nfs):
            for p in preds:
                pts = sorted((s[("phase", p) + g]["bytes"], s[("phase", p) + g]["per_cell"])
                             for g in grids if g[2] == nf and ("phase", p) + g in s)
                ax.plot([x for x, _ in pts], [y for _, y in pts], marker="o", ms=3, label=p)
            ax.axvline(args.l2, color="grey", ls="--", lw=1)
            ax.text(args.l2, 0.98, " L2", transform=ax.get_xaxis_transform(), va="top", color="grey")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_title(f"n_f = {nf}")
            ax.set_xlabel("state of the detection stage, bytes")
            ax.grid(True, which="both", lw=0.3)
        (axes[0] if len(nfs) > 1 else axes).set_ylabel("per-phase update, ns per cell")
        (axes[0] if len(nfs) > 1 else axes).legend()
        fig.suptitle("DetectionStage<P, ConfidenceRate, GaussianGain>::update, n_s in {5,10,40,160} x n_p in {16,40,64}")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)


if __name__ == "__main__":
    main()
