#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Compares two detection stages of `detect` runs over seeds.

    for s in $(seq 1 10); do
      hurdle_quadruped detect --robot aibo --seed $s -q --json runs/aibo_$s.json --out runs/aibo_$s
    done
    /usr/bin/python3 examples/ode_quadruped/plot/compare_predictors.py runs/aibo_*.json [--a lms-adaptive --b newton-adaptive]

Per stage, mean and a 95 % t interval over the runs of: the prediction
error before the first obstacle (mean |d| of strides 30-34), strides to
converge (first stride from which the stride-mean |d| of the cells without
an obstacle stays below 0.025 for 5 strides; from the run's cells_<stage>.csv),
the share of obstacle cells detected, false detections, the absorbed share,
and the mean rate mu over strides 5-25 (before the confidence grows). Then
the paired difference b - a with its interval and the seeds where b is better.
--png FILE also draws each measure's two means with their intervals (200 dpi,
and a PDF beside it). Needs Debian's python3-numpy (and python3-matplotlib
for --png); run with /usr/bin/python3.
"""
import argparse
import csv
import json
import math
import os
import sys

try:
    import numpy as np
except ImportError:
    sys.exit(f"compare_predictors.py: python3-numpy missing for {sys.executable}. On Debian: apt-get install "
             "python3-numpy, and run the script with Debian's /usr/bin/python3")

T95 = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26, 10: 2.23, 11: 2.20,
       12: 2.18, 13: 2.16, 14: 2.14, 15: 2.13, 19: 2.09, 29: 2.05}


def t95(df):
    return T95.get(df, 1.96 if df > 29 else T95[max(k for k in T95 if k <= df)])


def interval(x):
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if len(x) < 2:
        return float(x.mean()) if len(x) else float("nan"), float("nan")
    return float(x.mean()), t95(len(x) - 1) * float(x.std(ddof=1)) / math.sqrt(len(x))


def from_cells(path, ns, level=0.025, hold=5):
    """Strides to converge and the early mean rate, from one stage's cells CSV."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    stride = np.array([int(r["stride"]) for r in rows])
    n = stride.max() + 1
    err, cnt, mu, mucnt = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    for r, k in zip(rows, stride):
        for i in range(ns):
            if r[f"hit{i}"] == "0":
                err[k] += abs(float(r[f"d{i}"]))
                cnt[k] += 1
            mu[k] += float(r[f"mu{i}"])
            mucnt[k] += 1
    e = err / np.maximum(cnt, 1)
    converged = float("nan")
    for k in range(n - hold):
        if np.all(e[k:k + hold] < level):
            converged = k
            break
    return converged, float((mu[5:26] / np.maximum(mucnt[5:26], 1)).mean())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="detect --json files (each with its --out directory beside it, same name)")
    ap.add_argument("--a", default="lms-adaptive")
    ap.add_argument("--b", default="newton-adaptive")
    ap.add_argument("--png", help="also draw the measures to this PNG (and a PDF beside it)")
    a = ap.parse_args()
    keys = ["error_before", "strides_to_converge", "detected_share", "false_detections", "absorbed", "early_rate"]
    data = {a.a: {k: [] for k in keys}, a.b: {k: [] for k in keys}}
    seeds = []
    for path in a.runs:
        j = json.load(open(path))
        seeds.append(j.get("seed"))
        out_dir = os.path.splitext(path)[0]
        ns = None
        for c in j["configs"]:
            if c["name"] not in data:
                continue
            d = data[c["name"]]
            d["error_before"].append(c["error_before"] if c["error_before"] is not None else float("nan"))
            d["detected_share"].append(c["obstacle_cells_detected"] / max(1, c["obstacle_cells"]))
            d["false_detections"].append(c["false_detections"])
            d["absorbed"].append(c["absorbed"])
            cells = os.path.join(out_dir, f"cells_{c['name']}.csv")
            if ns is None and os.path.exists(cells):
                with open(cells) as f:
                    ns = sum(1 for h in f.readline().strip().split(",") if h.startswith("hit"))
            conv, rate = from_cells(cells, ns) if os.path.exists(cells) else (float("nan"), float("nan"))
            d["strides_to_converge"].append(conv)
            d["early_rate"].append(rate)
    print(f"{len(a.runs)} runs (seeds {seeds})")
    print(f"{'measure':22s} {a.a:>22s} {a.b:>22s} {'b - a (paired)':>22s}  b better")
    better_low = {"error_before": True, "strides_to_converge": True, "detected_share": False,
                  "false_detections": True, "absorbed": True, "early_rate": None}
    for k in keys:
        xa, xb = np.array(data[a.a][k], float), np.array(data[a.b][k], float)
        ma, ha = interval(xa)
        mb, hb = interval(xb)
        md, hd = interval(xb - xa)
        wins = "" if better_low[k] is None else str(int(np.sum((xb < xa) if better_low[k] else (xb > xa))))
        print(f"{k:22s} {ma:12.4g} ± {ha:<8.2g} {mb:12.4g} ± {hb:<8.2g} {md:12.4g} ± {hd:<8.2g}  {wins}")
    if a.png:
        import paper

        plt, _ = paper.need()
        fig, axes = plt.subplots(2, 3, figsize=(9, 5))
        for ax, k in zip(axes.flat, keys):
            for x, name, col in ((0, a.a, "tab:blue"), (1, a.b, "tab:orange")):
                m, h = interval(np.array(data[name][k], float))
                ax.errorbar([x], [m], yerr=[[0 if math.isnan(h) else h]], fmt="o", capsize=4, color=col, label=name)
            ax.set_xticks([0, 1])
            ax.set_xticklabels([a.a, a.b], fontsize=7)
            ax.set_xlim(-0.6, 1.6)
            ax.set_title(k.replace("_", " "))
            ax.grid(alpha=0.3, axis="y")
        fig.suptitle(f"{a.a} vs {a.b}: mean and 95 % t interval over {len(a.runs)} runs")
        fig.tight_layout()
        paper.save(fig, a.png)


if __name__ == "__main__":
    main()
