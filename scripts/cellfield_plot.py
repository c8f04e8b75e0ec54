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
    import matplotlib.ticker
    from matplotlib.collections import PolyCollection
    import numpy as np
except ImportError as exc:  # the app treats this as a warning
    print(f"cellfield_plot.py: {exc}; install python3-matplotlib and python3-numpy", file=sys.stderr)
    sys.exit(3)

SUBCOMMANDS = {}

# Units of lengths and times in the tables (summary.json "units"; set in main).
L, T = "length units", "time units"


def _units(d):
    path = os.path.join(d, "summary.json")
    try:
        with open(path) as f:
            u = json.load(f).get("units") or {}
    except (OSError, ValueError):
        u = {}
    return u.get("length", "length units"), u.get("time", "time units")


def subcommand(name, help_text):
    def register(fn):
        SUBCOMMANDS[name] = (fn, help_text)
        return fn

    return register


def _require(path):
    if not os.path.exists(path):
        print(f"cellfield_plot.py: missing {path}", file=sys.stderr)
        sys.exit(4)


def read_csv(path):
    _require(path)
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def read_summary(d):
    path = os.path.join(d, "summary.json")
    _require(path)
    with open(path) as f:
        return json.load(f)


def num(s):
    try:
        return float(s)
    except (TypeError, ValueError):
        return math.nan


def _col(rows, name):
    return np.array([num(r[name]) for r in rows]) if rows else np.array([])


def _finite(rows, name):
    """The finite values of column `name`."""
    v = _col(rows, name)
    return v[np.isfinite(v)]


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
    x = _finite(rows, "kgamma_x")
    var = s.get("k_gamma_variable", "ar")
    xlabel = {"ar": "x = AR / <AR>", "atia": "x = (AR - 1) / (<AR> - 1)", "eigen": "x = AR^2 / <AR^2>",
              "shape": "x = s / <s> (s: eigenvalue of S_i)"}.get(var, var)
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
    if frame is None:  # the analysis' figure frame (default: the last)
        frame = int(s.get("figure_frame", contours[0]["frame"] if contours else 0))
    info = {int(r["label"]): r for r in cells if int(r["frame"]) == frame}
    time = next((num(r["time"]) for r in info.values()), math.nan)
    loops = {}
    for r in contours:
        if int(r["frame"]) != frame:
            continue
        loops.setdefault((int(r["label"]), int(r["loop"])), []).append((num(r["x"]), num(r["y"])))
    fig, ax = plt.subplots(figsize=(6.4, 5.6))
    # A periodic simulation's contours are unwrapped (a cell that crossed the
    # box's edge lies outside it): each is moved into the box by whole periods
    # and drawn with the periodic copies that reach into it, as are the vertices.
    box = _periodic_box(s)
    polys, qs, border = [], [], []
    for (label, _), pts in sorted(loops.items()):
        if label not in info:
            continue
        for moved in ([pts] if box is None else _periodic_copies(pts, box)):
            polys.append(moved)
            qs.append(int(info[label]["q"]))
            border.append(info[label]["on_border"] == "1")
    # One colour per integer q, covering every q in the frame (at least 3..9).
    qlo = min([3] + qs)
    qhi = max([9] + qs)
    cmap = plt.get_cmap("viridis", qhi - qlo + 1)
    if polys:
        pc = PolyCollection([p for p, b in zip(polys, border) if not b], cmap=cmap, edgecolors="k",
                            linewidths=0.4)
        pc.set_array(np.array([q for q, b in zip(qs, border) if not b], dtype=float))
        pc.set_clim(qlo - 0.5, qhi + 0.5)
        ax.add_collection(pc)
        ax.add_collection(PolyCollection([p for p, b in zip(polys, border) if b], facecolors="0.85",
                                         edgecolors="0.4", linewidths=0.4, hatch="///",
                                         label="border / rim cell (excluded)"))
        fig.colorbar(pc, ax=ax, label="coordination number q", ticks=range(qlo, qhi + 1))
        if box is not None:
            ax.set_xlim(0, box[0])
            ax.set_ylim(0, box[1])
        else:
            allpts = np.array([pt for p in polys for pt in p])
            ax.set_xlim(allpts[:, 0].min(), allpts[:, 0].max())
            ax.set_ylim(allpts[:, 1].min(), allpts[:, 1].max())
    vs = [(num(v["x"]), num(v["y"]), int(v["degree"])) for v in vertices if int(v["frame"]) == frame]
    if box is not None:
        vs = [(x % box[0], y % box[1], g) for x, y, g in vs]
    v3 = np.array([(x, y) for x, y, g in vs if g == 3]).reshape(-1, 2)
    v4 = np.array([(x, y) for x, y, g in vs if g >= 4]).reshape(-1, 2)
    ax.plot(v3[:, 0], v3[:, 1], ".", color="k", ms=3, label=f"vertex, degree 3 ({len(v3)})")
    ax.plot(v4[:, 0], v4[:, 1], "*", color="tab:red", ms=9, mec="k", mew=0.5,
            label=f"rosette, degree >= 4 ({len(v4)})")
    ax.set_aspect("equal")
    if not s.get("is_simulation", False):
        ax.invert_yaxis()  # image rows grow downwards
    ax.set_xlabel(f"x ({L})")
    ax.set_ylabel(f"y ({L})")
    ax.set_title(f"Cells of frame {frame} (t = {time:.4g}) coloured by q", fontsize=9)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    save(fig, d, getattr(args, "cellmap_name", None) or "cellmap.png")


def _file_frame(traj, frame):
    """The trajectory's frame of analysed frame `frame`: first + frame * every
    (`--first-frame`, `--every`)."""
    return int(traj.get("first", 0)) + frame * int(traj.get("every", 1))


def _periodic_box(s):
    """(lx, ly) of a periodic simulation's box, read from its trajectory, or None."""
    traj = s.get("trajectory")
    if not traj:
        return None
    try:
        import h5py
        with h5py.File(traj["path"], "r", swmr=True) as f:
            g = f["grid"].attrs
            if not bool(g["periodic"]):
                return None
            return int(g["nx"]) * float(g["h"]), int(g["ny"]) * float(g["h"])
    except (ImportError, OSError, KeyError):
        return None


def _periodic_copies(pts, box):
    """A closed loop of a periodic box moved by whole periods so that its
    centroid lies in [0, lx) x [0, ly), and each of its copies shifted by -1, 0
    or +1 periods that reaches into the box."""
    lx, ly = box
    cx, cy = np.mean(np.asarray(pts, dtype=float), axis=0)
    ox, oy = -math.floor(cx / lx) * lx, -math.floor(cy / ly) * ly
    out = []
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            moved = [(x + ox + a * lx, y + oy + b * ly) for x, y in pts]
            xs, ys = [x for x, _ in moved], [y for _, y in moved]
            if max(xs) >= 0 and min(xs) <= lx and max(ys) >= 0 and min(ys) <= ly:
                out.append(moved)
    return out


def _read_phase_fields(path, frame):
    """Grid and per-cell patches (phi, unwrapped origin) of one trajectory frame
    (layout in docs/file-format.md), or None with a reason."""
    try:
        import h5py
    except ImportError:
        return None, "h5py is missing (install python3-h5py)"
    try:
        with h5py.File(path, "r", swmr=True) as f:
            g = f["grid"].attrs
            grid = (int(g["nx"]), int(g["ny"]), float(g["h"]), bool(g["periodic"]))
            fr = f["frames"]
            off = fr["offset"][frame]
            if "phi" in fr:  # full level sets
                phi = fr["phi"][frame]
            else:  # compact level sets (docs/file-format.md): box values on the far field
                L = int(f["cells"].attrs["patch_size"])
                n = int(fr["box"].shape[1])
                phi = np.empty((n, L, L), dtype=np.float32)
                for i in range(n):
                    a0, b0, w, hh = (int(v) for v in fr["box"][frame, i])
                    st = int(fr["start"][frame, i])
                    phi[i] = fr["phi_far"][frame, i]
                    q = fr["phi_values"][st:st + w * hh].reshape(hh, w)
                    phi[i, b0:b0 + hh, a0:a0 + w] = q * fr["phi_quantum"][frame, i]
    except (OSError, KeyError, IndexError, ValueError) as exc:
        return None, f"cannot read {path}: {exc}"
    return (grid, phi, off), None


@subcommand("phasefields", "phase fields of one simulation frame: cells coloured, zero level sets drawn")
def plot_phasefields(d, args):
    s = read_summary(d)
    traj = s.get("trajectory")
    if not traj:  # image input: no phase fields
        return
    frame = args.frame
    if frame is None:
        frame = int(s.get("figure_frame", 0))
    data, why = _read_phase_fields(traj["path"], _file_frame(traj, frame))
    if data is None:
        print(f"cellfield_plot.py: no phasefields.png: {why}", file=sys.stderr)
        return
    (nx, ny, h, periodic), phi, off = data
    lx, ly = nx * h, ny * h
    # Each cell's weight phit = (1 + phi)/2 in [0, 1], its colour mixed in by that
    # weight; white where no cell is (sum of weights < 1), normalised where
    # cells overlap (sum > 1).
    cmap = plt.get_cmap("tab20")
    rgb = np.zeros((ny, nx, 3))
    weight = np.zeros((ny, nx))
    for i in range(phi.shape[0]):
        p = np.asarray(phi[i], dtype=float)
        w = np.clip(0.5 * (1.0 + p), 0.0, 1.0)
        ph, pw = p.shape
        ys = np.arange(ph) + int(off[i][1])
        xs = np.arange(pw) + int(off[i][0])
        if periodic:
            ys, xs = ys % ny, xs % nx
            keep_y, keep_x = np.ones(ph, bool), np.ones(pw, bool)
        else:
            keep_y, keep_x = (ys >= 0) & (ys < ny), (xs >= 0) & (xs < nx)
        sub = w[np.ix_(keep_y, keep_x)]
        yy, xx = np.ix_(ys[keep_y], xs[keep_x])
        # tab20 pairs a dark and a light shade of each hue at 2k, 2k + 1: step
        # by 7 so that cells of consecutive indices (often neighbours) differ in hue.
        c = np.array(cmap((7 * i) % 20)[:3])
        np.add.at(weight, (yy, xx), sub)
        for k in range(3):
            np.add.at(rgb[:, :, k], (yy, xx), sub * c[k])
    img = rgb / np.maximum(weight, 1.0)[:, :, None] + np.clip(1.0 - weight, 0.0, 1.0)[:, :, None]
    fig, ax = plt.subplots(figsize=(6.4, 6.0))
    ax.imshow(np.clip(img, 0, 1), origin="lower", extent=(-h / 2, lx - h / 2, -h / 2, ly - h / 2),
              interpolation="nearest")
    # Zero level sets from the analysis' contours (unwrapped), moved into the
    # box with the periodic copies that reach into it, so that cells across
    # the boundary are drawn whole (however many periods they have crossed).
    contours = read_csv(os.path.join(d, "contours.csv"))
    loops = {}
    for r in contours:
        if int(r["frame"]) == frame:
            loops.setdefault((int(r["label"]), int(r["loop"])), []).append((num(r["x"]), num(r["y"])))
    for pts in loops.values():
        for moved in (_periodic_copies(pts, (lx, ly)) if periodic else [pts]):
            moved = np.array(moved + moved[:1])
            ax.plot(moved[:, 0], moved[:, 1], "-", color="k", lw=0.6)
    ax.set_xlim(-h / 2, lx - h / 2)
    ax.set_ylim(-h / 2, ly - h / 2)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({L})")
    ax.set_ylabel(f"y ({L})")
    cov = s.get("covered_fraction")
    time = next((num(r["time"]) for r in read_csv(os.path.join(d, "cells.csv")) if int(r["frame"]) == frame),
                math.nan)
    title = f"Phase fields of frame {frame} (t = {time:.4g}): colour weighted by (1 + phi)/2, phi = 0 in black"
    if cov is not None:
        title += f"\nwhite: outside every cell; covered fraction {cov:.3f} (mean over frames)"
    ax.set_title(title, fontsize=8)
    save(fig, d, "phasefields.png")


@subcommand("msd", "mean-square displacement of the cell centres")
def plot_msd(d, args):
    rows = read_csv(os.path.join(d, "msd.csv"))
    fig, ax = plt.subplots(figsize=(5, 3.6))
    t = np.array([num(r["time"]) for r in rows])
    m = np.array([num(r["msd"]) for r in rows])
    ok = (t > 0) & (m > 0) & np.isfinite(t) & np.isfinite(m)
    t, m = t[ok], m[ok]
    if t.size:
        ax.loglog(t, m, "o-", ms=3, label="cells")
        # Reference slopes through the first point: 1 (diffusive), 2 (ballistic).
        tt = np.array([t[0], t[-1]])
        ax.loglog(tt, m[0] * (tt / t[0]), "--", color="0.4", lw=1, label="slope 1 (diffusive)")
        ax.loglog(tt, m[0] * (tt / t[0]) ** 2, ":", color="0.4", lw=1, label="slope 2 (ballistic)")
        ax.set_ylim(0.5 * m.min(), 2 * m.max())
    # Decades labelled 10^k; over less than two decades the 2 and 5 ticks in
    # between are labelled too (plain numbers), so that every axis reads.
    plain = matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}")
    for axis, vals in ((ax.xaxis, t), (ax.yaxis, m)):
        axis.set_major_locator(matplotlib.ticker.LogLocator(base=10, numticks=12))
        if vals.size and math.log10(vals.max() / vals.min()) < 2:
            axis.set_minor_locator(matplotlib.ticker.LogLocator(base=10, subs=(2.0, 5.0), numticks=12))
            axis.set_minor_formatter(plain)
            axis.set_major_formatter(plain)
        else:
            axis.set_minor_locator(matplotlib.ticker.LogLocator(base=10, subs=np.arange(2, 10), numticks=12))
            axis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.grid(True, which="major", lw=0.3, alpha=0.5)
    ax.set_xlabel(f"lag time ({T})")
    ax.set_ylabel(f"MSD ({L}$^2$)")
    ax.set_title("Mean-square displacement of cell centres", fontsize=9)
    ax.legend(fontsize=8)
    save(fig, d, "msd.png")


@subcommand("tracks", "trajectories of the cell centres over all frames")
def plot_tracks(d, args):
    rows = read_csv(os.path.join(d, "cells.csv"))
    by_track = {}
    for r in rows:
        by_track.setdefault(r["track"], []).append((num(r["time"]), num(r["x"]), num(r["y"])))
    fig, ax = plt.subplots(figsize=(5.4, 5))
    xs = [num(r["x"]) for r in rows] or [0.0, 1.0]
    ys = [num(r["y"]) for r in rows] or [0.0, 1.0]
    span = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9)
    cmap = plt.get_cmap("tab20")
    for k, (name, pts) in enumerate(sorted(by_track.items(), key=lambda kv: kv[0])):
        pts.sort()
        t, x, y = (np.array(v) for v in zip(*pts))
        # Break the line where a track wraps across a periodic boundary.
        jump = np.hypot(np.diff(x), np.diff(y)) > 0.5 * span
        start = 0
        for cut in list(np.nonzero(jump)[0] + 1) + [len(x)]:
            ax.plot(x[start:cut], y[start:cut], "-", color=cmap(k % 20), lw=1)
            start = cut
        ax.plot(x[-1:], y[-1:], "o", color=cmap(k % 20), ms=3)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({L})")
    ax.set_ylabel(f"y ({L})")
    s = read_summary(d)
    ax.set_title(f"Cell tracks: {len(by_track)} cells, {s.get('n_frames', '?')} frames "
                 f"(dot: last position)", fontsize=9)
    save(fig, d, "tracks.png")


@subcommand("frames", "time course of the frames' statistics (frames.csv): cover, overlap, mu, shape, speed")
def plot_frames(d, args):
    rows = read_csv(os.path.join(d, "frames.csv"))
    t = _col(rows, "time")
    cov, ovl = _col(rows, "covered_fraction"), _col(rows, "overlap_fraction")
    panels = [("mean_q", "mean q"), ("mu", "mu = <(q - 6)$^2$>"), ("mean_aspect_ratio", "mean aspect ratio"),
              ("mean_speed", f"mean speed\n({L}/{T})")]
    sim = np.isfinite(cov).any()
    fig, axes = plt.subplots(len(panels) + sim, 1, figsize=(5.4, 1.5 * (len(panels) + sim) + 0.6), sharex=True)
    axes = np.atleast_1d(axes)
    if sim:  # simulations: the share of the grid inside one and two cells
        ax = axes[0]
        ax.plot(t, cov, "-", lw=1, label="covered (phi > 0 of a cell)")
        ax.plot(t, ovl, "-", lw=1, label="overlap (of two cells)")
        ax.set_ylim(0, 1)
        ax.set_ylabel("fraction")
        ax.legend(fontsize=7, loc="center right")
    for ax, (name, label) in zip(axes[int(sim):], panels):
        v = _col(rows, name)
        ax.plot(t, v, ".-", ms=2, lw=0.8)
        ax.set_ylabel(label, fontsize=8)
    for ax in axes:
        ax.grid(True, lw=0.3, alpha=0.5)
    axes[-1].set_xlabel(f"time ({T})")
    s = read_summary(d)
    axes[0].set_title(f"Per frame: {len(rows)} frames; pooled mu {num(s.get('mu')):.3g}, "
                      f"mean q {num(s.get('mean_q')):.3g}", fontsize=9)
    save(fig, d, "frames.png")


@subcommand("cells", "every figure of `cellfield analyze cells`")
def plot_cells(d, args):
    plot_pq(d, args)
    plot_kgamma(d, args)
    plot_cellmap(d, args)
    plot_phasefields(d, args)
    # Snapshots of further frames (`analyze cells --snapshots`).
    for k in read_summary(d).get("snapshot_frames") or []:
        snap = argparse.Namespace(**vars(args))
        snap.frame, snap.cellmap_name = int(k), f"cellmap_frame{int(k)}.png"
        plot_cellmap(d, snap)
    if len(read_csv(os.path.join(d, "msd.csv"))) > 0:
        plot_msd(d, args)
        plot_tracks(d, args)
    if os.path.exists(os.path.join(d, "frames.csv")) and len(read_csv(os.path.join(d, "frames.csv"))) > 1:
        plot_frames(d, args)


# ---------------------------------------------------------------------------
# Analysis II: defects, flow, confinement (docs/defects-and-flow.md).


@subcommand("director", "director field of one frame with the +-1/2 defects on the cells")
def plot_director(d, args):
    s = read_summary(d)
    frame = args.frame if args.frame is not None else int(s.get("figure_frame", 0))
    director = read_csv(os.path.join(d, "director.csv"))
    contours = read_csv(os.path.join(d, "contours.csv"))
    defects = [r for r in read_csv(os.path.join(d, "defects.csv")) if int(r["frame"]) == frame]
    fig, ax = plt.subplots(figsize=(7.6, 5.6))
    loops = {}
    for r in contours:
        if int(r["frame"]) != frame:
            continue
        loops.setdefault((r["label"], r["loop"]), []).append((num(r["x"]), num(r["y"])))
    if loops:
        ax.add_collection(PolyCollection(list(loops.values()), facecolors="0.93",
                                         edgecolors="0.6", linewidths=0.4, label="cells"))
    x, y, a = _col(director, "x"), _col(director, "y"), _col(director, "angle")
    if x.size:
        ax.quiver(x, y, np.cos(a), np.sin(a), headaxislength=0, headlength=0, pivot="middle",
                  scale=40, width=0.002, color="0.2", label="director")
    scale = 0.8 * float(s.get("coarse_length") or 1.0)
    for charge, color, label in ((0.5, "tab:red", "+1/2 (arrow: head)"),
                                 (-0.5, "tab:blue", "-1/2 (three arms)")):
        pts = [r for r in defects if num(r["charge"]) == charge]
        if not pts:
            continue
        px, py, pa = _col(pts, "x"), _col(pts, "y"), _col(pts, "axis")
        ax.plot(px, py, "o" if charge > 0 else "^", color=color, ms=6, label=label)
        if charge > 0:
            ax.quiver(px, py, np.cos(pa), np.sin(pa), color=color, angles="xy",
                      scale_units="xy", scale=1 / scale, width=0.005)
        else:
            for k in range(3):
                b = pa + 2 * np.pi * k / 3
                ax.quiver(px, py, np.cos(b), np.sin(b), color=color, angles="xy",
                          scale_units="xy", scale=1.5 / scale, width=0.004,
                          headlength=0, headaxislength=0)
    g = s.get("grid", {})
    lx, ly = g.get("nx", 1) * g.get("h", 1.0), g.get("ny", 1) * g.get("h", 1.0)
    ax.set_xlim(0, lx)
    ax.set_ylim(0, ly)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x ({L})")
    ax.set_ylabel(f"y ({L})")
    orient = s.get("orientation", "cell-shape")
    scale_name = "coarse-graining" if orient == "cell-shape" else f"{orient}, sigma"
    ax.set_title(f"Director field and defects, frame {frame}\n"
                 f"{scale_name} {s.get('coarse_length', float('nan')):.3g}, "
                 f"method {s.get('method', '?')}", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    save(fig, d, "director_defects.png")


@subcommand("defect_speeds", "distributions of defect speed per charge")
def plot_defect_speeds(d, args):
    s = read_summary(d)
    steps = read_csv(os.path.join(d, "defect_steps.csv"))
    fig, ax = plt.subplots(figsize=(5, 3.6))
    for charge, color, key in ((0.5, "tab:red", "mean_speed_plus"),
                               (-0.5, "tab:blue", "mean_speed_minus")):
        sp = _finite([r for r in steps if num(r["charge"]) == charge], "speed")
        if sp.size:
            ax.hist(sp, bins=max(5, min(40, sp.size // 3)), density=True, histtype="step",
                    color=color, lw=1.5,
                    label=f"{'+' if charge > 0 else '-'}1/2 (n={sp.size}, mean {s.get(key) or float('nan'):.3g})")
    ax.set_xlabel(f"defect speed ({L} / {T})")
    ax.set_ylabel("probability density")
    ax.set_title("Defect speed distributions", fontsize=9)
    ax.legend(fontsize=8)
    save(fig, d, "defect_speeds.png")


@subcommand("defect_motion", "direction of motion relative to the defect axis")
def plot_defect_motion(d, args):
    steps = read_csv(os.path.join(d, "defect_steps.csv"))
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 4.8), subplot_kw={"projection": "polar"})
    for ax, charge, color, span in ((axes[0], 0.5, "tab:red", 2 * np.pi),
                                    (axes[1], -0.5, "tab:blue", 2 * np.pi / 3)):
        a = _finite([r for r in steps if num(r["charge"]) == charge], "motion_angle")
        nb = 24 if charge > 0 else 12
        edges = np.linspace(-span / 2, span / 2, nb + 1)
        if a.size:
            h, _ = np.histogram(a, bins=edges, density=True)
            ax.bar(0.5 * (edges[1:] + edges[:-1]), h, width=np.diff(edges), color=color, alpha=0.6)
        count = f"n = {a.size} steps" if a.size else "no steps"
        # The count in the title instead of a legend, which would overlap the
        # angle labels of a polar axes.
        ax.set_title(("+1/2: 0 = toward the head" if charge > 0 else
                      "-1/2: 0 = along an arm (mod 120 deg)") + f"\n{count}", fontsize=8, pad=14)
        ax.tick_params(labelsize=7)
        ax.set_rlabel_position(100)  # radial labels away from 0 and 180 deg
    fig.suptitle("Direction of defect motion relative to the defect axis (probability density)",
                 fontsize=9)
    fig.tight_layout()
    fig.subplots_adjust(top=0.82, bottom=0.06)  # room for the titles and the 270 deg label
    save(fig, d, "defect_motion.png")


@subcommand("defects", "every figure of `cellfield analyze defects`")
def plot_defects(d, args):
    plot_director(d, args)
    plot_defect_speeds(d, args)
    plot_defect_motion(d, args)


@subcommand("correlation", "vorticity correlation C_w(r) with its first minimum")
def plot_correlation(d, args):
    s = read_summary(d)
    rows = read_csv(os.path.join(d, "vorticity_correlation.csv"))
    fig, ax = plt.subplots(figsize=(5, 3.6))
    ax.plot(_col(rows, "r"), _col(rows, "C"), "-", color="tab:purple", label="$C_\\omega(r)$")
    rmin = s.get("vorticity_min_r")
    if rmin is not None:
        ax.axvline(rmin, color="0.4", ls="--", lw=1, label=f"first minimum r = {rmin:.3g}")
    ax.axhline(0, color="0.8", lw=0.8)
    ax.set_xlabel(f"r ({L})")
    ax.set_ylabel("$C_\\omega(r) / C_\\omega(0)$")
    ax.set_title(f"Vorticity correlation, {s.get('n_frames_used', '?')} frames", fontsize=9)
    ax.legend(fontsize=8)
    save(fig, d, "vorticity_correlation.png")


@subcommand("strain", "strain-rate maps E_xy and E_yy around +1/2 defects (head up)")
def plot_strain(d, args):
    s = read_summary(d)
    rows = read_csv(os.path.join(d, "strain_map.csv"))
    xi, eta = _col(rows, "xi"), _col(rows, "eta")
    n = int(round(math.sqrt(len(rows)))) if rows else 0
    fig, axes = plt.subplots(1, 2, figsize=(8.4, 3.8))
    for ax, key in zip(axes, ("E_xy", "E_yy")):
        if n:
            z = _col(rows, key).reshape(n, n)
            vmax = np.nanmax(np.abs(z)) if np.isfinite(z).any() else 1.0
            half = 0.5 * float(s.get("strain_box", 8))
            im = ax.imshow(z, origin="lower", extent=(-half, half, -half, half), cmap="RdBu_r",
                           vmin=-vmax, vmax=vmax)
            fig.colorbar(im, ax=ax, label=f"{key} (1 / {T})")
        ax.plot([0], [0], "o", color="k", ms=4, label="+1/2 core")
        ax.annotate("", xy=(0, 2), xytext=(0, 0), arrowprops=dict(arrowstyle="->", color="k"))
        ax.set_xlabel(f"$\\xi$ ({L})")
        ax.set_ylabel(f"$\\eta$ ({L}), head up")
        ax.set_title(f"{key}, mean over {s.get('n_defects_in_strain_average', 0)} defects",
                     fontsize=9)
        ax.legend(fontsize=7, loc="lower right")
    save(fig, d, "strain_maps.png")


@subcommand("flow", "every figure of `cellfield analyze flow`")
def plot_flow(d, args):
    plot_correlation(d, args)
    plot_strain(d, args)


@subcommand("confinement", "kymographs of v_r and v_theta")
def plot_confinement(d, args):
    s = read_summary(d)
    rows = read_csv(os.path.join(d, "kymograph.csv"))
    # The time-mean profile (radial_profile.csv; outputs older than it have
    # the two kymographs only).
    profile_path = os.path.join(d, "radial_profile.csv")
    profile = read_csv(profile_path) if os.path.exists(profile_path) else None
    fig, axes = plt.subplots(1, 3 if profile else 2, figsize=(13.5 if profile else 9, 3.8))
    if profile:
        ax = axes[2]
        pr = [p for p in profile if int(num(p["n_frames"])) > 0]
        r_p = np.array([num(p["r"]) for p in pr])
        ax.plot(r_p, [num(p["v_theta"]) for p in pr], "o-", color="tab:red", ms=3, label="$v_\\theta$")
        ax.plot(r_p, [num(p["v_r"]) for p in pr], "s-", color="tab:blue", ms=3, label="$v_r$")
        ax.axhline(0, color="grey", lw=0.8)
        ax.set_xlabel(f"r ({L})")
        ax.set_ylabel(f"time mean ({L} / {T})")
        ax.legend(fontsize=7, loc="upper left")
        ax2 = ax.twinx()
        ax2.plot(r_p, [num(p["positive_fraction"]) for p in pr], ":", color="k", lw=1)
        ax2.set_ylim(-0.02, 1.02)
        ax2.set_ylabel("frames with $v_\\theta > 0$ (dotted)")
        ax.set_title("profile over the frames", fontsize=9)
    if rows:
        t = np.array(sorted({num(r["time"]) for r in rows}))
        rr = np.array(sorted({num(r["r"]) for r in rows}))
        ti = {v: i for i, v in enumerate(t)}
        ri = {v: i for i, v in enumerate(rr)}
        for ax, key, label in zip(axes[:2], ("v_r", "v_theta"), ("$v_r$", "$v_\\theta$")):
            z = np.full((rr.size, t.size), np.nan)
            for r in rows:
                z[ri[num(r["r"])], ti[num(r["time"])]] = num(r[key])
            vmax = np.nanmax(np.abs(z)) if np.isfinite(z).any() else 1.0
            dt = (t[1] - t[0]) if t.size > 1 else 1.0
            dr = float(s.get("dr") or 1.0)
            im = ax.imshow(z, origin="lower", aspect="auto", cmap="RdBu_r", vmin=-vmax,
                           vmax=vmax, extent=(t[0] - dt / 2, t[-1] + dt / 2, 0, rr[-1] + dr / 2))
            fig.colorbar(im, ax=ax, label=f"{label} ({L} / {T})")
            ax.set_xlabel(f"time ({T})")
            ax.set_ylabel(f"r ({L})")
            ax.set_title(f"{label} averaged over angle, bin {dr:.3g}", fontsize=9)
    om = s.get("mean_angular_velocity")
    c = s.get("centre", [float("nan")] * 2)
    fig.suptitle(f"Kymographs about ({c[0]:.3g}, {c[1]:.3g}); mean angular velocity "
                 f"{om if om is None else f'{om:.3g}'} rad / {T}", fontsize=9)
    save(fig, d, "kymographs.png")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="cmd", required=True)
    for name, (_, help_text) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_text)
        p.add_argument("dir", help="folder written by the analysis")
        p.add_argument("--frame", type=int, default=None,
                       help="frame for maps (default: the analysis' figure frame, the last)")
    args = parser.parse_args()
    global L, T
    L, T = _units(args.dir)
    SUBCOMMANDS[args.cmd][0](args.dir, args)


# ---------------------------------------------------------------------------
# Sweeps (docs/sweeps.md): the phase diagram of `cellfield sweep`.


def _axis_label(ax_info):
    unit = ax_info.get("unit") or ""
    return ax_info["key"] + (f" ({unit})" if unit and unit != "1" else "")


def sweep_solid_threshold(d, rows):
    """The solid / liquid threshold on mu that `analyze cells` used for the runs
    of the sweep in `d`: `solid_threshold` of their cells/summary.json (every
    run has the same; runs without a summary are skipped). None when no run has
    one."""
    found = {}
    for r in rows:
        path = os.path.join(d, "runs", r["name"], "cells", "summary.json")
        try:
            with open(path) as f:
                t = json.load(f).get("solid_threshold")
        except (OSError, ValueError):
            continue
        if isinstance(t, (int, float)) and not isinstance(t, bool):
            found.setdefault(float(t), path)
    if len(found) > 1:
        raise ValueError("runs analysed with different solid thresholds: " +
                         ", ".join(f"{t:g} ({p})" for t, p in sorted(found.items())))
    return next(iter(found)) if found else None


# Statuses of sweep.csv whose cell columns hold the run's analysis (docs/sweeps.md).
SWEEP_CELLS_OK = ("ok", "defects_failed")


@subcommand("sweep", "phase diagram of a sweep: solid / liquid by mu with the threshold of the runs' summary.json")
def plot_sweep(d, args):
    rows = read_csv(os.path.join(d, "sweep.csv"))
    path = os.path.join(d, "sweep.json")
    if not os.path.exists(path):
        print(f"cellfield_plot.py: missing {path}", file=sys.stderr)
        sys.exit(4)
    with open(path) as f:
        sw = json.load(f)
    axes = sw.get("axes", [])
    try:
        threshold = sweep_solid_threshold(d, rows)
    except ValueError as exc:
        print(f"cellfield_plot.py: {d}: {exc}", file=sys.stderr)
        sys.exit(4)
    if threshold is None:  # no run analysed: nothing to classify; the analysis's default line
        threshold = 0.001
        print(f"cellfield_plot.py: {d}: no run has a cells/summary.json; drawing the default threshold "
              f"mu = {threshold:g}", file=sys.stderr)
    floor = 1e-5  # mu = 0 (a perfect hexagonal solid) drawn at this value on the log scale
    ok = [r for r in rows if r["status"] in SWEEP_CELLS_OK and math.isfinite(num(r["mu"]))]
    bad = [r for r in rows if r not in ok]
    mu = np.array([max(num(r["mu"]), floor) for r in ok])
    solid = np.array([num(r["mu"]) <= threshold for r in ok], dtype=bool)
    base = os.path.basename(sw.get("base", "") or "defaults")
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if len(axes) >= 2:
        kx, ky = axes[0]["key"], axes[1]["key"]
        x, y = np.array([num(r[kx]) for r in ok]), np.array([num(r[ky]) for r in ok])
        norm = matplotlib.colors.LogNorm(vmin=floor, vmax=max(1.0, float(mu.max()) if mu.size else 1.0))
        sc = None
        for mask, marker, label in ((solid, "s", f"solid (mu <= {threshold:g})"),
                                    (~solid, "o", f"liquid (mu > {threshold:g})")):
            if mask.any():
                sc = ax.scatter(x[mask], y[mask], c=mu[mask], cmap="viridis", norm=norm, marker=marker,
                                s=140, edgecolors="k", label=label)
            else:
                ax.scatter([], [], marker=marker, s=140, facecolors="none", edgecolors="k", label=label)
        for xi, yi, m in zip(x, y, mu):
            ax.annotate(f"mu={m:.2g}", (xi, yi), textcoords="offset points", xytext=(0, 11), ha="center",
                        fontsize=7)
        if bad:
            ax.scatter([num(r[kx]) for r in bad], [num(r[ky]) for r in bad], marker="x", color="tab:red",
                       s=60, label="failed run")
        if sc is not None:
            cb = fig.colorbar(sc, ax=ax, label="mu = sum (q - 6)^2 P(q)")
            cb.ax.axhline(threshold, color="tab:red", lw=2)  # the solid / liquid threshold
        # The threshold as a contour line where the grid allows it.
        if ok and len(set(x)) >= 2 and len(set(y)) >= 2 and (mu > threshold).any() and \
                (mu <= threshold).any():
            try:
                ax.tricontour(x, y, np.log10(mu), levels=[math.log10(threshold)], colors="tab:red",
                              linestyles="--")
                ax.plot([], [], "--", color="tab:red", label=f"mu = {threshold:g}")
            except Exception:  # degenerate triangulation: points only
                pass
        ax.set_xlabel(_axis_label(axes[0]))
        ax.set_ylabel(_axis_label(axes[1]))
        ax.margins(0.15)
        extra = f"; {len(axes) - 2} further axes pooled" if len(axes) > 2 else ""
    else:
        kx = axes[0]["key"] if axes else "name"
        x = np.array([num(r[kx]) for r in ok])
        order = np.argsort(x)
        ax.semilogy(x[order], mu[order], "-", color="0.6")
        ax.semilogy(x[solid], mu[solid], "s", color="tab:blue", ms=8, label=f"solid (mu <= {threshold:g})")
        ax.semilogy(x[~solid], mu[~solid], "o", color="tab:orange", ms=8, label=f"liquid (mu > {threshold:g})")
        ax.axhline(threshold, color="tab:red", ls="--", label=f"threshold mu = {threshold:g}")
        ax.set_xlabel(_axis_label(axes[0]) if axes else "run")
        ax.set_ylabel("mu = sum (q - 6)^2 P(q)")
        extra = ""
    ax.set_title(f"Phase diagram, {len(ok)} of {len(rows)} runs analysed{extra}\n"
                 f"base {base}, t_end = {rows[0]['t_end'] if rows else '?'}", fontsize=9)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=4, framealpha=0.8)
    save(fig, d, "phase_diagram.png")
    if ok and "defect_density" in ok[0] and any(math.isfinite(num(r["defect_density"])) for r in ok):
        plot_sweep_defects(d, ok, axes, base)


def plot_sweep_defects(d, ok, axes, base):
    """Defect density and creation rate against activity (physics.v0 if swept)."""
    keys = [a["key"] for a in axes]
    kx = "physics.v0" if "physics.v0" in keys else (keys[-1] if keys else None)
    if kx is None:
        return
    others = [k for k in keys if k != kx]
    groups = {}
    for r in ok:
        groups.setdefault(tuple(r[k] for k in others), []).append(r)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.8))
    for g, rs in sorted(groups.items()):
        rs.sort(key=lambda r: num(r[kx]))
        x = [num(r[kx]) for r in rs]
        label = ", ".join(f"{k} = {v}" for k, v in zip(others, g)) or "runs"
        a1.plot(x, [num(r["defect_density"]) for r in rs], "o-", label=label)
        a2.plot(x, [num(r["creation_rate"]) for r in rs], "s-", label=label)
    ax_info = next(a for a in axes if a["key"] == kx)
    for a, yl in ((a1, "defect density (1/length$^2$)"), (a2, "creation rate (1/(length$^2$ time))")):
        a.set_xlabel(_axis_label(ax_info))
        a.set_ylabel(yl)
        a.legend(fontsize=7)
    fig.suptitle(f"Defects against activity, base {base}", fontsize=9)
    save(fig, d, "defects_vs_activity.png")


if __name__ == "__main__":
    main()
