"""Notebook-style example of the Python module (docs/python.md): a label
movie's cells and defects, and the same for a simulation trajectory, plotted
with matplotlib. Run it cell by cell in an editor that knows `# %%`, or whole:

    PYTHONPATH=build/python /usr/bin/python3 docs/examples/notebook_cells_defects.py \
        [LABELS.npy|.tif] [--trajectory TRAJECTORY.h5] [--out FOLDER]

Without a label movie it makes a synthetic one (Voronoi cells drifting right);
without a trajectory it skips that part. Figures go to FOLDER (default
notebook_figures/)."""
# %%
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import cellfield

ap = argparse.ArgumentParser()
ap.add_argument("labels", nargs="?")
ap.add_argument("--trajectory")
ap.add_argument("--out", default="notebook_figures")
args = ap.parse_args()
os.makedirs(args.out, exist_ok=True)


def synthetic_movie(nx=160, ny=120, n=80, frames=6, seed=1):
    """Voronoi labels of n random seeds drifting by 1 pixel per frame, with
    1-pixel membranes (label 0)."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform([0, 0], [nx, ny], size=(n, 2))
    y, x = np.mgrid[0:ny, 0:nx]
    movie = []
    for k in range(frames):
        p = pts + [k, 0]
        d = np.hypot(x[..., None] - p[:, 0], y[..., None] - p[:, 1])
        o = np.argsort(d, axis=-1)[..., :2]
        d2 = np.take_along_axis(d, o, axis=-1)
        lab = (o[..., 0] + 1).astype(np.uint16)
        lab[d2[..., 1] - d2[..., 0] < 1] = 0
        movie.append(lab)
    return np.stack(movie)


# %% Load a label movie (frame, row, column)
if args.labels:
    movie = args.labels  # any input the command line reads; opened by cellfield
    first = None
else:
    movie = synthetic_movie()
    first = movie[0]

# %% Cell shapes, neighbours, tracks
cells = cellfield.analyze_cells(movie, pixel_size="1um", frame_interval="5min", tables="dict")
s = cells["summary"]
print(f"{s['n_frames']} frames, {s['n_cells']} cells, mean q {s['mean_q']:.3f}, "
      f"{s['n_vertices']} vertices")
c = cells["cells"]
last = c["frame"] == cells["summary"]["figure_frame"]  # the frame of the contours

fig, ax = plt.subplots(1, 2, figsize=(10, 4))
ax[0].hist(c["q"][last], bins=np.arange(-0.5, 12.5, 1.0))
ax[0].set_xlabel("neighbours q (figure frame)")
ax[0].set_ylabel("cells")
ct = cells["contours"]
fig_frame = cells["summary"].get("figure_frame")
for lab, loop in sorted(set(zip(ct["label"][ct["frame"] == fig_frame], ct["loop"][ct["frame"] == fig_frame]))):
    k = (ct["frame"] == fig_frame) & (ct["label"] == lab) & (ct["loop"] == loop)
    ax[1].plot(ct["x"][k], ct["y"][k], "k-", lw=0.5)
sc = ax[1].scatter(c["x"][last], c["y"][last], c=c["aspect_ratio"][last], s=12, cmap="viridis")
fig.colorbar(sc, ax=ax[1], label="aspect ratio")
ax[1].set_aspect("equal")
ax[1].invert_yaxis()  # image convention: row 0 at the top
ax[1].set_xlabel("x (um)")
ax[1].set_ylabel("y (um)")
fig.tight_layout()
fig.savefig(os.path.join(args.out, "cells.png"), dpi=120)

msd = cells["msd"]
if len(msd["lag"]):
    fig, ax = plt.subplots(figsize=(4, 3))
    ax.loglog(msd["time"][1:], msd["msd"][1:], "o-")
    ax.set_xlabel("lag (min)")
    ax.set_ylabel("MSD (um^2)")
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "msd.png"), dpi=120)

# %% Nematic defects of the cell shapes
d = cellfield.analyze_defects(movie, pixel_size="1um", frame_interval="5min", tables="dict")
for w in d["warnings"]:
    print("warning:", w)
print(f"{d['summary']['n_plus']} +1/2 and {d['summary']['n_minus']} -1/2 detections, "
      f"{d['summary']['n_tracks']} tracks")
fig, ax = plt.subplots(figsize=(6, 4.5))
dr = d["director"]
ax.quiver(dr["x"], dr["y"], np.cos(dr["angle"]) * dr["order"], np.sin(dr["angle"]) * dr["order"],
          headwidth=0, headlength=0, headaxislength=0, pivot="middle", scale=30)
df = d["defects"]
fig_frame = d["summary"].get("figure_frame", None)
k = df["frame"] == (fig_frame if isinstance(fig_frame, int) else df["frame"].max() if len(df["frame"]) else 0)
for charge, colour in ((0.5, "r"), (-0.5, "b")):
    m = k & (df["charge"] == charge)
    ax.plot(df["x"][m], df["y"][m], "o", color=colour, label=f"{charge:+g}")
ax.set_aspect("equal")
ax.invert_yaxis()
ax.legend()
ax.set_title("director (figure frame) and defects")
fig.tight_layout()
fig.savefig(os.path.join(args.out, "defects.png"), dpi=120)

# %% A simulation trajectory: frames as arrays, and the same analyses
if args.trajectory:
    t = cellfield.Trajectory(args.trajectory)
    print(t.description)
    f = t.read(-1)
    fields = cellfield.frame_fields(f)
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.imshow(fields["labels"], origin="lower", extent=(0, f["nx"] * f["h"], 0, f["ny"] * f["h"]),
              cmap="tab20", interpolation="nearest")
    ax.contour(np.arange(f["nx"]) * f["h"], np.arange(f["ny"]) * f["h"], fields["phi_max"], [0],
               colors="k", linewidths=0.5)
    ax.set_title(f"t = {f['time']:g}")
    fig.savefig(os.path.join(args.out, "trajectory_frame.png"), dpi=120)
    sim = cellfield.analyze_cells(args.trajectory, tables="dict")
    print(f"simulation: mean q {sim['summary']['mean_q']:.3f}, mu {sim['summary']['mu']}")
    sd = cellfield.analyze_defects(args.trajectory, tables="dict")
    print(f"simulation: mean +1/2 speed {sd['summary']['mean_speed_plus']}")

print("figures in", args.out)
