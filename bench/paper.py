#!/usr/bin/env python3
"""Wall time of the paper's runs (docs/performance.md, "The paper's runs: one command").

Runs each preset (data/configs/<name>.toml, the paper's 100-cell periodic box or
its 106-cell circle) for a short simulated time with `cellfield run`, times
every progress line as it arrives, and prints per preset: the wall seconds per
simulated time unit after the first `--skip` time units, the extrapolation to
the paper's t = 1000 against the 60-minute target, and what the time stepping
did (from the trajectory's /frames/solver records: steps, mean step, rejected
and unconverged tries, fixed-point iterations per try).

    python3 bench/paper.py [--presets random_periodic_medium,polar_periodic_medium]
                           [--t-end 20] [--skip 1] [--threads 2] [--out DIR] [--set KEY=VALUE ...]

The rate of the first time units is not a full run's: cells polarise and
stretch over tens of time units and a patch that grows makes every step
dearer (docs/performance.md). Run it on an otherwise idle machine: two heavy
jobs at once halve each one's rate. Writes DIR/paper_bench.json and .md.
"""
import argparse
import json
import os
import re
import subprocess
import sys
import time

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover
    sys.exit("bench/paper.py needs h5py (Debian: python3-h5py)")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET_SECONDS = 3600.0  # the paper's run (t = 1000) in 60 minutes
PAPER_T = 1000.0
PROGRESS = re.compile(r"^t = ([0-9.eE+-]+)\s*/")


def run_preset(cf, preset, out, t_end, threads, extra):
    """Runs one preset; returns [(wall seconds since start, simulated t)] of its progress lines."""
    config = os.path.join(ROOT, "data", "configs", preset + ".toml")  # (main checked that it exists)
    d = os.path.join(out, preset)
    args = [cf, "run", config, "--out", d, "--force", "-j", str(threads), "--set", f"run.t_end={t_end:g}",
            "--set", "output.dt=1" if t_end >= 2 else f"output.dt={t_end / 2:g}",
            "--set", f"output.checkpoint_dt={t_end:g}"]
    for kv in extra:
        args += ["--set", kv]
    points = []
    start = time.monotonic()
    with open(os.path.join(out, preset + ".log"), "w") as log:
        log.write("$ " + " ".join(args) + "\n")
        p = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=log, text=True, bufsize=1)
        for line in p.stderr:
            log.write(line)
            log.flush()
            m = PROGRESS.match(line)
            if m:
                points.append((time.monotonic() - start, float(m.group(1))))
            if m or line.startswith("relax"):
                print("  " + line.rstrip(), flush=True)  # the run's own progress line
        rc = p.wait()
    if rc != 0:
        sys.exit(f"bench/paper.py: {preset} failed with exit code {rc}; see {out}/{preset}.log")
    return d, points, time.monotonic() - start


def solver_stats(traj, skip):
    """What the time stepping did over the frames after t = skip."""
    with h5py.File(traj, "r") as f:
        t = np.asarray(f["frames/time"])
        s = {k: np.asarray(v) for k, v in f["frames/solver"].items()}
        patch = int(f["cells"].attrs["patch_size"])
    sel = (t > skip + 1e-9) & np.isfinite(s["steps"])
    steps = s["steps"][sel]
    rejected = s["rejected_steps"][sel]
    tries = steps + rejected
    out = {
        "steps": int(steps.sum()),
        "rejected": int(rejected.sum()),
        "unconverged": int(s["unconverged_steps"][sel].sum()),
        "mean_tau": float((s["mean_tau"][sel] * steps).sum() / max(steps.sum(), 1)),
        "iterations_per_try": float((s["mean_iterations"][sel] * tries).sum() / max(tries.sum(), 1)),
    }
    out["iterations_per_step"] = out["iterations_per_try"] * float(tries.sum()) / max(out["steps"], 1)
    out["patch_size_end"] = patch  # (numerics.grow_patch may have grown it)
    return out


def rate(points, skip):
    """Wall seconds per simulated time unit between the first progress line at t >= skip and the last."""
    pts = [(w, t) for w, t in points if t >= skip - 1e-9]
    if len(pts) < 2 or pts[-1][1] <= pts[0][1]:
        return None
    return (pts[-1][0] - pts[0][0]) / (pts[-1][1] - pts[0][1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--presets", default="random_periodic_medium",
                    help="comma-separated preset names of data/configs (default random_periodic_medium)")
    ap.add_argument("--t-end", type=float, default=20.0, help="simulated time of each run (default 20)")
    ap.add_argument("--skip", type=float, default=1.0,
                    help="time units at the start left out of the rate (default 1; the relaxation is never in it)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--out", default="paper_bench")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a parameter override for every preset (repeatable), e.g. numerics.patch_size=128")
    ap.add_argument("--cellfield", default=os.environ.get("CELLFIELD",
                                                          os.path.join(ROOT, "build", "apps", "cellfield")))
    a = ap.parse_args()
    if not os.access(a.cellfield, os.X_OK):
        sys.exit(f"bench/paper.py: no cellfield executable at {a.cellfield} (run scripts/build.sh or --cellfield)")
    if not (a.t_end > a.skip >= 0):
        sys.exit(f"bench/paper.py: --t-end ({a.t_end:g}) must exceed --skip ({a.skip:g})")
    presets = [p for p in a.presets.split(",") if p]
    for preset in presets:  # (every name checked before the first run)
        if not os.path.exists(os.path.join(ROOT, "data", "configs", preset + ".toml")):
            sys.exit(f"bench/paper.py: no preset {preset} (data/configs/{preset}.toml)")
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for preset in presets:
        print(f"bench/paper.py: {preset} to t = {a.t_end:g} on {a.threads} threads ...", flush=True)
        d, points, wall = run_preset(a.cellfield, preset, a.out, a.t_end, a.threads, a.set)
        r = {"preset": preset, "t_end": a.t_end, "skip": a.skip, "threads": a.threads, "wall_seconds": wall,
             "overrides": a.set}
        r["seconds_per_time_unit"] = rate(points, a.skip)
        if r["seconds_per_time_unit"] is not None:
            r["t1000_hours"] = r["seconds_per_time_unit"] * PAPER_T / 3600.0
            r["against_target"] = r["seconds_per_time_unit"] * PAPER_T / TARGET_SECONDS
        r.update(solver_stats(os.path.join(d, "trajectory.h5"), a.skip))
        rows.append(r)
    lines = [f"| preset | s per time unit (t > {a.skip:g}) | t = 1000 (hours) | against 60 min | mean step | "
             "iterations per step (per try) | rejected (unconverged) per 100 steps | wall s |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        sp = r["seconds_per_time_unit"]
        lines.append("| {} | {} | {} | {} | {:.4f} | {:.1f} ({:.1f}) | {:.0f} ({:.0f}) | {:.0f} |".format(
            r["preset"], f"{sp:.1f}" if sp else "", f"{r['t1000_hours']:.1f}" if sp else "",
            f"{r['against_target']:.1f}x" if sp else "", r["mean_tau"], r["iterations_per_step"],
            r["iterations_per_try"], 100 * r["rejected"] / max(r["steps"], 1),
            100 * r["unconverged"] / max(r["steps"], 1), r["wall_seconds"]))
    with open(os.path.join(a.out, "paper_bench.json"), "w") as f:
        json.dump({"runs": rows}, f, indent=2)
    with open(os.path.join(a.out, "paper_bench.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))
    print(f"bench/paper.py: wrote {a.out}/paper_bench.json and .md")


if __name__ == "__main__":
    main()
