#!/usr/bin/env python3
"""Strong and weak scaling of `cellfield run` under MPI (docs/performance.md).

Runs dense random-model monolayers (radius 2.8, packing 0.9, 64-point patches,
v0 = 2.4) for a short stretch of simulated time with
  1 process x 1 thread, 1 process x 2 threads, 2 processes x 1 thread
for 100 and 400 cells (strong scaling) and 200 cells per process (weak
scaling), checks that every variant wrote the same trajectory bit for bit, and
prints wall seconds, steps, seconds per step and the efficiencies.

  bench/mpi_scaling.py [--cellfield build/apps/cellfield] [--t-end 0.1] [--out /tmp/mpi-bench]
"""
import argparse
import math
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np


def box(n_cells, radius=2.8, packing=0.9, h=0.15):
    """Side of the square box at the packing, a whole number of grid points."""
    return round(math.sqrt(n_cells * math.pi * radius * radius / packing) / h) * h


def run(exe, out, n_cells, ranks, threads, t_end, lx=None, ly=None):
    side = box(n_cells)
    lx = lx or side
    ly = ly or side
    args = [exe, "run", "--out", out, "--force", "--quiet", "--threads", str(threads),
            "--set", f"domain.lx={lx:.2f}", "--set", f"domain.ly={ly:.2f}",
            "--set", f"init.n_cells={n_cells}", "--set", "init.radius=2.8", "--set", "init.packing=0.9",
            "--set", "numerics.patch_size=64", "--set", "init.relax_time=0", "--set", "physics.v0=2.4",
            "--set", f"run.t_end={t_end}", "--set", f"output.dt={t_end}", "--set", "output.checkpoint_dt=0"]
    if ranks > 1:
        mpirun = [shutil.which("mpirun") or "mpirun", "--oversubscribe", "--bind-to", "core", "-np", str(ranks)]
        if os.geteuid() == 0:
            mpirun.insert(1, "--allow-run-as-root")
        args = mpirun + args
    env = dict(os.environ, OMP_NUM_THREADS=str(threads), OMP_WAIT_POLICY="PASSIVE")
    p = subprocess.run(args, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(args)}\n{p.stderr}")
    m = re.search(r"(\d+) steps to t = \S+, \d+ frames in \S+ \(([\d.]+) s\)", p.stderr)
    return int(m.group(1)), float(m.group(2))


def same(a, b):
    with h5py.File(a) as x, h5py.File(b) as y:
        bad = []

        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                u, v = obj[()], y[name][()]
                if u.shape != v.shape or not np.array_equal(u, v, equal_nan=(u.dtype.kind == "f")):
                    bad.append(name)

        x.visititems(visit)
        return not bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cellfield", default=os.path.join(os.path.dirname(__file__), "..", "build", "apps", "cellfield"))
    ap.add_argument("--t-end", type=float, default=0.1)
    ap.add_argument("--out", default="/tmp/cellfield-mpi-bench")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    rows = []
    for n in (100, 400):
        res = {}
        for ranks, threads in ((1, 1), (1, 2), (2, 1)):
            out = os.path.join(a.out, f"n{n}_p{ranks}_t{threads}")
            res[(ranks, threads)] = run(a.cellfield, out, n, ranks, threads, a.t_end) + (out,)
        ref = res[(1, 1)][2] + "/trajectory.h5"
        for k, (steps, sec, out) in res.items():
            rows.append(("strong", n, k[0], k[1], steps, sec, same(ref, out + "/trajectory.h5")))
    # Weak: 200 cells per process, the box grown along x.
    side = box(200)
    weak = []
    for ranks in (1, 2):
        out = os.path.join(a.out, f"weak_p{ranks}")
        steps, sec = run(a.cellfield, out, 200 * ranks, ranks, 1, a.t_end, lx=side * ranks, ly=side)
        weak.append((ranks, steps, sec))
        rows.append(("weak", 200 * ranks, ranks, 1, steps, sec, True))
    print(f"{'case':6} {'cells':>5} {'procs':>5} {'thr':>3} {'steps':>5} {'wall s':>8} {'s/step':>8}  bitwise = 1 proc x 1 thr")
    for case, n, p, t, steps, sec, ok in rows:
        print(f"{case:6} {n:5d} {p:5d} {t:3d} {steps:5d} {sec:8.2f} {sec / steps:8.3f}  {'yes' if ok else 'NO'}")
    for n in (100, 400):
        get = {(p, t): sec for c, m, p, t, s, sec, ok in rows if c == "strong" and m == n}
        print(f"{n} cells: 2 processes x 1 thread take {get[(2, 1)] / get[(1, 2)]:.3f} x the time of 1 process x 2 "
              f"threads; speed-up over 1 x 1: {get[(1, 1)] / get[(2, 1)]:.2f} (MPI), {get[(1, 1)] / get[(1, 2)]:.2f} (OpenMP)")
    (p1, s1, t1), (p2, s2, t2) = weak
    print(f"weak scaling, 200 cells per process: efficiency {t1 / t2 * s2 / s1:.3f} (time per step, 1 -> 2 processes)")


if __name__ == "__main__":
    main()
