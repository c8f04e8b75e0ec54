#!/usr/bin/python3
"""The paper's observables of one or more cellfield runs, side by side with the
paper's reported values (docs/tutorial.md, "The paper side by side").

    /usr/bin/python3 scripts/paper_table.py --out table RUN [RUN ...] [--from-time T] [--to-time T]

RUN is LABEL=PATH/trajectory.h5 (or a bare path; the label is then the run
folder's name), optionally followed by @T to analyse that run from t >= T
instead of --from-time. For each run it calls the analysis apps on the frames at
t >= --from-time (default 0; e.g. 50 to leave the start's transient out) and
t <= --to-time (default: to the last frame; e.g. to compare runs of different
lengths over the same times):
`analyze cells` (the default tiling relation; its summary fits k with every
k-Gamma variable), `analyze defects` (also with `--every 5`: the +1/2
speed depends on the frame interval), `analyze flow`, and for a run in
a circle `analyze confinement`; their outputs are in OUT/LABEL/. Each cell's
area inside phi > 0 and the covered and overlap fractions come from the phase
fields of every frame (read with the `cellfield` module). It writes
OUT/paper_table.md, OUT/paper_table.csv, OUT/paper_table.json and
OUT/paper_table.png (one panel per observable: each run beside the paper's
value where the paper gives one). The model of each run is read from its
trajectory, so the paper's column is that model's.

Run scripts/build.sh first; CELLFIELD=path overrides build/apps/cellfield.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tomllib

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "build", "python"))

# The paper's reported figures (its Table and Figures; medium activity unless
# noted). None: the paper gives no number for that model.
PAPER = {
    "mean_q": {m: "close to 6" for m in ("random", "elongation", "polar", "nematic")},
    "mu": {"random": 0.41, "elongation": 0.40, "polar": 0.44, "nematic": 0.45},  # comparable state
    "rosette_ratio": {"random": 0.048, "elongation": 0.026, "polar": 0.055, "nematic": 0.013},
    "k_gamma": {"random": 3.12, "elongation": 2.60, "polar": 2.87, "nematic": 4.20},
    "k_gamma_atia": {m: "2-3 (experiments)" for m in ("random", "elongation", "polar", "nematic")},
    # The paper's k, if its AR is the shape tensor's eigenvalue (docs/analysis.md, "k-Gamma").
    "k_gamma_shape": {"random": 3.12, "elongation": 2.60, "polar": 2.87, "nematic": 4.20},
    "mean_speed_plus": {"random": 0.954, "elongation": 0.710, "polar": 0.653, "nematic": 0.294},
    "head_first_fraction_plus": {"random": "no preference (0.5)", "elongation": "head-first (> 0.5)",
                                 "polar": "tail-first (< 0.5)", "nematic": "tail-first (< 0.5)"},
    "mean_angular_velocity": {"random": "no rotation", "polar": "rotates as a whole"},
    "covered_fraction": {m: "about 0.9" for m in ("random", "elongation", "polar", "nematic")},
}
PAPER["head_first_fraction_plus_persistent"] = PAPER["head_first_fraction_plus"]

# (key, label, unit) in the table's order.
ROWS = [
    ("t_range", "frames analysed (time)", ""),
    ("covered_fraction", "covered fraction (mean over frames)", ""),
    ("overlap_fraction_max", "overlap fraction (largest frame)", ""),
    ("area_worst", "area inside phi > 0 against the first frame: worst cell and frame", "%"),
    ("area_mean_worst", "the same, mean over cells, worst frame", "%"),
    ("cells_in_pieces_fraction", "cell-frames whose phi > 0 is in two or more pieces", ""),
    ("mean_q", "mean q (tiling relation)", ""),
    ("mu", "mu (variance of q)", ""),
    ("P_q", "P(q = 4, 5, 6, 7)", ""),
    ("vertices_per_cell_frame", "vertices per cell and frame", ""),
    ("rosette_ratio", "rosette ratio", ""),
    ("rosette_ratio_merged", "rosette ratio, junctions merged within a fraction of the cell radius R", ""),
    ("mean_aspect_ratio", "mean aspect ratio", ""),
    ("k_gamma", "k, x = AR/<AR> [95 %]", ""),
    ("k_gamma_eigen", "k, x = AR^2/<AR^2> (eigenvalue ratio of M) [95 %]", ""),
    ("k_gamma_atia", "k, x = (AR-1)/(<AR>-1) [95 %]", ""),
    ("k_gamma_shape", "k, x = s/<s>, s the positive eigenvalue of S_i [95 %]", ""),
    ("frame_interval", "frame interval", "time"),
    ("mean_speed_plus", "mean +1/2 speed", "length/time"),
    ("mean_speed_plus_every5", "mean +1/2 speed over 5 frame intervals", "length/time"),
    ("head_first_fraction_plus", "+1/2 head-first fraction", ""),
    ("head_first_fraction_plus_ci", "the same, 95 % interval (Wilson, steps as independent)", ""),
    ("head_first_fraction_plus_persistent", "+1/2 head-first fraction, tracks of >= 10 frames [95 %]", ""),
    ("mean_speed_plus_persistent", "mean +1/2 speed, tracks of >= 10 frames", "length/time"),
    ("defect_density", "defect density (+1/2 and -1/2 per area)", "1/length^2"),
    ("vorticity_min_r", "first minimum of C_w(r)", "length"),
    ("E_yy_head", "E_yy at the head of +1/2", "1/time"),
    ("mean_angular_velocity", "angular velocity (circle)", "1/time"),
    ("mean_abs_angular_velocity", "its magnitude, mean over frames (circle)", "1/time"),
    ("angular_velocity_persistence", "persistence of its sense: abs(mean) / mean magnitude (1: one sense)", ""),
    ("mean_rigid_rotation_fraction", "share of the squared speed in the rigid rotation (circle)", ""),
    ("mean_cell_speed", "mean cell speed", "length/time"),
]


def run_app(cf, args, log):
    with open(log, "a") as f:
        f.write("$ " + " ".join([cf] + args) + "\n")
        f.flush()
        r = subprocess.run([cf] + args, stdout=f, stderr=subprocess.STDOUT)
    if r.returncode != 0:
        sys.exit(f"paper_table: '{' '.join(args[:2])}' failed with exit code {r.returncode}; see {log}")


def summary(d):
    with open(os.path.join(d, "summary.json")) as f:
        return json.load(f)


def phase_field_frames(t, to_time=None):
    """Per frame of trajectory t (read once, in order, up to the last frame at
    t <= to_time): its time, each cell's area inside phi > 0 and speed, and the
    covered and overlap fractions of the allowed points, from the phase
    fields."""
    times, areas, speeds, covered, overlap = [], [], [], [], []
    for k in range(len(t)):
        f = t.read(k)
        if to_time is not None and times and f["time"] > to_time + 1e-9:
            break  # (frames are in time order; the first frame is always kept)
        h2 = f["h"] ** 2
        nx, ny = f["nx"], f["ny"]
        count = np.zeros((ny, nx), dtype=np.int16)
        cell_areas = []
        for c in f["cells"]:
            inside = (c["phi"] > 0).astype(np.int16)
            cell_areas.append(float(inside.sum() * h2))  # (the whole patch, before any cropping below)
            hh, ww = inside.shape
            ys, xs = c["oy"] + np.arange(hh), c["ox"] + np.arange(ww)
            if f["periodic"]:
                ys, xs = ys % ny, xs % nx
            else:  # patch points beyond a bounded grid's edge are dropped
                keep_y, keep_x = (ys >= 0) & (ys < ny), (xs >= 0) & (xs < nx)
                inside, ys, xs = inside[np.ix_(keep_y, keep_x)], ys[keep_y], xs[keep_x]
            if len(ys) <= ny and len(xs) <= nx:
                count[np.ix_(ys, xs)] += inside  # (no point twice: a plain, much faster sum)
            else:  # a periodic patch wider than the box wraps onto itself
                np.add.at(count, (ys[:, None], xs[None, :]), inside)
        allowed = nx * ny if f["allowed"] is None else int(np.count_nonzero(f["allowed"]))
        times.append(f["time"])
        areas.append(cell_areas)
        speeds.append([float(np.hypot(*c["velocity"])) for c in f["cells"]])
        covered.append(np.count_nonzero(count) / allowed)
        overlap.append(np.count_nonzero(count > 1) / allowed)
    return np.array(times), np.array(areas), np.array(speeds), np.array(covered), np.array(overlap)


def analyse(cf, label, traj, out, from_time, to_time=None):
    import cellfield
    t = cellfield.Trajectory(traj)
    params = tomllib.loads(t.params_toml)
    model = params["model"]["name"]
    circle = params["domain"].get("confinement", "none") == "circle"
    times, areas, speeds, covered, overlap = phase_field_frames(t, to_time)
    # The first frame at t >= from_time (the last frame if none is).
    first = min(int(np.searchsorted(times, from_time - 1e-9)), len(times) - 1)
    # ... and the last at t <= to_time (the frames after it are left out).
    if to_time is not None:
        last = max(int(np.searchsorted(times, to_time + 1e-9)) - 1, first)
        times, areas, speeds = times[:last + 1], areas[:last + 1], speeds[:last + 1]
        covered, overlap = covered[:last + 1], overlap[:last + 1]
    d = os.path.join(out, label)
    os.makedirs(d, exist_ok=True)
    log = os.path.join(d, "analysis.log")
    sel = ["--first-frame", str(first)] + (["--last-frame", str(len(times) - 1)] if to_time is not None else [])
    run_app(cf, ["analyze", "cells", traj, "--out", os.path.join(d, "cells"), "-q"] + sel, log)
    run_app(cf, ["analyze", "defects", traj, "--out", os.path.join(d, "defects"), "-q"] + sel, log)
    # The +1/2 speed depends on the frame interval (the cores jitter between
    # frames, docs/tutorial.md): once more over five frame intervals.
    run_app(cf, ["analyze", "defects", traj, "--out", os.path.join(d, "defects_every5"), "-q", "--no-figures",
                 "--every", "5"] + sel, log)
    run_app(cf, ["analyze", "flow", traj, "--out", os.path.join(d, "flow"), "-q"] + sel, log)
    if circle:
        run_app(cf, ["analyze", "confinement", traj, "--out", os.path.join(d, "confinement"), "-q"] + sel, log)
    c = summary(os.path.join(d, "cells"))
    de = summary(os.path.join(d, "defects"))
    fl = summary(os.path.join(d, "flow"))
    r = {"label": label, "model": model, "circle": circle, "trajectory": traj,
         "t_range": [float(times[first]), float(times[-1])], "n_frames": c["n_frames"]}
    r["cells_in_pieces_fraction"] = c["cells_in_pieces_fraction"]
    r["mean_q"] = c["mean_q"]
    r["mu"] = c["mu"]
    r["P_q"] = [c["P_q"].get(str(q), 0.0) for q in (4, 5, 6, 7)]
    # every cell-frame (n_cells_used leaves out the cells at a wall or facing a gap)
    r["vertices_per_cell_frame"] = c["n_vertices"] / c["n_cells"] if c.get("n_cells") else None
    r["rosette_ratio"] = c["rosette_ratio"]
    # The same with the junctions merged at lengths proportional to the cells'
    # size (docs/analysis.md, "The rosette ratio against the merge length").
    by_merge = c.get("rosette_ratio_by_merge_length", [])
    r["rosette_ratio_by_merge_length"] = by_merge
    r["rosette_ratio_merged"] = "; ".join(
        f"{e['radius_fraction']:g} R ({e['merge_length']:.2g}): "
        + ("-" if e["rosette_ratio"] is None else f"{100 * e['rosette_ratio']:.2g} %") for e in by_merge) or None
    r["mean_aspect_ratio"] = c["mean_aspect_ratio"]
    by = c["k_gamma_by_variable"]
    for key, var in (("k_gamma", "ar"), ("k_gamma_atia", "atia"), ("k_gamma_eigen", "eigen"),
                     ("k_gamma_shape", "shape")):
        f = by[var]
        r[key] = None if f["k"] is None else [f["k"]] + list(f["ci"])
    r["mean_speed_plus"] = de["mean_speed_plus"]
    r["frame_interval"] = float(np.mean(np.diff(times[first:]))) if len(times) > first + 1 else None
    r["mean_speed_plus_every5"] = summary(os.path.join(d, "defects_every5"))["mean_speed_plus"]
    r["head_first_fraction_plus"] = de["head_first_fraction_plus"]
    ci = de["head_first_fraction_plus_ci"]
    r["head_first_fraction_plus_ci"] = None if None in ci else ci  # (null without +1/2 steps)
    hp, ci = de["head_first_fraction_plus_persistent"], de["head_first_fraction_plus_persistent_ci"]
    r["head_first_fraction_plus_persistent"] = None if hp is None or None in ci else [hp] + ci
    r["mean_speed_plus_persistent"] = de["mean_speed_plus_persistent"]
    r["defect_density"] = de["defect_density"]
    r["vorticity_min_r"] = fl["vorticity_min_r"]
    r["E_yy_head"] = fl["E_yy_head"]
    co = summary(os.path.join(d, "confinement")) if circle else {}
    for k in ("mean_angular_velocity", "mean_abs_angular_velocity", "angular_velocity_persistence",
              "mean_rigid_rotation_fraction"):
        r[k] = co.get(k)
    # Each cell's area against the run's first frame, over every frame; the
    # rest over the analysed frames.
    rel = areas / areas[0][None, :] - 1
    mean_rel = rel.mean(axis=1)
    r["covered_fraction"] = float(np.mean(covered[first:]))
    r["overlap_fraction_max"] = float(np.max(overlap[first:]))
    r["area_worst"] = float(100 * np.max(np.abs(rel)))
    r["area_mean_worst"] = float(100 * mean_rel[np.argmax(np.abs(mean_rel))])
    r["mean_cell_speed"] = float(np.nanmean(speeds[first:]))
    return r


def fmt(v):
    if v is None:
        return ""
    if isinstance(v, str):
        return v
    if isinstance(v, list):
        if len(v) == 3 and all(isinstance(x, (int, float)) for x in v):
            return f"{v[0]:.3g} [{v[1]:.3g}, {v[2]:.3g}]"
        if len(v) == 2:
            return f"{v[0]:.4g}-{v[1]:.4g}"
        return ", ".join(f"{x:.2f}" for x in v)
    if isinstance(v, float):
        return f"{v:.3g}"
    return str(v)


def paper_value(key, model):
    return PAPER.get(key, {}).get(model)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="LABEL=PATH/trajectory.h5[@T] or a path")
    ap.add_argument("--out", required=True)
    ap.add_argument("--from-time", type=float, default=0.0,
                    help="analyse the frames at t >= this (default 0: all)")
    ap.add_argument("--to-time", type=float, default=None,
                    help="analyse the frames at t <= this (default: to the last)")
    args = ap.parse_args()
    cf = os.environ.get("CELLFIELD", os.path.join(ROOT, "build", "apps", "cellfield"))
    if not os.access(cf, os.X_OK):
        sys.exit(f"paper_table: no cellfield executable at {cf} (run scripts/build.sh or set CELLFIELD)")
    results = []
    for spec in args.runs:
        from_time = args.from_time
        head, at, t = spec.rpartition("@")
        if at:
            try:  # a number after the last @ (else the @ is part of the path)
                from_time, spec = float(t), head
            except ValueError:
                pass
        if args.to_time is not None and from_time > args.to_time:
            sys.exit(f"paper_table: {spec}: the first time analysed ({from_time:g}) is after --to-time "
                     f"({args.to_time:g})")
        label, _, path = spec.rpartition("=")
        if not label:
            label = os.path.basename(os.path.dirname(os.path.abspath(path))) or "run"
        if not os.path.isfile(path):
            sys.exit(f"paper_table: no trajectory at {path}")
        print(f"paper_table: {label}: analysing {path}", flush=True)
        results.append(analyse(cf, label, path, args.out, from_time, args.to_time))
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "paper_table.json"), "w") as f:
        json.dump({"from_time": args.from_time, "runs": results}, f, indent=2)
    header = ["observable"]
    for r in results:
        header += [r["label"] + (" (circle)" if r["circle"] else ""), f"paper ({r['model']})"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    rows_csv = [["key", "observable", "unit"] + sum([[r["label"], "paper_" + r["model"]] for r in results], [])]
    for key, name, unit in ROWS:
        cells = [name + (f" ({unit})" if unit else "")]
        rc = [key, name, unit]
        for r in results:
            pv = paper_value(key, r["model"])
            if key == "mean_angular_velocity" and not r["circle"]:
                pv = None
            cells += [fmt(r.get(key)), fmt(pv)]
            rc += [fmt(r.get(key)), fmt(pv)]
        lines.append("| " + " | ".join(cells) + " |")
        rows_csv.append(rc)
    with open(os.path.join(args.out, "paper_table.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(args.out, "paper_table.csv"), "w", newline="") as f:
        csv.writer(f).writerows(rows_csv)
    figure(results, os.path.join(args.out, "paper_table.png"))
    print("\n".join(lines))
    print(f"paper_table: wrote {args.out}/paper_table.md, .csv, .json, .png")


def figure(results, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    keys = [("mean_q", "mean q"), ("mu", "mu"), ("rosette_ratio", "rosette ratio"), ("k_gamma", "k (AR/<AR>)"),
            ("k_gamma_shape", "k (s/<s>, s of S_i)"), ("mean_aspect_ratio", "mean aspect ratio"), ("mean_speed_plus", "mean +1/2 speed"),
            ("head_first_fraction_plus", "head-first fraction"), ("defect_density", "defect density"),
            ("vorticity_min_r", "C_w first minimum"), ("E_yy_head", "E_yy at the head"),
            ("covered_fraction", "covered fraction"), ("area_worst", "worst area change (%)")]
    fig, axes = plt.subplots(4, 4, figsize=(14, 12))
    for ax in axes.flat[len(keys):]:
        ax.set_visible(False)
    for ax, (key, title) in zip(axes.flat, keys):
        names, vals, colours = [], [], []
        for r in results:
            v = r.get(key)
            if isinstance(v, list):
                v = v[0]
            if isinstance(v, (int, float)):
                names.append(r["label"])
                vals.append(v)
                colours.append("tab:blue")
            pv = paper_value(key, r["model"])
            if key == "mean_q":
                pv = 6.0
            if isinstance(pv, (int, float)):
                names.append("paper " + r["model"])
                vals.append(pv)
                colours.append("tab:orange")
        ax.bar(range(len(vals)), vals, color=colours)
        ax.set_xticks(range(len(vals)))
        ax.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
        ax.set_title(title, fontsize=10)
        if key == "head_first_fraction_plus":
            ax.axhline(0.5, color="grey", lw=0.8, ls="--")
    fig.suptitle("cellfield runs (blue) beside the paper's values (orange)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    main()
