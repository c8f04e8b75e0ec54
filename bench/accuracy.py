#!/usr/bin/env python3
"""Accuracy harness of the solver's time stepping (docs/numerics.md, "Accuracy").

Runs small cases with several schemes and step controls through the
`cellfield run` command, reads the trajectories with h5py and prints, per case
and run, the observables, their error against the case's converged reference
and the cost (steps, fixed-point iterations, FFT solves per cell and simulated
time unit, wall time).

The reference of a case is the implicit scheme with fixed small steps solved to
a fixed-point tolerance of 1e-9 (`ref` runs); the table also shows the same
observables from a second fixed step and from the stabilized scheme at small
steps, so that the reference's convergence can be read off.

    python3 bench/accuracy.py [--cellfield build/apps/cellfield] [--cases a,b] [--quick] [--out DIR]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np

try:
    import h5py
except ImportError:  # pragma: no cover
    sys.exit("bench/accuracy.py needs h5py (Debian: python3-h5py)")

PI = math.pi


def cells_csv(path, rows):
    with open(path, "w") as f:
        f.write("x,y,r,theta\n")
        for r in rows:
            f.write(",".join(str(v) for v in r) + "\n")


# Each case: the parameters (a list of key=value), its cells (or None for the
# lattice start), the observable time grid and which observables to report.
PAIR_LX = 24.0  # the head-on cases' box width (their mirror is x -> PAIR_LX - x)


def cases(workdir):
    c = {}
    two = os.path.join(workdir, "two.csv")
    cells_csv(two, [(9, 6, 2.8, 0.0), (15, 6, 2.8, PI)])
    base_two = [f"domain.lx={PAIR_LX:g}", "domain.ly=12", "numerics.patch_size=80", "init.n_cells=2",
                "init.method=\"file\"", f"init.file=\"{two}\"", "init.shape=\"disc\"", "init.relax_time=0",
                "random.D_r=0", "run.t_end=1.5", "output.dt=0.05"]
    c["collision_2.4"] = dict(params=base_two + ["physics.v0=2.4"], obs="pair")
    c["collision_3.6"] = dict(params=base_two + ["physics.v0=3.6"], obs="pair")
    three = os.path.join(workdir, "three.csv")
    cells_csv(three, [(5.6, 6, 2.8, 0.0), (12, 6, 2.8, PI / 2), (18.4, 6, 2.8, PI)])
    c["three_in_row"] = dict(params=["domain.lx=24", "domain.ly=12", "numerics.patch_size=80", "init.n_cells=3",
                                     "init.method=\"file\"", f"init.file=\"{three}\"", "init.shape=\"disc\"",
                                     "init.relax_time=0", "random.D_r=0", "run.t_end=1.5", "output.dt=0.05",
                                     "physics.v0=2.4"], obs="cells")
    # The dense cases keep the start they were defined with: discs of area 0.9
    # of the box cut back to their Voronoi cells (init.packing_target = discs).
    c["dense_16"] = dict(params=["domain.lx=40", "domain.ly=40", "numerics.patch_size=112", "init.n_cells=16",
                                 "init.relax_time=0", "random.D_r=0", "run.t_end=1", "output.dt=0.1",
                                 "physics.v0=2.4", "run.seed=3", "init.packing_target=\"discs\""], obs="cells")
    c["dense_16_v3.6"] = dict(params=["domain.lx=40", "domain.ly=40", "numerics.patch_size=112", "init.n_cells=16",
                                      "init.relax_time=0", "random.D_r=0", "run.t_end=1", "output.dt=0.1",
                                      "physics.v0=3.6", "run.seed=3", "init.packing_target=\"discs\""], obs="cells")
    one = os.path.join(workdir, "one.csv")
    cells_csv(one, [(12, 12, 3.0, 0.0)])
    single = ["domain.lx=24", "domain.ly=24", "numerics.patch_size=80", "init.n_cells=1", "init.method=\"file\"",
              f"init.file=\"{one}\"", "init.shape=\"disc\"", "init.relax_time=0", "run.t_end=2", "output.dt=0.1"]
    c["polar_cell"] = dict(params=single + ["model.name=\"polar\"", "physics.v0=2.4", "polar.init_magnitude=1"],
                           obs="cells")
    c["nematic_cell"] = dict(params=single + ["model.name=\"nematic\"", "physics.v0=24", "nematic.init_magnitude=1"],
                             obs="cells")
    dense = ["domain.lx=40", "domain.ly=40", "numerics.patch_size=112", "init.n_cells=16", "init.relax_time=0",
             "init.packing_target=\"discs\"", "run.t_end=1", "output.dt=0.1", "run.seed=3"]
    # The other models' monolayers at the paper's high activity.
    # (elongation at v0 = 1, t = 0.5: at its high activity 3.0 the fixed step 0.0025 of the
    # reference does not converge; its cells are driven at up to 50 length units per time)
    c["elongation_16"] = dict(params=dense[:-3] + ["run.t_end=0.5", "output.dt=0.05", "run.seed=3",
                                                   "physics.v0=1.0", "model.name=\"elongation\""], obs="cells")
    c["polar_16"] = dict(params=dense + ["physics.v0=3.6", "model.name=\"polar\"", "polar.init_magnitude=1"],
                         obs="cells")
    c["nematic_16"] = dict(params=dense + ["physics.v0=30", "model.name=\"nematic\"", "nematic.init_magnitude=1"],
                           obs="cells")
    wall = os.path.join(workdir, "wall.csv")
    cells_csv(wall, [(10, 10, 2.8, 0.0)])
    c["circle_wall"] = dict(params=["domain.lx=20", "domain.ly=20", "numerics.patch_size=80", "init.n_cells=1",
                                    "init.method=\"file\"", f"init.file=\"{wall}\"", "init.shape=\"disc\"",
                                    "init.relax_time=0", "random.D_r=0", "run.t_end=3", "output.dt=0.1",
                                    "physics.v0=2.4", "domain.confinement=\"circle\"", "confinement.radius=8"],
                        obs="cells")
    # The time integration is measured on the conserved model as written (no area
    # term), so that the references stay valid whatever the model's defaults.
    for case in c.values():
        case["params"] = case["params"] + ["physics.Ar=0"]
    return c


# Runs compared on every case: name -> extra parameters.
RUNS = {
    "ref": ["numerics.scheme=\"implicit\"", "numerics.adaptive=false", "numerics.tau=0.0025",
            "numerics.iteration_tol=1e-9", "numerics.max_iterations=400"],
    "ref/2": ["numerics.scheme=\"implicit\"", "numerics.adaptive=false", "numerics.tau=0.00125",
              "numerics.iteration_tol=1e-9", "numerics.max_iterations=400"],
    "implicit default": ["numerics.scheme=\"implicit\""],
    "implicit fft": ["numerics.scheme=\"implicit\"", "numerics.preconditioner=\"fft\""],
    "error_tol 0.3": ["numerics.scheme=\"implicit\"", "numerics.error_tol=0.3"],
    "error_tol 0.03": ["numerics.scheme=\"implicit\"", "numerics.error_tol=0.03"],
    "error_tol 0.01": ["numerics.scheme=\"implicit\"", "numerics.error_tol=0.01", "numerics.iteration_tol=1e-4"],
    "anderson cell": ["numerics.scheme=\"implicit\"", "numerics.anderson=\"cell\""],
    "stabilized 1e-3": ["numerics.scheme=\"stabilized\"", "numerics.tau=0.001"],
    "stabilized 1e-4": ["numerics.scheme=\"stabilized\"", "numerics.tau=0.0001"],
}


def observe(path, kind):
    f = h5py.File(path, "r")
    com = f["frames/com"][:]
    t = f["frames/time"][:]
    h = f["grid"].attrs["h"]
    n_cells, n_frames = f["cells"].attrs["n_cells"], len(t)
    if "phi" in f["frames"]:  # full level sets
        phi = f["frames/phi"]
        inside = lambda k, i: int((phi[k, i] > 0).sum())
    else:  # compact (docs/file-format.md): the box's int16 values, positive where phi is
        box, start, vals = f["frames/box"], f["frames/start"], f["frames/phi_values"]
        inside = lambda k, i: int((vals[start[k, i]:start[k, i] + box[k, i, 2] * box[k, i, 3]] > 0).sum())
    area = np.array([[inside(k, i) * h * h for i in range(n_cells)] for k in (0, n_frames - 1)])
    out = dict(t=t, com=com, area0=area[0], area1=area[1])
    if "solver" in f["frames"]:
        s = f["frames/solver"]
        out["steps"] = float(np.nansum(s["steps"][:]))
        out["rejected"] = float(np.nansum(s["rejected_steps"][:]))
        out["iterations"] = float(np.nansum(s["mean_iterations"][:] * (s["steps"][:] + s["rejected_steps"][:])))
    else:
        out["steps"] = float(f["frames/step"][-1])
        out["rejected"] = 0.0
        out["iterations"] = out["steps"]
    if kind == "pair":
        d = np.hypot(com[:, 0, 0] - com[:, 1, 0], com[:, 0, 1] - com[:, 1, 1])
        out["d_min"] = float(d.min())
    return out


def compare(ref, run, kind, radius):
    e = {}
    if kind == "pair":
        e["d_min"] = run["d_min"]
        e["err d_min %"] = 100 * abs(run["d_min"] - ref["d_min"]) / ref["d_min"]
    n = min(len(ref["t"]), len(run["t"]))
    dc = np.hypot(run["com"][:n, :, 0] - ref["com"][:n, :, 0], run["com"][:n, :, 1] - ref["com"][:n, :, 1])
    err = float(np.nanmax(dc))
    if kind == "pair":
        # The head-on pair is symmetric under the mirror x -> lx - x (cells
        # swapped). Once in contact it drifts sideways by about 0.07 in a
        # direction that round-off decides (the converged reference goes to -x,
        # some runs go to +x, the mirror image of the reference to 1e-3), so the
        # error is the smaller of the direct and the mirrored comparison.
        mx = PAIR_LX - ref["com"][:n, ::-1, 0]
        dm = np.hypot(run["com"][:n, :, 0] - mx, run["com"][:n, :, 1] - ref["com"][:n, ::-1, 1])
        err = min(err, float(np.nanmax(dm)))
    e["err centre / R %"] = 100 * err / radius
    e["err area %"] = 100 * float(np.max(np.abs(run["area1"] - ref["area1"]) / ref["area1"]))
    e["area change %"] = 100 * float(np.mean(run["area1"] / run["area0"] - 1))
    return e


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cellfield", default=os.path.join(os.path.dirname(__file__), "..", "build", "apps", "cellfield"))
    ap.add_argument("--cases", default="")
    ap.add_argument("--runs", default="")
    ap.add_argument("--out", default="accuracy-output")
    ap.add_argument("--json", default="")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--reuse", action="store_true",
                    help="reuse a reference run (ref, ref/2) whose folder holds a trajectory made with the same "
                         "parameters (a converged fixed step does not depend on the solver's other defaults; other "
                         "runs are always run again)")
    ap.add_argument("--run", action="append", default=[], metavar="NAME:KEY=V;KEY=V",
                    help="an extra run, e.g. 'depth 10:numerics.anderson_depth=10' (repeatable; run on every case, also when --runs names others)")
    a = ap.parse_args()
    for spec in a.run:
        name, _, kv = spec.partition(":")
        RUNS[name] = [x for x in kv.split(";") if x]
    os.makedirs(a.out, exist_ok=True)
    allc = cases(os.path.abspath(a.out))
    names = a.cases.split(",") if a.cases else list(allc)
    runs = a.runs.split(",") if a.runs else list(RUNS)
    runs += [spec.partition(":")[0] for spec in a.run if spec.partition(":")[0] not in runs]  # --run always runs
    if "ref" not in runs:
        runs = ["ref"] + runs
    results = {}
    for cname in names:
        case = allc[cname]
        obs = {}
        print(f"\n## {cname}", flush=True)
        print(f"{'run':<18} {'steps':>6} {'rej':>4} {'it/step':>7} {'solves/time':>11} {'wall s':>7}  errors")
        for rname in runs:
            out = os.path.join(a.out, cname.replace(".", "_"), rname.replace(" ", "_").replace("/", "_"))
            params = case["params"] + RUNS[rname]
            # Full level sets: the compact form quantises phi, and values within half
            # a quantum of 0 (points of a disc start exactly on its circle) lose their
            # sign, which moved the start's area by 0.4 % in the polar case.
            cmd = [a.cellfield, "run", "--out", out, "--force", "-q", "-j", str(a.threads),
                   "--set", "output.level_sets=\"full\""]
            for p in params:
                cmd += ["--set", p]
            stamp = os.path.join(out, "accuracy-params.json")
            traj = os.path.join(out, "trajectory.h5")
            reused = False
            if a.reuse and rname.startswith("ref") and os.path.exists(traj) and os.path.exists(stamp):
                with open(stamp) as f:
                    st = json.load(f)
                reused = st.get("params") == params
            if reused:
                wall = st.get("wall", float("nan"))
                r = subprocess.CompletedProcess(cmd, 0, "", "")
            else:
                t0 = time.time()
                r = subprocess.run(cmd, capture_output=True, text=True)
                wall = time.time() - t0
                if r.returncode == 0:
                    with open(stamp, "w") as f:
                        json.dump({"params": params, "wall": wall}, f)
            if r.returncode != 0:
                msg = (r.stderr.strip().splitlines() or ["?"])[-1]
                print(f"{rname:<18} failed: {msg}")
                results.setdefault(cname, {})[rname] = dict(failed=msg)
                continue
            o = observe(os.path.join(out, "trajectory.h5"), case["obs"])
            o["wall"] = wall
            obs[rname] = o
            t_end = float(o["t"][-1])
            n_cells = o["com"].shape[1]
            its = o["iterations"]
            e = compare(obs["ref"], o, case["obs"], math.sqrt(np.mean(o["area0"]) / PI)) if "ref" in obs else {}
            row = {"steps": o["steps"], "rejected": o["rejected"], "iterations_per_step": its / max(o["steps"], 1),
                   "solves_per_time": its / t_end, "wall_s": wall, **e}
            results.setdefault(cname, {})[rname] = row
            es = "  ".join(f"{k} {v:.4g}" for k, v in e.items())
            print(f"{rname:<18} {o['steps']:>6.0f} {o['rejected']:>4.0f} {its / max(o['steps'], 1):>7.2f} "
                  f"{its / t_end:>11.0f} {wall:>7.1f}  {es}", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
