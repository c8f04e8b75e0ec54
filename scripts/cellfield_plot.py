#!/usr/bin/env python3
"""Figures for cellfield analysis outputs.

Usage: cellfield_plot.py SUBCOMMAND DIR [options]

Each subcommand reads the tables an analysis wrote into DIR and writes PNG
figures next to them. `cells` makes every figure of `cellfield analyze cells`;
other analyses add their own subcommand with `@subcommand`.

Exit codes: 0 ok, 3 matplotlib/numpy missing, 4 input tables missing.
"""
import argparse
import csv
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    import numpy as np
except ImportError as exc:  # the app treats this as a warning
    print(f"cellfield_plot.py: {exc}; install python3-matplotlib and python3-numpy", file=sys.stderr)
    sys.exit(3)

SUBCOMMANDS = {}


def subcommand(name, help_text):
    def register(fn):
        SUBCOMMANDS[name] = (fn, help_text)
        return fn

    return register


def read_csv(path):
    if not os.path.exists(path):
        print(f"cellfield_plot.py: missing {path}", file=sys.stderr)
        sys.exit(4)
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_summary(d):
    path = os.path.join(d, "summary.json")
    if not os.path.exists(path):
        print(f"cellfield_plot.py: missing {path}", file=sys.stderr)
        sys.exit(4)
    with open(path) as f:
        return json.load(f)


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def save(fig, d, name):
    path = os.path.join(d, name)
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    print(f"wrote {path}")


@subcommand("pq", "coordination number distribution P(q) as bars")
def plot_pq(d, args):
    s = read_summary(d)
    pq = {int(k): v for k, v in (s.get("P_q") or {}).items()}
    fig, ax = plt.subplots(figsize=(5, 3.6))
    if pq:
        qs = sorted(pq)
        ax.bar(qs, [pq[q] for q in qs], color="tab:blue", width=0.8, label="cells")
        ax.set_xticks(qs)
        ax.set_ylim(0, 1.3 * max(pq.values()))  # room for the legend
    ax.set_xlabel("coordination number q (neighbours)")
    ax.set_ylabel("P(q)")
    mu, mean_q = s.get("mu"), s.get("mean_q")
    sub = "" if mu is None else f"  mean q = {mean_q:.3f}, mu = {mu:.3g} ({s.get('phase')})"
    ax.set_title("Coordination number distribution\n" + sub, fontsize=9)
    ax.legend(title=f"n = {s.get('n_cells_used')} cells, {s.get('n_frames')} frame(s)", fontsize=7,
              title_fontsize=7, loc="upper right")
    save(fig, d, "pq.png")


@subcommand("kgamma", "histogram of the rescaled aspect ratio with the k-Gamma fit")
def plot_kgamma(d, args):
    s = read_summary(d)
    rows = read_csv(os.path.join(d, "cells.csv"))
    x = np.array([num(r["kgamma_x"]) for r in rows])
    x = x[np.isfinite(x)]
    var = s.get("k_gamma_variable", "ar")
    xlabel = "x = AR / <AR>" if var == "ar" else "x = (AR - 1) / (<AR> - 1)"
    fig, ax = plt.subplots(figsize=(5, 3.6))
    if x.size:
        ax.hist(x / x.mean(), bins=max(5, min(40, int(np.sqrt(x.size)) + 1)), density=True,
                color="0.7", edgecolor="0.3", label=f"cells (n = {x.size})")
    k = s.get("k_gamma")
    if k:
        lo, hi = s.get("k_gamma_ci") or [math.nan, math.nan]
        xs = np.linspace(1e-3, max(3.0, float(x.max() / x.mean()) if x.size else 3.0), 400)
        logpdf = k * math.log(k) - math.lgamma(k) + (k - 1) * np.log(xs) - k * xs
        ax.plot(xs, np.exp(logpdf), color="tab:red",
                label=f"k-Gamma fit, k = {k:.3g} [{lo:.3g}, {hi:.3g}] (95 %)")
    ax.set_xlabel(xlabel + " (rescaled to mean 1)")
    ax.set_ylabel("probability density")
    ax.set_title("Shape variability: k-Gamma maximum-likelihood fit", fontsize=9)
    ax.legend(fontsize=7)
    save(fig, d, "kgamma.png")


@subcommand("cellmap", "cells of one frame coloured by q, vertices and rosettes marked")
def plot_cellmap(d, args):
    s = read_summary(d)
    cells = read_csv(os.path.join(d, "cells.csv"))
    contours = read_csv(os.path.join(d, "contours.csv"))
    vertices = read_csv(os.path.join(d, "vertices.csv"))
    frame = args.frame
    if frame is None:
        frame = int(contours[0]["frame"]) if contours else 0
    info = {int(r["label"]): r for r in cells if int(r["frame"]) == frame}
    loops = {}
    for r in contours:
        if int(r["frame"]) != frame:
            continue
        loops.setdefault((int(r["label"]), int(r["loop"])), []).append((num(r["x"]), num(r["y"])))
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    polys, qs, border = [], [], []
    for (label, _), pts in sorted(loops.items()):
        if label not in info:
            continue
        polys.append(pts)
        qs.append(int(info[label]["q"]))
        border.append(info[label]["on_border"] == "1")
    cmap = plt.get_cmap("viridis", 8)
    if polys:
        pc = PolyCollection([p for p, b in zip(polys, border) if not b], cmap=cmap, edgecolors="k",
                            linewidths=0.4)
        pc.set_array(np.array([q for q, b in zip(qs, border) if not b], dtype=float))
        pc.set_clim(2.5, 10.5)
        ax.add_collection(pc)
        ax.add_collection(PolyCollection([p for p, b in zip(polys, border) if b], facecolors="0.85",
                                         edgecolors="0.4", linewidths=0.4, hatch="///",
                                         label="border cell (excluded)"))
        fig.colorbar(pc, ax=ax, label="coordination number q", ticks=range(3, 11))
        allpts = np.array([pt for p in polys for pt in p])
        ax.set_xlim(allpts[:, 0].min(), allpts[:, 0].max())
        ax.set_ylim(allpts[:, 1].min(), allpts[:, 1].max())
    vs = [(num(v["x"]), num(v["y"]), int(v["degree"])) for v in vertices if int(v["frame"]) == frame]
    v3 = np.array([(x, y) for x, y, g in vs if g == 3]).reshape(-1, 2)
    v4 = np.array([(x, y) for x, y, g in vs if g >= 4]).reshape(-1, 2)
    ax.plot(v3[:, 0], v3[:, 1], ".", color="k", ms=3, label=f"vertex, degree 3 ({len(v3)})")
    ax.plot(v4[:, 0], v4[:, 1], "*", color="tab:red", ms=9, mec="k", mew=0.5,
            label=f"rosette, degree >= 4 ({len(v4)})")
    ax.set_aspect("equal")
    if not s.get("is_simulation", False):
        ax.invert_yaxis()  # image rows grow downwards
    ax.set_xlabel("x (length units)")
    ax.set_ylabel("y (length units)")
    ax.set_title(f"Cells of frame {frame} coloured by q", fontsize=9)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    save(fig, d, "cellmap.png")


@subcommand("msd", "mean-square displacement of the cell centres")
def plot_msd(d, args):
    rows = read_csv(os.path.join(d, "msd.csv"))
    fig, ax = plt.subplots(figsize=(5, 3.6))
    t = np.array([num(r["time"]) for r in rows])
    m = np.array([num(r["msd"]) for r in rows])
    if t.size:
        ax.loglog(t, m, "o-", ms=3, label="cells")
    ax.set_xlabel("lag time (time units)")
    ax.set_ylabel("MSD (length units$^2$)")
    ax.set_title("Mean-square displacement of cell centres", fontsize=9)
    ax.legend(fontsize=8)
    save(fig, d, "msd.png")


@subcommand("cells", "every figure of `cellfield analyze cells`")
def plot_cells(d, args):
    plot_pq(d, args)
    plot_kgamma(d, args)
    plot_cellmap(d, args)
    if len(read_csv(os.path.join(d, "msd.csv"))) > 0:
        plot_msd(d, args)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    for name, (_, help_text) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text)
        p.add_argument("dir", help="folder written by the analysis")
        p.add_argument("--frame", type=int, default=None, help="frame for maps (default: first)")
    args = parser.parse_args()
    SUBCOMMANDS[args.cmd][0](args.dir, args)


if __name__ == "__main__":
    main()
