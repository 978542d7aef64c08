#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""When the learned stride change acts, against when it could help.

Each RUN is a directory written by `hurdle_quadruped learn-fixed --out RUN
--json RUN/summary.json`. Every trial's record (bl.csv) has three parts: the
obstacle-free gap strides that start it, the approach (the obstacle ahead of
the fore paw, up to the reflex's lift-off) and the rest (over and past the
obstacle). The script integrates |k_bl bl| (the stride modulation, rad s)
over each part and over the last second before the lift-off, the stride that
sets where the paw lifts off, and prints each run's shares and their medians
for learned and not-learned runs (runs with at least one learning signal).
With --out it draws the shares and one run's modulation over three trials.

  modulation_timing.py RUN... [--example RUN --trials 2,3,4] [--out FIGURE]
"""
import argparse
import csv
import json
import os
import statistics
import sys

PARTS = ("gap", "approach", "last_second", "after")


def shares(run):
    with open(os.path.join(run, "bl.csv")) as f:
        rows = list(csv.DictReader(f))
    by_trial = {}
    for r in rows:
        by_trial.setdefault(int(r["trial"]), []).append(r)
    acc = dict.fromkeys(PARTS, 0.0)
    for trial, rs in by_trial.items():
        if trial < 0:  # the warm-up
            continue
        lift_off = next((float(r["time"]) for r in rs if r["reflex"] == "1"), None)
        seen = False
        for k, r in enumerate(rs):
            t = float(r["time"])
            dt = float(rs[k + 1]["time"]) - t if k + 1 < len(rs) else 0.0
            m = abs(float(r["stride_modulation"])) * dt
            ahead = float(r["obstacle_distance"]) > 0
            seen = seen or ahead
            if not seen:
                acc["gap"] += m
            elif ahead and (lift_off is None or t < lift_off):
                acc["approach"] += m
                if lift_off is not None and t >= lift_off - 1.0:
                    acc["last_second"] += m
            else:
                acc["after"] += m
    total = acc["gap"] + acc["approach"] + acc["after"]
    return {k: (v / total if total > 0 else float("nan")) for k, v in acc.items()}, total


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="run directories (--out) with summary.json (--json)")
    ap.add_argument("--example", help="run whose modulation over time is drawn")
    ap.add_argument("--trials", default="2,3,4", help="trials of --example to draw (default 2,3,4)")
    ap.add_argument("--out", help="figure file stem (writes .png)")
    a = ap.parse_args()

    table = []
    for run in a.runs:
        try:
            with open(os.path.join(run, "summary.json")) as f:
                summary = json.load(f)
            s, total = shares(run)
        except (OSError, KeyError, ValueError) as e:
            sys.exit(f"modulation_timing.py: {run}: {e}")
        table.append((run, summary["learned"], summary["learning_signals_total"], s, total))
    print("run  learned  signals  gap  approach  last-second  after  integral (rad s)")
    for run, learned, signals, s, total in table:
        print(f"{os.path.basename(run.rstrip('/'))}  {learned}  {signals}  " +
              "  ".join(f"{s[k]:.2f}" for k in PARTS) + f"  {total:.3f}")
    groups = {}
    for label, want in (("learned", True), ("not learned", False)):
        rows = [s for _, learned, signals, s, _ in table if learned == want and signals > 0]
        if rows:
            groups[label] = {k: statistics.median(r[k] for r in rows) for k in PARTS}
            print(f"{label}: {len(rows)} runs, median shares " +
                  ", ".join(f"{k} {groups[label][k]:.2f}" for k in PARTS))
    if not a.out:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2 if a.example else 1, figsize=(11 if a.example else 5, 3.6), squeeze=False)
    ax = axes[0][0]
    width = 0.38
    for n, (label, g) in enumerate(groups.items()):
        ax.bar([x + (n - 0.5) * width for x in range(len(PARTS))], [g[k] for k in PARTS], width, label=label)
    ax.set_xticks(range(len(PARTS)))
    ax.set_xticklabels(["gap strides", "approach", "last s before\nlift-off", "over and after"])
    ax.set_ylabel("share of |k_bl bl| dt (median)")
    ax.legend(frameon=False)
    if a.example:
        ax = axes[0][1]
        wanted = {int(t) for t in a.trials.split(",")}
        with open(os.path.join(a.example, "bl.csv")) as f:
            rows = [r for r in csv.DictReader(f) if int(r["trial"]) in wanted]
        t = [float(r["time"]) for r in rows]
        modulation = [float(r["stride_modulation"]) for r in rows]
        ax.plot(t, modulation, lw=1, label="k_bl bl (rad)")
        ahead = [float(r["obstacle_distance"]) > 0 for r in rows]
        ax.fill_between(t, 0, 1, where=ahead, transform=ax.get_xaxis_transform(), alpha=0.15, color="tab:green",
                        label="obstacle ahead")
        lifts = [t[k] for k in range(1, len(rows)) if rows[k]["reflex"] == "1" and rows[k - 1]["reflex"] == "0"]
        for n, x in enumerate(lifts):
            ax.axvline(x, color="tab:red", lw=0.8, label="reflex lift-off" if n == 0 else None)
        ax.set_ylim(min(0.0, min(modulation)) * 1.2, max(modulation) * 1.3)
        ax.set_xlabel("time (s)")
        ax.set_title(f"{os.path.basename(a.example.rstrip('/'))}, trials {a.trials}", fontsize=9)
        ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    fig.savefig(a.out + ".png", dpi=130)
    print(f"wrote {a.out}.png")


if __name__ == "__main__":
    main()
