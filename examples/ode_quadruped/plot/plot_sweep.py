#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Success rate of a campaign against one grid variable, with 95 % Wilson intervals.

    /usr/bin/python3 examples/ode_quadruped/plot/plot_sweep.py DIR [DIR ...] --x distance [--group predictor]
        [--label TEXT ...] [--out FILE]

Each DIR is a `hurdle_quadruped sweep --out DIR` directory (its summary.json),
one line per DIR (named by --label, in order, else by the folder); DIR+DIR...
pools campaigns into one line (e.g. the same grid run for two seed ranges).
--x is any grid variable (e.g. distance, phases); --group draws one line per
value of another variable. Variables neither on x nor grouped are pooled:
their runs and successes add up and the interval is recomputed. Writes
FILE.png (200 dpi) and FILE.pdf (default DIR/success_vs_<x>).
Needs Debian's python3-matplotlib and python3-numpy (run with /usr/bin/python3).
"""
import argparse
import json
import math
import os
import re
import sys

import paper

plt, np = paper.need()


def wilson(successes, n, z=1.959963984540054):
    """95 % Wilson score interval of successes out of n, as campaign.cpp computes it."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def as_number(text):
    """'4.2L' -> 4.2, '16' -> 16.0; None for words."""
    m = re.fullmatch(r"([-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?)([A-Za-z]?)", str(text))
    return float(m.group(1)) if m else None


def load(d):
    """A campaign's summary.json and its grid, or exit saying what is wrong."""
    path = os.path.join(d, "summary.json")
    if not os.path.exists(path):
        sys.exit(f"plot_sweep.py: {path} not found; run `hurdle_quadruped sweep ... --out {d}` first")
    try:
        with open(path) as f:
            summary = json.load(f)
        return summary, summary["grid"]
    except (ValueError, KeyError) as e:
        sys.exit(f"plot_sweep.py: {path} is not a campaign summary ({e})")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", metavar="DIR", help="campaign directory (hurdle_quadruped sweep --out DIR)")
    ap.add_argument("--label", action="append", default=[], help="name of the next DIR's line (repeatable)")
    ap.add_argument("--x", required=True, help="grid variable on the x axis, e.g. distance")
    ap.add_argument("--group", help="grid variable with one line per value, e.g. predictor")
    ap.add_argument("--out", help="output file without extension (default DIR/success_vs_X)")
    ap.add_argument("--title", help="figure title (default: scenario and command summary)")
    a = ap.parse_args()

    if a.label and len(a.label) != len(a.dirs):
        sys.exit(f"plot_sweep.py: {len(a.label)} --label for {len(a.dirs)} directories")
    fig, axis = plt.subplots(figsize=(7, 4.2))
    all_runs = set()
    scenario = None
    curves = []
    for n_dir, spec in enumerate(a.dirs):
        # (group value, x value) -> [runs, successes], over every campaign of DIR+DIR...
        pooled = {}
        xs_text = []
        for d in spec.split("+"):
            summary, grid = load(d)
            scenario = scenario or grid["scenario"]
            names = [ax["flag"].lstrip("-") for ax in grid["axes"]]
            for v in [a.x] + ([a.group] if a.group else []):
                if v not in names:
                    sys.exit(f"plot_sweep.py: '{v}' is not a grid variable of {d}; its variables: {', '.join(names) or 'none'}")
            for g in summary["groups"]:
                key = (g["point"][a.group] if a.group else "", g["point"][a.x])
                r = pooled.setdefault(key, [0, 0])
                r[0] += g["runs"]
                r[1] += g["successes"]
            values = next(ax["values"] for ax in grid["axes"] if ax["flag"].lstrip("-") == a.x)
            xs_text += [x for x in values if x not in xs_text]
        d = spec
        name = a.label[n_dir] if a.label else (os.path.basename(os.path.normpath(d)) if len(a.dirs) > 1 else "")
        for line in sorted({k[0] for k in pooled}, key=str):
            label = " ".join(t for t in (name, f"{a.group} {line}" if a.group else "") if t) or None
            curves.append((label, xs_text, {x: pooled[(line, x)] for x in xs_text if (line, x) in pooled}))
        all_runs |= {n for n, _ in pooled.values()}
    xs_all = [x for _, xs, _ in curves for x in xs]
    numeric = all(as_number(x) is not None for x in xs_all)
    order = list(dict.fromkeys(xs_all))
    position = {x: (as_number(x) if numeric else k) for k, x in enumerate(order)}
    pos_sorted = sorted(set(position.values()))
    spacing = min((b - c for c, b in zip(pos_sorted, pos_sorted[1:])), default=1.0)
    offsets = [0.0] if len(curves) == 1 else [(k - (len(curves) - 1) / 2) for k in range(len(curves))]
    for (label, xs_text, pts), off in zip(curves, offsets):
        px = [position[x] + off * spacing * 0.08 for x in pts]
        nums = list(pts.values())
        rate = [s / n if n else float("nan") for n, s in nums]
        # max(0, ...): at a rate of 0 or 1 the rounded bound can cross the rate by an ulp.
        lo = [max(0.0, r - wilson(s, n)[0]) if n else 0 for r, (n, s) in zip(rate, nums)]
        hi = [max(0.0, wilson(s, n)[1] - r) if n else 0 for r, (n, s) in zip(rate, nums)]
        axis.errorbar(px, [100 * r for r in rate], yerr=[[100 * v for v in lo], [100 * v for v in hi]], marker="o",
                      capsize=3, label=label)
    xs_text = order
    runs = sorted(all_runs)
    axis.set_ylim(-3, 103)
    axis.set_ylabel("success rate, % (95 % Wilson interval)")
    axis.set_xlabel(a.x + (" (stride lengths L)" if numeric and any(str(x).endswith("L") for x in xs_text) else ""))
    if not numeric:
        axis.set_xticks(range(len(xs_text)))
        axis.set_xticklabels(xs_text)
    axis.grid(alpha=0.3)
    n_text = f"{runs[0]}" if len(runs) == 1 else f"{runs[0]}-{runs[-1]}"
    axis.set_title(a.title or f"{scenario}: success rate vs {a.x} ({n_text} runs per point)")
    paper.legend_outside(axis)
    fig.tight_layout()
    out = a.out or os.path.join(a.dirs[0], f"success_vs_{a.x}")
    paper.save(fig, out + ".png")


if __name__ == "__main__":
    main()
