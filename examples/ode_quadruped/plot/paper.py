# SPDX-License-Identifier: MIT
"""What every plot script shares: its imports with a clear message when one
is missing, paper-ready output (PNG at 200 dpi and PDF), axis limits that an
early spike cannot squash, and legends beside the data, not on it."""
import os
import sys

DPI = 200


def need():
    """numpy and matplotlib (Agg), or exit naming the Debian packages to install."""
    script = os.path.basename(sys.argv[0])
    missing = []
    try:
        import numpy  # noqa: F401
    except ImportError:
        missing.append("python3-numpy")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot  # noqa: F401
    except ImportError:
        missing.append("python3-matplotlib")
    if missing:
        other = "" if sys.executable == "/usr/bin/python3" else (
            ", and run the script with Debian's /usr/bin/python3 (a pyenv or virtualenv python does not see "
            "Debian's packages)")
        sys.exit(f"{script}: {' and '.join(missing)} missing for {sys.executable}. On Debian: "
                 f"apt-get install {' '.join(missing)}{other}")
    import matplotlib.pyplot as plt
    import numpy as np

    plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "legend.fontsize": 8, "pdf.fonttype": 42,
                         "savefig.bbox": "tight", "savefig.pad_inches": 0.03})
    return plt, np


def save(fig, path):
    """Writes path (a .png) at DPI and the same figure as a PDF beside it; prints both."""
    import matplotlib.pyplot as plt

    stem = os.path.splitext(path)[0]
    fig.savefig(stem + ".png", dpi=DPI)
    fig.savefig(stem + ".pdf")
    plt.close(fig)
    print(stem + ".png")
    print(stem + ".pdf")


def robust_ylim(ax, *series, lo=0.1, hi=99.9, pad=0.12, include=()):
    """Limits from the lo-hi percentiles of the data (and the values in
    include, e.g. 0 or a threshold), so one early spike does not flatten the
    rest; says on the axes how many points lie beyond them."""
    import numpy as np

    vals = np.concatenate([np.asarray(s, float).ravel() for s in series if s is not None and len(s)] or [np.zeros(0)])
    vals = vals[np.isfinite(vals)]
    if vals.size == 0:
        return
    a, b = np.percentile(vals, [lo, hi])
    for v in include:
        a, b = min(a, v), max(b, v)
    span = b - a if b > a else max(abs(a), 1e-9)
    a, b = a - pad * span, b + pad * span
    ax.set_ylim(a, b)
    off = int(np.sum((vals < a) | (vals > b)))
    if off:
        ax.text(0.995, 0.02, f"{off} points beyond the axis", transform=ax.transAxes, ha="right", va="bottom",
                fontsize=7, color="0.4")


def legend_outside(ax, **kw):
    """The legend to the right of the axes, where it covers nothing."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False, borderaxespad=0.0, **kw)


def shade(ax, mask_x, x, color="0.88", label=None):
    """Shades the runs of x where mask_x is true (obstacle strides, trials)."""
    import numpy as np

    m = np.asarray(mask_x, bool)
    x = np.asarray(x, float)
    if not m.any():
        return
    step = np.median(np.diff(x)) if len(x) > 1 else 1.0
    edges = np.flatnonzero(np.diff(np.concatenate(([0], m.astype(int), [0]))))
    for k, (s, e) in enumerate(zip(edges[::2], edges[1::2])):
        ax.axvspan(x[s] - step / 2, x[e - 1] + step / 2, color=color, lw=0, zorder=0,
                   label=label if k == 0 else None)
