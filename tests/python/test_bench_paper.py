"""bench/paper.py on a tiny version of a preset: it runs, and its time-stepping
figures are those of the trajectory's /frames/solver records."""
import json
import os
import subprocess
import sys

import h5py
import numpy as np

EXE = os.environ.get("CELLFIELD_EXE", "cellfield")
SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "bench", "paper.py")


def test_paper_bench_of_a_small_run(tmp_path):
    out = tmp_path / "pb"
    small = ["domain.lx=30", "domain.ly=30", "init.n_cells=6", "init.relax_time=0.1"]
    cmd = [sys.executable, SCRIPT, "--presets", "random_periodic_medium", "--t-end", "0.6", "--skip", "0.2",
           "--threads", "1", "--out", str(out), "--cellfield", EXE]
    for kv in small:
        cmd += ["--set", kv]
    r = subprocess.run(cmd, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr + r.stdout
    with open(out / "paper_bench.json") as f:
        run = json.load(f)["runs"][0]
    assert run["preset"] == "random_periodic_medium" and run["overrides"] == small
    with h5py.File(out / "random_periodic_medium" / "trajectory.h5", "r") as f:
        t = np.asarray(f["frames/time"])
        steps = np.asarray(f["frames/solver/steps"])
        rejected = np.asarray(f["frames/solver/rejected_steps"])
        assert f["cells"].attrs["n_cells"] == 6
    sel = t > 0.2 + 1e-9
    assert t[-1] == 0.6 and sel.sum() >= 1
    assert run["steps"] == int(steps[sel].sum()) > 0
    assert run["rejected"] == int(rejected[sel].sum())
    assert 0 < run["mean_tau"] <= 0.05 and run["iterations_per_step"] >= run["iterations_per_try"] >= 1
    assert "| random_periodic_medium |" in (out / "paper_bench.md").read_text()


def test_paper_bench_refuses_bad_arguments(tmp_path):
    r = subprocess.run([sys.executable, SCRIPT, "--t-end", "1", "--skip", "2", "--out", str(tmp_path),
                        "--cellfield", EXE], capture_output=True, text=True)
    assert r.returncode != 0 and "--t-end (1) must exceed --skip (2)" in r.stderr
    r = subprocess.run([sys.executable, SCRIPT, "--presets", "random_periodic_medium,no_such_preset", "--out",
                        str(tmp_path), "--cellfield", EXE], capture_output=True, text=True)
    assert r.returncode != 0 and "no preset no_such_preset" in r.stderr
    assert not (tmp_path / "random_periodic_medium").exists()  # nothing was run
