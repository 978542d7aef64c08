#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Outcome of the step-over reflex against its lift-off distance, pooled over campaigns.

    /usr/bin/python3 examples/ode_quadruped/plot/clean_window.py DIR [DIR...] [--bin 0.1] [--stride-length M] [--png FILE]

Reads every trial of every run in each DIR/runs.jsonl (hurdle_quadruped
sweep): the fore-right paw's distance to the obstacle at the reflex's
lift-off (reflex_start_distance, in stride lengths L: each run's own, or
--stride-length, e.g. the unmodulated stride of a sweep run with a changed
hip amplitude) and which touch
followed (sensor: fore, base, back, or none = clean). Prints, per bin of
lift-off distance, the trials and the share of each outcome; --png also
draws it (200 dpi, and a PDF beside it). Only the standard library is
needed for the table; the figure needs Debian's python3-matplotlib and
python3-numpy (run with /usr/bin/python3).
"""
import argparse
import collections
import json
import os
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dirs", nargs="+", help="campaign directories")
    ap.add_argument("--bin", type=float, default=0.1, help="bin width, stride lengths (default 0.1)")
    ap.add_argument("--stride-length", type=float, help="L in metres for every run (default: each run's stride_length)")
    ap.add_argument("--png", help="also draw the shares to this PNG (and a PDF beside it)")
    a = ap.parse_args()
    if not a.bin > 0:
        sys.exit("clean_window.py: --bin must be > 0")
    if a.stride_length is not None and not a.stride_length > 0:
        sys.exit("clean_window.py: --stride-length must be > 0 (metres)")
    bins = collections.defaultdict(collections.Counter)
    for d in a.dirs:
        path = os.path.join(d, "runs.jsonl")
        if not os.path.exists(path):
            sys.exit(f"clean_window.py: {path} not found (not a campaign directory)")
        with open(path) as f:
            for n, line in enumerate(f, 1):
                try:
                    run = json.loads(line)
                except ValueError:
                    sys.exit(f"clean_window.py: {path}:{n} is not JSON")
                res = run.get("result") or {}
                L = a.stride_length or res.get("stride_length")
                for t in res.get("trials", []):
                    dist = t.get("reflex_start_distance")
                    if dist is None or not L:
                        continue
                    b = int(dist / L / a.bin)
                    bins[b][t.get("sensor") or "clean"] += 1
    if not bins:
        sys.exit("clean_window.py: no trial with a reflex in these campaigns")
    outcomes = ["clean", "fore", "base", "back"]
    print("lift-off / L   trials  " + "  ".join(f"{o:>5}" for o in outcomes))
    rows = []
    for b in sorted(bins):
        c = bins[b]
        n = sum(c.values())
        rows.append((b * a.bin, n, [c[o] / n for o in outcomes]))
        print(f"{b * a.bin:4.2f}-{(b + 1) * a.bin:4.2f}   {n:6d}  " + "  ".join(f"{100 * c[o] / n:4.0f}%" for o in outcomes))
    if a.png:
        import paper

        plt, _ = paper.need()
        fig, ax = plt.subplots(figsize=(7, 3.8))
        x = [r[0] + a.bin / 2 for r in rows]
        bottom = [0.0] * len(rows)
        for k, o in enumerate(outcomes):
            share = [100 * r[2][k] for r in rows]
            ax.bar(x, share, width=a.bin * 0.9, bottom=bottom, label=o)
            bottom = [b + s for b, s in zip(bottom, share)]
        ax.set_xlabel("reflex lift-off distance to the obstacle, stride lengths L")
        ax.set_ylabel("share of trials, %")
        ax.set_ylim(0, 100)
        paper.legend_outside(ax)
        fig.tight_layout()
        paper.save(fig, a.png)


if __name__ == "__main__":
    main()
