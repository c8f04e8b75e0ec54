"""The sweep phase diagram of scripts/cellfield_plot.py takes the solid /
liquid threshold from the runs' cells/summary.json (docs/sweeps.md), not a
number of its own: with a summary saying 0.01, a run of mu = 0.005 is solid."""
import csv
import json
import os

import pytest

pytest.importorskip("matplotlib")

from plot_script import load_script


def write_sweep(d, runs, thresholds):
    """A sweep folder: sweep.json, sweep.csv and runs/<name>/cells/summary.json."""
    cols = ["name", "physics.v0", "status", "t_end", "mu", "phase", "defect_density", "creation_rate"]
    with open(os.path.join(d, "sweep.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for name, v0, status, mu in runs:
            w.writerow([name, v0, status, 1.0, mu, "", "nan", "nan"])
    with open(os.path.join(d, "sweep.json"), "w") as f:
        json.dump({"axes": [{"key": "physics.v0", "unit": "length/time", "values": []}], "base": ""}, f)
    for (name, _, _, mu), t in zip(runs, thresholds):
        if t is None:
            continue
        os.makedirs(os.path.join(d, "runs", name, "cells"))
        with open(os.path.join(d, "runs", name, "cells", "summary.json"), "w") as f:
            json.dump({"mu": mu, "solid_threshold": t}, f)


def test_threshold_comes_from_the_summaries(tmp_path):
    mod = load_script()
    d = str(tmp_path)
    runs = [("v0=1", 1.0, "ok", 0.005), ("v0=2", 2.0, "defects_failed", 0.02), ("v0=3", 3.0, "run_failed", "nan")]
    write_sweep(d, runs, [0.01, 0.01, None])
    rows = mod.read_csv(os.path.join(d, "sweep.csv"))
    assert mod.sweep_solid_threshold(d, rows) == 0.01
    mod.plot_sweep(d, None)  # draws with it
    assert os.path.getsize(os.path.join(d, "phase_diagram.png")) > 1000


def test_no_summary_and_disagreeing_summaries(tmp_path):
    mod = load_script()
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    write_sweep(str(a), [("v0=1", 1.0, "run_failed", "nan")], [None])
    assert mod.sweep_solid_threshold(str(a), mod.read_csv(str(a / "sweep.csv"))) is None
    write_sweep(str(b), [("v0=1", 1.0, "ok", 0.005), ("v0=2", 2.0, "ok", 0.002)], [0.01, 0.001])
    with pytest.raises(ValueError, match="different solid thresholds"):
        mod.sweep_solid_threshold(str(b), mod.read_csv(str(b / "sweep.csv")))
