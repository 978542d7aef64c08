#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Renders the figures of a hurdle_quadruped scenario's --out directory (PNG at 200 dpi and PDF).

    /usr/bin/python3 examples/ode_quadruped/plot/plot_scenario.py out/learn-fixed [--cell SENSOR,PHASE]

Learning runs (learn-fixed, learn-two, learn-shift, learn-many, reflex-sweep;
detections.csv, map.csv, weights.csv, bl.csv, strides.csv, trials.csv):
  cell_prediction.png  raw y, expectation h, error d of one cell; confidence beta; rate mu   (Figs. 5.11-5.14)
  cell_gain.png        error d and filtered output o of the cell; its gain g                 (Figs. 5.15-5.16)
  stm_weights.png      activation and STM of the cell with the learning signals; weight; synapse (Figs. 5.20-5.22)
  bl_stride.png        the map's output bl over time; measured stride lengths                (Fig. 5.23)
  signals.png          learning signals per trial; start distance; bl range per trial        (Figs. 5.24-5.29)
Detection runs (detect, gait-switch, noise; cells_<stage>.csv, strides.csv):
  prediction_<stage>.png  raw, expectation, error of one cell; confidence; rate, per stage  (Figs. 5.5-5.14)
  stride_error.png        mean |d| per stride of every stage, gait changes and approaches marked
  gain_<stage>.png        error and filtered output of the cell; its gain; detections per stride (Figs. 5.15-5.16,
                          5.19; for the noise scenario's stages and every --gain-stage)
  stride_division.png     raw readings of the farthest ray and their phase averages, strides 30-33 (Figs. 5.1-5.2)
  range_hip.png           the farthest ray's reading and the fore-right hip swing, strides 30-33 (Figs. 5.3-5.4)

Dashed lines at +-th mark the detection threshold; grey bands the strides
or times with the obstacle ahead. Needs Debian's python3-matplotlib and
python3-numpy (run with /usr/bin/python3).
"""
import argparse
import csv
import glob
import os
import sys

import paper

plt, np = paper.need()


def read_csv(path):
    """Columns of a CSV as numpy arrays (float where possible, else str)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    head, body = rows[0], rows[1:]
    cols = {}
    for k, name in enumerate(head):
        vals = [r[k] if k < len(r) else "" for r in body]
        try:
            cols[name] = np.array([float(v) for v in vals])
        except ValueError:
            cols[name] = np.array(vals)
    return cols


def meta(d):
    path = os.path.join(d, "world.csv")
    out = {"sensors": 10, "phases": 16, "threshold": float("nan")}
    if os.path.exists(path):
        with open(path) as f:
            for row in csv.reader(f):
                if len(row) == 2 and row[0] != "key":
                    out[row[0]] = float(row[1])
    out["sensors"], out["phases"] = int(out["sensors"]), int(out["phases"])
    return out


def save(fig, d, name):
    fig.tight_layout()
    paper.save(fig, os.path.join(d, name))


def threshold_lines(ax, th, both=True):
    """The detection threshold (Eq. 3.21) as dashed lines at -th (and +th)."""
    if th is None or not np.isfinite(th):
        return
    ax.axhline(-th, color="tab:red", ls="--", lw=0.8, label=f"threshold ±{th:g}")
    if both:
        ax.axhline(th, color="tab:red", ls="--", lw=0.8)


def cell_series(det, i, j, prefix_map):
    """Rows of phase j: iteration index and the named per-sensor columns of sensor i."""
    sel = det["phase"] == j
    out = {"n": np.arange(int(sel.sum())), "time": det["time"][sel]}
    for key, col in prefix_map.items():
        name = f"{col}{i}"
        if name in det:
            out[key] = det[name][sel]
    return out


def pick_cell(det, ns, np_, column="o"):
    """The cell with the most nonzero entries of `column` (detections or obstacle hits)."""
    best, best_n = (ns - 1, np_ // 2), -1
    for i in range(ns):
        name = f"{column}{i}"
        if name not in det:
            continue
        nz = det[name] != 0
        for j in range(np_):
            n = int(np.sum(nz & (det["phase"] == j)))
            if n > best_n:
                best, best_n = (i, j), n
    if best_n <= 0:  # nothing fired: the cell whose range varies most
        var = -1
        for i in range(ns):
            for j in range(np_):
                y = det[f"y{i}"][det["phase"] == j]
                if len(y) > 3 and np.var(y) > var:
                    best, var = (i, j), np.var(y)
    return best


def strongest_obstacle_cell(c, ns, np_):
    """The cell whose obstacle sightings gave the largest summed nearer-than-expected error."""
    best, score = None, 0.0
    for i in range(ns):
        if f"hit{i}" not in c:
            break
        hit = c[f"hit{i}"] > 0
        for j in range(np_):
            sel = hit & (c["phase"] == j)
            sc = float(np.sum(-c[f"d{i}"][sel]))
            if sc > score:
                best, score = (i, j), sc
    return best if best is not None else pick_cell(c, ns, np_, column="hit")


def prediction_figure(s, title, d, name, obstacle=None, threshold=None):
    fig, ax = plt.subplots(3, 1, figsize=(8, 7), sharex=True, gridspec_kw={"height_ratios": [2, 1, 1]})
    x = s["n"]
    if obstacle is not None:
        paper.shade(ax[0], obstacle > 0, x, label="obstacle in the ray")
    ax[0].plot(x, s["y"], ".-", lw=0.8, ms=3, label="raw y")
    ax[0].plot(x, s["h"], "-", lw=1.2, label="expectation h")
    ax[0].plot(x, s["d"], "-", lw=1.0, label="error d = y - h")
    threshold_lines(ax[0], threshold, both=False)
    ax[0].axhline(0, color="k", lw=0.5)
    paper.robust_ylim(ax[0], s["y"], s["h"], s["d"], include=(0,))
    ax[0].set_ylabel("normalised range")
    paper.legend_outside(ax[0])
    ax[0].set_title(title)
    if "b" in s:
        ax[1].plot(x, s["b"], color="tab:green")
    ax[1].set_ylabel("confidence β")
    ax[1].set_ylim(-0.05, 1.05)
    if "mu" in s:
        ax[2].plot(x, s["mu"], color="tab:red")
        paper.robust_ylim(ax[2], s["mu"], include=(0,))
    ax[2].set_ylabel("learning rate μ")
    ax[2].set_xlabel("iteration of the cell (stride)")
    save(fig, d, name)


def gain_figure(s, title, d, name, obstacle=None, per_stride=None, threshold=None):
    rows = 3 if per_stride is not None else 2
    fig, ax = plt.subplots(rows, 1, figsize=(8, 2.6 * rows), squeeze=False)
    ax = ax[:, 0]
    x = s["n"]
    if obstacle is not None:
        paper.shade(ax[0], obstacle > 0, x, label="obstacle in the ray")
    ax[0].plot(x, s["d"], "-", lw=0.9, color="tab:orange", label="error d")
    fired = s["o"] != 0
    if np.any(fired):
        ax[0].stem(x[fired], s["o"][fired], linefmt="C3-", markerfmt="C3o", basefmt=" ", label="filtered output o")
    threshold_lines(ax[0], threshold)
    paper.robust_ylim(ax[0], s["d"], s["o"][fired], include=(0,))
    ax[0].set_ylabel("normalised range")
    paper.legend_outside(ax[0])
    ax[0].set_title(title)
    ax[1].plot(x, s["g"], color="tab:purple")
    ax[1].set_ylabel("gain factor g")
    ax[1].set_xlabel("iteration of the cell (stride)")
    ax[1].set_ylim(bottom=0)
    if per_stride is not None:
        k, true_det, false_det, changes = per_stride
        ax[2].bar(k, true_det, color="tab:green", label="detections at obstacle cells")
        ax[2].bar(k, false_det, bottom=true_det, color="tab:red", label="false detections")
        for c in changes:
            ax[2].axvline(c, color="k", ls="--", lw=0.8)
        ax[2].set_ylabel("cells detected")
        ax[2].set_xlabel("stride (all cells)")
        paper.legend_outside(ax[2])
    save(fig, d, name)


def learning_figures(d, cell):
    m = meta(d)
    ns, np_ = m["sensors"], m["phases"]
    det = read_csv(os.path.join(d, "detections.csv"))
    trials = read_csv(os.path.join(d, "trials.csv")) if os.path.exists(os.path.join(d, "trials.csv")) else {}
    th = m["threshold"]
    i, j = cell if cell else pick_cell(det, ns, np_)
    s = cell_series(det, i, j, {"y": "y", "d": "d", "o": "o", "b": "b", "mu": "mu", "g": "g"})
    s["h"] = s["y"] - s["d"]
    bl = read_csv(os.path.join(d, "bl.csv"))
    # The obstacle was ahead (placed, not yet passed) at those times.
    ahead = bl["obstacle_distance"] >= 0
    k_near = np.clip(np.searchsorted(bl["time"], s["time"]), 0, len(bl["time"]) - 1)
    obstacle = ahead[k_near].astype(float)
    tag = f"cell (sensor {i}, phase {j})"
    prediction_figure(s, f"Prediction of {tag}: raw, expectation, error", d, "cell_prediction.png",
                      obstacle=obstacle, threshold=th)
    if "g" in s:
        gain_figure(s, f"Novelty of {tag}: error, filtered output, gain", d, "cell_gain.png", obstacle=obstacle,
                    threshold=th)

    # STM cells and weights of the cell, with the learning signals.
    mp_path = os.path.join(d, "map.csv")
    if os.path.exists(mp_path):
        mp = read_csv(mp_path)
        c = j * ns + i
        fig, ax = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
        for a in ax:
            paper.shade(a, ahead, bl["time"], label="obstacle ahead" if a is ax[0] else None)
        ax[0].plot(mp["time"], mp[f"a{c}"], lw=0.8, label="activation x_act")
        ax[0].plot(mp["time"], mp[f"s{c}"], lw=1.2, label="STM x_stm")
        wt = read_csv(os.path.join(d, "weights.csv")) if os.path.exists(os.path.join(d, "weights.csv")) else None
        # A signal's time: the trial's end (weights.csv is written then).
        if wt is not None and len(wt.get("time", [])):
            for t, sig in zip(wt["time"], wt["signal"]):
                if sig != 0:
                    ax[0].axvline(t, color="tab:green" if sig > 0 else "tab:red", lw=1, ls="--")
            w = np.interp(mp["time"], wt["time"], wt[f"w{c}"], left=0.0)
            # weights.csv holds the weights at each trial's end: a step function.
            idx = np.searchsorted(wt["time"], mp["time"], side="right") - 1
            w = np.where(idx >= 0, wt[f"w{c}"][np.clip(idx, 0, None)], 0.0)
            ax[1].step(mp["time"], w, where="post", color="tab:brown")
            ax[2].plot(mp["time"], w * np.abs(mp[f"s{c}"]), color="tab:olive", label="w |x_stm| of the cell")
        ax[2].plot(mp["time"], mp["bl"], color="tab:blue", lw=0.8, alpha=0.7, label="bl (all cells of the phase)")
        ax[0].set_ylabel("cell value")
        paper.robust_ylim(ax[0], mp[f"a{c}"], mp[f"s{c}"], include=(0,))
        paper.legend_outside(ax[0])
        ax[0].set_title(f"Short-term memory of {tag}; dashed: learning signals (green +1, red -1)")
        ax[1].set_ylabel("weight w")
        ax[2].set_ylabel("synapse")
        ax[2].set_xlabel("time (s)")
        paper.legend_outside(ax[2])
        save(fig, d, "stm_weights.png")

    # bl and stride length.
    st = read_csv(os.path.join(d, "strides.csv"))
    fig, ax = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True)
    for a in ax:
        paper.shade(a, ahead, bl["time"], label="obstacle ahead" if a is ax[1] else None)
    ax[0].plot(bl["time"], bl["bl"], lw=0.8)
    paper.robust_ylim(ax[0], bl["bl"], include=(0,))
    ax[0].set_ylabel("map output bl")
    ax[0].set_title("Stride length change: the map's output (upper) and measured strides (lower)")
    normal = st["reflex"] == 0
    ax[1].plot(st["time"][normal], st["length"][normal], ".", ms=4, label="stride")
    ax[1].plot(st["time"][~normal], st["length"][~normal], "x", color="tab:red", ms=5, label="stride with a reflex")
    ax[1].set_ylabel("stride length (m)")
    ax[1].set_xlabel("time (s)")
    paper.robust_ylim(ax[1], st["length"])
    paper.legend_outside(ax[1])
    save(fig, d, "bl_stride.png")

    # Learning signals per trial.
    if trials:
        k = trials["trial"] + 1
        fig, ax = plt.subplots(3, 1, figsize=(9, 6.5), sharex=True, gridspec_kw={"height_ratios": [2, 1, 1]})
        colors = {"back": "tab:green", "fore": "tab:red", "base": "tab:orange"}
        sensors = trials["sensor"] if trials["sensor"].dtype.kind in "US" else np.array([""] * len(k))
        for name, col in colors.items():
            sel = sensors == name
            if np.any(sel):
                ax[0].stem(k[sel], trials["signal"][sel], linefmt=col, markerfmt="o", basefmt=" ",
                           label=f"{name} touch")
        ax[0].axhline(0, color="k", lw=0.5)
        ax[0].set_ylim(-1.4, 1.4)
        ax[0].set_ylabel("learning signal δ")
        total = int(np.sum(trials["learning_signals"]))
        ax[0].set_title(f"Learning signals per trial ({total} in {len(k)} trials)")
        paper.legend_outside(ax[0])
        ax[1].plot(k, trials["distance"], "s", ms=4, color="tab:gray")
        ax[1].set_ylabel("start distance (m)")
        ax[2].fill_between(k, trials["bl_min"], trials["bl_max"], step="mid", alpha=0.5)
        ax[2].set_ylabel("bl range")
        ax[2].set_xlabel("trial")
        save(fig, d, "signals.png")


def tick_figures(d):
    """Figs. 5.1-5.4 from ticks.csv: what the stride division averages."""
    path = os.path.join(d, "ticks.csv")
    if not os.path.exists(path):
        return
    t = read_csv(path)
    ns, np_ = meta(d)["sensors"], meta(d)["phases"]
    far = f"r{ns - 1}"
    x = t["stride"] + t["stride_phase"]
    # Phase averages: the mean of each (stride, phase) run of ticks.
    key = t["stride"] * 1000 + t["phase"]
    edges = np.flatnonzero(np.diff(key)) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges, [len(key)]))
    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(x, t[far], lw=0.5, color="0.6", label=f"raw reading, ray {ns}")
    for a, b in zip(starts, ends):
        ax.plot([x[a], x[b - 1]], [t[far][a:b].mean()] * 2, color="tab:blue", lw=1.6)
    ax.plot([], [], color="tab:blue", lw=1.6, label=f"phase average ({np_} phases)")
    ax.set_xlabel("stride (fore-right leg's stride phase)")
    ax.set_ylabel("sensor value")
    ax.set_title(f"Stride division: ray {ns}, {np_} phases per stride")
    paper.legend_outside(ax)
    save(fig, d, "stride_division.png")

    fig, ax = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    ax[0].plot(x, t[far], lw=0.7, color="tab:blue")
    ax[0].set_ylabel(f"ray {ns} value")
    ax[0].set_title(f"Range sensor {ns} and the fore-right hip swing")
    ax[1].plot(x, np.degrees(t["hip_rf"]), lw=0.9, color="tab:red")
    ax[1].set_ylabel("fore-right hip swing (deg)")
    ax[1].set_xlabel("stride")
    save(fig, d, "range_hip.png")


def stream_figures(d, cell, gain_stages=()):
    m = meta(d)
    ns, np_ = m["sensors"], m["phases"]
    files = sorted(glob.glob(os.path.join(d, "cells_*.csv")))
    st = read_csv(os.path.join(d, "strides.csv")) if os.path.exists(os.path.join(d, "strides.csv")) else None
    stages = {os.path.basename(f)[6:-4]: read_csv(f) for f in files}
    first = next(iter(stages.values()))
    if cell is None:
        i, j = strongest_obstacle_cell(first, ns, np_)
    else:
        i, j = cell
    changes = []
    gaits = first["gait"]
    strides = first["stride"]
    for k in range(1, len(gaits)):
        if gaits[k] != gaits[k - 1]:
            changes.append((strides[k], gaits[k]))
    tag = f"cell (sensor {i}, phase {j})"
    th = m["threshold"]
    # Mean |d| per stride (cells without the obstacle) of every stage.
    fig, ax = plt.subplots(figsize=(9, 4.5))
    if "obstacle" in first:
        obs_k = np.unique(first["stride"][first["obstacle"] > 0]).astype(int)
        n_all = int(first["stride"].max()) + 1
        paper.shade(ax, np.isin(np.arange(n_all), obs_k), np.arange(n_all), label="obstacle ahead")
    for name, c in stages.items():
        k = c["stride"].astype(int)
        n = int(k.max()) + 1
        err = np.zeros(n)
        cnt = np.zeros(n)
        for ii in range(ns):
            ok = c[f"hit{ii}"] == 0
            np.add.at(err, k[ok], np.abs(c[f"d{ii}"][ok]))
            np.add.at(cnt, k[ok], 1)
        with np.errstate(invalid="ignore"):
            ax.plot(np.arange(n), err / cnt, lw=1, label=name)
    ax.set_yscale("symlog", linthresh=0.01)
    for s, g in changes:
        ax.axvline(s, color="k", ls="--", lw=0.8)
        ax.text(s + 0.5, 0.98, g, fontsize=8, transform=ax.get_xaxis_transform(), va="top")
    ax.set_xlabel("stride")
    ax.set_ylabel("mean |d| over the stride's cells")
    ax.set_title("Error of each detection stage per stride (dashed: gait changes)")
    paper.legend_outside(ax, fontsize=7)
    save(fig, d, "stride_error.png")

    # The error of the cell under every stage, one row each (static vs adaptive at a glance).
    fig, ax = plt.subplots(len(stages), 1, figsize=(8, 1.25 * len(stages) + 0.8), sharex=True, squeeze=False)
    for row, (name, c) in enumerate(stages.items()):
        sel = c["phase"] == j
        x, dd, hit = c["stride"][sel], c[f"d{i}"][sel], c[f"hit{i}"][sel]
        paper.shade(ax[row, 0], hit > 0, x)
        ax[row, 0].plot(x, dd, lw=0.9, color="tab:green")
        ax[row, 0].axhline(0, color="k", lw=0.4)
        if np.isfinite(th):
            ax[row, 0].axhline(-th, color="tab:red", ls="--", lw=0.7)
        ax[row, 0].set_ylim(-0.25, 0.25)
        ax[row, 0].text(0.01, 0.92, name, transform=ax[row, 0].transAxes, va="top", fontsize=8)
        ax[row, 0].tick_params(labelsize=7)
    ax[0, 0].set_title(f"Error d of {tag} per stage (grey: the obstacle in the ray; dashed: -threshold)", fontsize=9)
    ax[-1, 0].set_xlabel("stride")
    save(fig, d, "error_by_stage.png")

    for name, c in stages.items():
        s = cell_series(c, i, j, {"y": "y", "h": "h", "d": "d", "o": "o", "b": "b", "mu": "mu", "g": "g", "hit": "hit"})
        s["n"] = c["stride"][c["phase"] == j]
        prediction_figure(s, f"{name}: {tag}", d, f"prediction_{name}.png", obstacle=s.get("hit"), threshold=th)
        if len(stages) <= 3 or name in gain_stages:  # the gain comparison (noise), or asked for
            k = c["stride"].astype(int)
            n = int(k.max()) + 1
            true_det = np.zeros(n)
            false_det = np.zeros(n)
            for ii in range(ns):
                fired = c[f"o{ii}"] != 0
                hit = c[f"hit{ii}"] != 0
                np.add.at(true_det, k[fired & hit], 1)
                np.add.at(false_det, k[fired & ~hit], 1)
            gain_figure(s, f"{name}: {tag}", d, f"gain_{name}.png", obstacle=s.get("hit"),
                        per_stride=(np.arange(n), true_det, false_det, [c0 for c0, _ in changes]), threshold=th)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="a scenario's --out directory")
    ap.add_argument("--cell", help="SENSOR,PHASE of the cell to plot (default: the most active one)")
    ap.add_argument("--gain-stage", action="append", default=[],
                    help="detection runs: also draw gain_<stage>.png for this stage (repeatable)")
    a = ap.parse_args()
    cell = tuple(int(v) for v in a.cell.split(",")) if a.cell else None
    if os.path.exists(os.path.join(a.dir, "detections.csv")):
        learning_figures(a.dir, cell)
    elif glob.glob(os.path.join(a.dir, "cells_*.csv")):
        stream_figures(a.dir, cell, a.gain_stage)
        tick_figures(a.dir)
    else:
        sys.exit(f"{a.dir}: neither detections.csv nor cells_*.csv (run a scenario with --out {a.dir})")


if __name__ == "__main__":
    main()
