#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""Side-view replay of one trial from a learning scenario's poses.csv.

    /usr/bin/python3 examples/ode_quadruped/plot/replay.py out/learn-fixed --trial 1
        -> out/learn-fixed/replay_trial1.gif (animation), replay_trial1.png (a strip of frames, 200 dpi) and .pdf

Draws the torso, the four legs (right legs dark, left legs light), the paws
coloured by their touch sensors, the obstacle, and the ten range rays (red
where a ray meets the obstacle). The camera follows the torso. --trial is
1-based like the per-trial table; by default the first trial with a learning
signal, else trial 1. The 3D replay of any run is the replay page
(hurdle_quadruped --poses FILE; examples/ode_quadruped/replay). Needs
Debian's python3-matplotlib, python3-numpy and python3-pil (run with
/usr/bin/python3).
"""
import argparse
import csv
import os
import sys

import paper

plt, np = paper.need()
try:
    import PIL  # noqa: F401  (the GIF writer)
except ImportError:
    PIL = None
from matplotlib.animation import FuncAnimation, PillowWriter  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402


def read_csv(path, trials=None):
    """Columns of poses.csv; only the rows of the given 0-based trials if set."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        head = next(reader)
        col = head.index("trial")
        keep = None if trials is None else {str(t) for t in trials}
        body = [r for r in reader if len(r) == len(head) and (keep is None or r[col] in keep)]
    data = np.array([[float(v) for v in r] for r in body]).reshape(-1, len(head))
    return {name: data[:, k] for k, name in enumerate(head)}


def read_meta(d):
    out = {"obstacle_height": 0.025, "obstacle_depth": 0.01, "torso_height": 0.05, "paw_radius": 0.01, "sensors": 10}
    path = os.path.join(d, "world.csv")
    if os.path.exists(path):
        with open(path) as f:
            for row in csv.reader(f):
                if len(row) == 2 and row[0] != "key":
                    out[row[0]] = float(row[1])
    return out


def touch_colour(code):
    code = int(code)
    if code & 4:
        return "tab:red"  # fore sensor on the obstacle
    if code & 8:
        return "tab:green"  # back sensor on the obstacle
    if code & 2:
        return "tab:orange"  # base on the obstacle
    if code & 1:
        return "0.35"  # base on the ground
    return "white"


class Scene:
    def __init__(self, ax, meta, ns):
        self.ax, self.meta, self.ns = ax, meta, ns
        ax.set_aspect("equal")
        ax.axhline(0, color="0.3", lw=1.5)
        self.torso = Polygon(np.zeros((4, 2)), closed=True, fc="tab:blue", ec="k", alpha=0.8)
        ax.add_patch(self.torso)
        self.obstacle = Rectangle((0, 0), meta["obstacle_depth"], meta["obstacle_height"], fc="saddlebrown", ec="k")
        ax.add_patch(self.obstacle)
        self.rays = [ax.plot([], [], lw=0.7, color="gold", alpha=0.9)[0] for _ in range(ns)]
        self.hits = ax.plot([], [], "o", ms=2.5, color="goldenrod")[0]
        self.obst_hits = ax.plot([], [], "o", ms=3.5, color="red")[0]
        self.legs, self.paws = [], []
        for leg in range(4):
            right = leg in (1, 3)
            self.legs.append(ax.plot([], [], "-", lw=3 if right else 2, color="k" if right else "0.65",
                                     solid_capstyle="round", zorder=3 if right else 1)[0])
            p = Circle((0, 0), meta["paw_radius"], ec="k" if right else "0.6", lw=1, zorder=4 if right else 2)
            ax.add_patch(p)
            self.paws.append(p)
        self.text = ax.text(0.01, 0.97, "", transform=ax.transAxes, va="top", fontsize=7, family="monospace")

    def draw(self, P, k, trial_label):
        g = lambda name: P[name][k]  # noqa: E731
        th = self.meta["torso_height"]
        fx, fz, bx, bz = g("torso_front_x"), g("torso_front_z"), g("torso_back_x"), g("torso_back_z")
        ux, uz = fx - bx, fz - bz
        n = np.hypot(ux, uz)
        nx, nz = -uz / n * th / 2, ux / n * th / 2
        self.torso.set_xy([[bx - nx, bz - nz], [fx - nx, fz - nz], [fx + nx, fz + nz], [bx + nx, bz + nz]])
        active = g("obstacle_active") > 0
        self.obstacle.set_visible(active)
        self.obstacle.set_x(g("obstacle_near_x"))
        sx, sz = g("sensor_x"), g("sensor_z")
        hx, hz, ox, oz = [], [], [], []
        for i in range(self.ns):
            rx, rz = g(f"ray{i}_x"), g(f"ray{i}_z")
            self.rays[i].set_data([sx, rx], [sz, rz])
            on_obstacle = active and rz > 0.002
            self.rays[i].set_color("red" if on_obstacle else "gold")
            (ox if on_obstacle else hx).append(rx)
            (oz if on_obstacle else hz).append(rz)
        self.hits.set_data(hx, hz)
        self.obst_hits.set_data(ox, oz)
        for leg in range(4):
            xs = [g(f"hipj{leg}_x"), g(f"kneej{leg}_x"), g(f"paw{leg}_x")]
            zs = [g(f"hipj{leg}_z"), g(f"kneej{leg}_z"), g(f"paw{leg}_z")]
            self.legs[leg].set_data(xs, zs)
            self.paws[leg].center = (xs[2], zs[2])
            self.paws[leg].set_facecolor(touch_colour(g(f"touch{leg}")))
        cx = g("torso_x")
        self.ax.set_xlim(cx - 0.22, cx + 0.58)
        self.ax.set_ylim(-0.02, 0.24)
        fr = int(g("touch1"))
        touch = "fore" if fr & 4 else "back" if fr & 8 else "base(obst)" if fr & 2 else "-"
        self.text.set_text(f"{trial_label}  t = {g('time'):6.2f} s  RF touch: {touch}")
        return [self.torso, self.obstacle, self.hits, self.obst_hits, self.text, *self.rays, *self.legs, *self.paws]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dir", help="a learning scenario's --out directory (with poses.csv)")
    ap.add_argument("--trial", type=int, help="1-based trial number (default: first trial with a learning signal)")
    ap.add_argument("--step", type=int, default=3, help="use every STEP-th pose (poses are 10 ms apart)")
    ap.add_argument("--fps", type=int, default=20, help="frames per second of the GIF")
    ap.add_argument("--before", type=float, default=2.5, help="seconds shown before the trial's end")
    ap.add_argument("--no-gif", action="store_true", help="only the PNG strip of frames")
    a = ap.parse_args()
    if not os.path.exists(os.path.join(a.dir, "poses.csv")):
        sys.exit(f"{a.dir}: no poses.csv (run a learning scenario with --out {a.dir})")
    meta = read_meta(a.dir)
    trial = a.trial
    if trial is None:
        trial = 1
        tpath = os.path.join(a.dir, "trials.csv")
        if os.path.exists(tpath):
            with open(tpath) as f:
                for row in csv.DictReader(f):
                    if int(row["learning_signals"]) > 0:
                        trial = int(row["trial"]) + 1
                        break
    P = read_csv(os.path.join(a.dir, "poses.csv"), trials=[trial - 1, trial])
    if "ray0_x" not in P:
        sys.exit("poses.csv has no skeleton columns (rebuild hurdle_quadruped)")
    ns = sum(1 for k in P if k.startswith("ray") and k.endswith("_x"))
    sel = np.flatnonzero((P["trial"] == trial - 1) & (P["obstacle_active"] > 0))
    if len(sel) == 0:
        sys.exit(f"trial {trial}: no poses with the obstacle placed")
    t_end = P["time"][sel[-1]]
    sel = sel[P["time"][sel] >= t_end - a.before]
    # A little after the trial's end, to see the paw land.
    tail = np.flatnonzero((P["time"] > t_end) & (P["time"] <= t_end + 0.3))
    frames = np.concatenate([sel, tail])[:: a.step]
    label = f"trial {trial}"
    tpath = os.path.join(a.dir, "trials.csv")
    if os.path.exists(tpath):
        with open(tpath) as f:
            for row in csv.DictReader(f):
                if int(row["trial"]) == trial - 1:
                    label += f" (signal {row['signal']} {row['sensor'] or ''})"

    # Strip of six frames around the crossing.
    picks = frames[np.linspace(len(frames) * 0.35, len(frames) - 1, 6).astype(int)]
    fig, axes = plt.subplots(3, 2, figsize=(12, 5.4))
    for ax, k in zip(axes.flat, picks):
        Scene(ax, meta, ns).draw(P, k, label)
        ax.tick_params(labelsize=7)
    fig.tight_layout()
    paper.save(fig, os.path.join(a.dir, f"replay_trial{trial}.png"))
    if a.no_gif:
        return
    if PIL is None:
        sys.exit("replay.py: python3-pil missing for the GIF (apt-get install python3-pil), or pass --no-gif")
    fig, ax = plt.subplots(figsize=(8, 2.9))
    scene = Scene(ax, meta, ns)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("z (m)")
    fig.tight_layout()
    anim = FuncAnimation(fig, lambda n: scene.draw(P, frames[n], label), frames=len(frames), blit=False)
    gif = os.path.join(a.dir, f"replay_trial{trial}.gif")
    anim.save(gif, writer=PillowWriter(fps=a.fps), dpi=80)
    plt.close(fig)
    print(gif)


if __name__ == "__main__":
    main()
