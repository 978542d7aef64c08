#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""ROC curves of hurdle_detection_quality's output: one panel per range-noise
level, one curve per predictor x rate x gain (obstacles of normalised depth
>= 0.4 found against clean cells flagged, over the threshold sweep), the
area under each in the legend; the library's default threshold marked.

  plot_roc.py ROC_CSV --out FIGURE.png
"""
import argparse
import csv
import sys
from collections import defaultdict


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("roc_csv", help="the --roc file of hurdle_detection_quality")
    ap.add_argument("--out", required=True, help="PNG to write")
    ap.add_argument("--threshold", type=float, default=0.15, help="threshold to mark (the library's default 0.15)")
    a = ap.parse_args()
    curves = defaultdict(list)
    try:
        with open(a.roc_csv) as f:
            for r in csv.DictReader(f):
                curves[(float(r["noise"]), r["combination"])].append(
                    (float(r["threshold"]), float(r["fpr"]), float(r["tpr"]), float(r["auc"])))
    except (OSError, KeyError, ValueError) as e:
        sys.exit(f"plot_roc.py: {a.roc_csv}: {e}")
    if not curves:
        sys.exit(f"plot_roc.py: {a.roc_csv}: no ROC points")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    noises = sorted({n for n, _ in curves})
    fig, axes = plt.subplots(1, len(noises), figsize=(4.2 * len(noises), 4.4), squeeze=False)
    for ax, noise in zip(axes[0], noises):
        for (n, name), pts in sorted(curves.items()):
            if n != noise:
                continue
            pts.sort(key=lambda p: p[1])
            auc = pts[0][3]
            style = "-" if "ConfidenceRate" in name else "--"
            line, = ax.plot([p[1] for p in pts], [p[2] for p in pts], style, lw=1, label=f"{name} {auc:.3f}")
            at = min(pts, key=lambda p: abs(p[0] - a.threshold))
            ax.plot([at[1]], [at[2]], "o", ms=3, color=line.get_color())
        ax.set_xscale("symlog", linthresh=1e-3)
        ax.set_xlim(0, 1)
        ax.set_ylim(0.6, 1.01)  # the ConstantRate + ConfidenceGain diagonals (AUC 0.5) lie below
        ax.set_xlabel("false detections per clean cell-update")
        ax.set_title(f"range noise {100 * noise:.0f} %", fontsize=9)
        ax.legend(fontsize=5, frameon=False, loc="lower right")
    axes[0][0].set_ylabel("obstacle cells (depth >= 0.4) detected")
    fig.tight_layout()
    fig.savefig(a.out, dpi=130)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
