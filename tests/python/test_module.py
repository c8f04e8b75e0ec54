"""The Python module against the command line on the same inputs: every table
and summary of `cellfield analyze cells` / `analyze defects` must come back
identical (CSV values parsed back are the doubles written, shortest round-trip;
no tolerance), and errors must carry the command line's message.

Run by ctest (tests/python.cmake) with PYTHONPATH=<build>/python and
CELLFIELD_EXE=<the cellfield executable>."""
import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import cellfield

EXE = os.environ.get("CELLFIELD_EXE", "cellfield")


def voronoi_labels(nx, ny, n, seed, shift=(0.0, 0.0)):
    """Labels 1..n of the nearest of n random seeds (x = column, y = row),
    with 0 on the pixels whose two nearest seeds are within 1 pixel of
    equidistant (1-2 pixel membranes, as a segmentation leaves)."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform([0, 0], [nx, ny], size=(n, 2)) + np.asarray(shift)
    y, x = np.mgrid[0:ny, 0:nx]
    d = np.hypot(x[..., None] - pts[:, 0], y[..., None] - pts[:, 1])
    order = np.argsort(d, axis=-1)
    d_sorted = np.take_along_axis(d, order[..., :2], axis=-1)
    labels = (order[..., 0] + 1).astype(np.uint16)
    labels[d_sorted[..., 1] - d_sorted[..., 0] < 1.0] = 0
    return labels


def run_cli(*args, expect=0):
    r = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == expect, r.stderr
    return r


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {c: [r[i] for r in body] for i, c in enumerate(header)}


def same_value(text, value):
    """A CSV cell and the module's value: integers exactly, doubles exactly
    (the CSV holds the shortest representation that round-trips), NaN as nan."""
    if isinstance(value, str):
        return text == value
    if isinstance(value, (int, np.integer)):
        return text == str(int(value))
    if math.isnan(value):
        return text == "nan"
    return float(text) == float(value)


def assert_table_equal(csv_path, table, min_rows=1):
    ref = read_csv(csv_path)
    assert list(ref) == list(table), f"{csv_path}: columns differ"
    n = len(next(iter(ref.values()))) if ref else 0
    assert n >= min_rows, f"{csv_path}: only {n} rows, the comparison would be empty"
    for col, texts in ref.items():
        values = table[col]
        assert len(values) == len(texts), f"{csv_path}:{col}: {len(values)} rows, CLI {len(texts)}"
        bad = [i for i, (t, v) in enumerate(zip(texts, values)) if not same_value(t, v)]
        assert not bad, f"{csv_path}:{col}: row {bad[0]}: CLI {texts[bad[0]]}, module {values[bad[0]]}"


def assert_tables_equal(folder, res, min_rows):
    """Each table NAME of the module's result against folder/NAME.csv, in the
    order of min_rows ({NAME: fewest rows the comparison needs})."""
    for name, rows in min_rows.items():
        assert_table_equal(folder / f"{name}.csv", res[name], min_rows=rows)


def assert_summary_equal(path, summary, array_input=True):
    """summary.json against the module's summary, key by key. From an array
    the "input" key describes the array, not the file: it is not compared."""
    with open(path) as f:
        ref = json.load(f)
    assert ref.keys() == summary.keys()
    for k in ref:
        if k == "input" and array_input:
            assert summary[k].startswith("NumPy label array")
            continue
        assert same_json(ref[k], summary[k]), f"{path}: {k}: CLI {ref[k]}, module {summary[k]}"


def same_json(a, b):
    """summary.json (NaN written as null) against the module's summary."""
    if a is None:
        return b is None or (isinstance(b, float) and math.isnan(b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same_json(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(map(same_json, a, b))
    if isinstance(a, float) or isinstance(b, float):
        return float(a) == float(b)
    return a == b


@pytest.fixture(scope="module")
def image(tmp_path_factory):
    d = tmp_path_factory.mktemp("image")
    labels = voronoi_labels(90, 70, 40, seed=3)
    path = d / "labels.npy"
    np.save(path, labels)
    return labels, path


@pytest.fixture(scope="module")
def stack(tmp_path_factory):
    d = tmp_path_factory.mktemp("stack")
    # The same seeds drifting by 0.7 pixel per frame: tracks and MSD.
    labels = np.stack([voronoi_labels(90, 70, 40, seed=5, shift=(0.7 * k, 0.3 * k)) for k in range(4)])
    path = d / "stack.npy"
    np.save(path, labels)
    return labels, path


def test_cells_of_an_image_match_the_cli(image, tmp_path):
    labels, path = image
    run_cli("analyze", "cells", path, "--out", tmp_path, "--no-figures", "-q",
            "--pixel-size", "0.5um", "--frame-interval", "10min")
    res = cellfield.analyze_cells(labels, pixel_size="0.5um", frame_interval="10min", tables="dict")
    assert_tables_equal(tmp_path, res, {"cells": 30, "vertices": 30, "contours": 100})
    assert_summary_equal(tmp_path / "summary.json", res["summary"])
    assert res["summary"]["units"] == {"length": "um", "time": "min"}
    # Integer columns come back as integers, numbers as float64.
    assert res["cells"]["label"].dtype == np.int64
    assert res["cells"]["area"].dtype == np.float64
    # The array is read in place whatever its layout: a Fortran-order int32
    # copy gives the same table.
    res2 = cellfield.analyze_cells(np.asfortranarray(labels.astype(np.int32)),
                                   pixel_size=0.5, frame_interval="10min", tables="dict")
    for col, v in res["cells"].items():
        np.testing.assert_array_equal(v, res2["cells"][col])


def test_cells_of_a_stack_match_the_cli_with_options(stack, tmp_path):
    labels, path = stack
    run_cli("analyze", "cells", path, "--out", tmp_path, "--no-figures", "-q",
            "--max-gap", "3", "--min-contact", "2", "--include-border", "--kgamma-variable", "atia",
            "--frame", "1", "--snapshots", "0,2")
    res = cellfield.analyze_cells(labels, max_gap=3, min_contact=2, include_border=True,
                                  kgamma_variable="atia", frame=1, snapshots=[0, 2], tables="dict")
    assert_tables_equal(tmp_path, res, {"cells": 120, "vertices": 100, "tracks": 30, "msd": 3, "contours": 300,
                                        "frames": 4})
    assert_summary_equal(tmp_path / "summary.json", res["summary"])
    assert res["summary"]["n_frames"] == 4
    # A path goes through the command line's own input code.
    res_path = cellfield.analyze_cells(path, max_gap=3, min_contact=2, include_border=True,
                                       kgamma_variable="atia", frame=1, snapshots=[0, 2], tables="dict")
    for col, v in res["cells"].items():
        np.testing.assert_array_equal(v, res_path["cells"][col])
    assert_summary_equal(tmp_path / "summary.json", res_path["summary"], array_input=False)


def test_every_matches_the_cli(stack, tmp_path):
    labels, path = stack
    run_cli("analyze", "cells", path, "--out", tmp_path, "--no-figures", "-q", "--every", "2")
    res = cellfield.analyze_cells(labels, every=2, tables="dict")
    assert_tables_equal(tmp_path, res, {"cells": 60, "tracks": 30})
    assert_summary_equal(tmp_path / "summary.json", res["summary"])


def test_frame_selection_matches_the_cli(stack, tmp_path):
    labels, path = stack
    run_cli("analyze", "cells", path, "--out", tmp_path, "--no-figures", "-q", "--first-frame", "1",
            "--last-frame", "3", "--every", "2")
    res = cellfield.analyze_cells(labels, first_frame=1, last_frame=3, every=2, tables="dict")
    assert_tables_equal(tmp_path, res, {"cells": 60, "tracks": 30})
    assert_summary_equal(tmp_path / "summary.json", res["summary"])
    assert res["summary"]["frames_selected"] == {"first": 1, "last": 3, "every": 2}
    with pytest.raises(cellfield.Error, match="--first-frame 9: labels has 4 frames"):
        cellfield.analyze_cells(labels, first_frame=9)


def test_defects_match_the_cli(stack, tmp_path):
    labels, path = stack
    run_cli("analyze", "defects", path, "--out", tmp_path, "--no-figures", "-q",
            "--coarse-length", "8", "--memory", "1")
    res = cellfield.analyze_defects(labels, coarse_length=8, memory=1, tables="dict")
    assert_tables_equal(tmp_path, res, {"defects": 1, "tracks": 1, "director": 20, "contours": 100,
                                        "defect_steps": 0, "defect_events": 0})
    assert_summary_equal(tmp_path / "summary.json", res["summary"])
    assert res["summary"]["n_frames"] == 4


def cli_error(*args, expect):
    r = run_cli(*args, expect=expect)
    prefix = "cellfield: error: "
    line = r.stderr.strip().splitlines()[-1]
    assert line.startswith(prefix), r.stderr
    return line[len(prefix):]


def assert_cli_message(cli_args, expect, exc, call):
    """call() raises exc with the message of the command line's error on
    cli_args (exit code `expect`); returns the exception."""
    msg = cli_error(*cli_args, expect=expect)
    with pytest.raises(exc) as e:
        call()
    assert str(e.value) == msg
    return e.value


def test_input_error_has_the_cli_message(tmp_path):
    one = np.zeros((32, 32), np.uint8)
    one[5:15, 5:15] = 7  # a single cell
    path = tmp_path / "one.npy"
    np.save(path, one)
    err = assert_cli_message(("analyze", "cells", path, "--out", tmp_path / "o", "-q", "--no-figures"), 3,
                             cellfield.InputError, lambda: cellfield.analyze_cells(path))
    assert err.exit_code == 3
    assert isinstance(err, cellfield.Error)


def test_intensity_image_is_refused_with_the_cli_wording(tmp_path):
    img = np.full((32, 32), 0.5)
    path = tmp_path / "grey.npy"
    np.save(path, img)
    assert_cli_message(("analyze", "cells", path, "--out", tmp_path / "o", "-q", "--no-figures"), 3,
                       cellfield.InputError, lambda: cellfield.analyze_cells(path))
    # From an array: the same check and wording, the array named "labels".
    with pytest.raises(cellfield.InputError, match=r"^labels: pixel value 0.5 is not a label"):
        cellfield.analyze_cells(img)


def test_usage_error_has_the_cli_message(image, tmp_path):
    labels, path = image
    err = assert_cli_message(("analyze", "cells", path, "--out", tmp_path / "o", "--pixel-size", "3parsec"), 2,
                             cellfield.Error, lambda: cellfield.analyze_cells(labels, pixel_size="3parsec"))
    assert err.exit_code == 2
    with pytest.raises(cellfield.InputError, match="expected a 2-D"):
        cellfield.analyze_cells(np.zeros(5, np.uint8))
    # A float width other than 4 or 8 bytes is refused, not read past its end.
    labels16 = labels.astype(np.float16)
    with pytest.raises(cellfield.InputError, match=r"^labels: dtype float16 is not read"):
        cellfield.analyze_cells(labels16)
    # The same labels as float64 give the same cells.
    np.testing.assert_array_equal(cellfield.analyze_cells(labels.astype(np.float64))["cells"]["area"],
                                  cellfield.analyze_cells(labels)["cells"]["area"])


def run_small(out, *extra):
    # 4 cells in a 16 x 16 box, 3 frames: a few seconds.
    run_cli("run", "--set", "domain.lx=16", "--set", "domain.ly=16", "--set", "numerics.h=0.4",
            "--set", "physics.eps=0.4", "--set", "numerics.patch_size=32", "--set", "init.n_cells=4",
            "--set", "init.packing=0.7", "--set", "run.t_end=0.2", "--set", "output.dt=0.1",
            "--set", "init.relax_time=0", *extra, "--out", out)
    return out / "trajectory.h5"


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory):
    return run_small(tmp_path_factory.mktemp("run"))  # compact level sets (the default)


def test_trajectory_reader_reads_both_storages(trajectory, tmp_path):
    # The same run stored with full level sets: the module hands out the same
    # L x L patches, within half a quantum (2^-15) inside the cells (phi > 0,
    # always in the stored box) and within output.level_set_tolerance = 0.01
    # (plus half a quantum) everywhere.
    full = cellfield.Trajectory(run_small(tmp_path / "full", "--set", 'output.level_sets="full"'))
    compact = cellfield.Trajectory(trajectory)
    assert len(full) == len(compact) == 3
    for k in range(3):
        for a, b in zip(compact.read(k)["cells"], full.read(k)["cells"]):
            assert a["phi"].shape == b["phi"].shape == (32, 32)
            d = np.abs(a["phi"].astype(float) - b["phi"])
            assert d.max() <= 0.01 + 2.0 ** -15 + 1e-7
            assert d[b["phi"] > 0].max() <= 2.0 ** -15 + 1e-7


def test_trajectory_reader(trajectory, tmp_path):
    traj = cellfield.Trajectory(trajectory)
    assert len(traj) == traj.n_frames == 3
    lay = traj.layout
    assert (lay["nx"], lay["ny"], lay["h"], lay["n_cells"]) == (40, 40, 0.4, 4)
    f = traj.read(-1)
    assert f["index"] == 2 and len(f["cells"]) == 4
    assert f["cells"][0]["phi"].shape == (32, 32)
    fields = cellfield.frame_fields(f)
    assert fields["labels"].shape == (40, 40)
    # Every cell owns some points, and only cells' labels appear.
    assert set(np.unique(fields["labels"])) == {-1} | {c["label"] for c in f["cells"]}
    assert np.all(fields["phi_max"][fields["labels"] >= 0] > 0)
    assert np.all(fields["phi_max"][fields["labels"] < 0] <= 0)
    with pytest.raises(IndexError):
        traj.read(3)
    # The module's cell analysis of the trajectory equals the command line's.
    run_cli("analyze", "cells", trajectory, "--out", tmp_path / "a", "-q", "--no-figures")
    res = cellfield.analyze_cells(trajectory, tables="dict")
    assert_table_equal(tmp_path / "a" / "cells.csv", res["cells"], min_rows=12)
    assert_summary_equal(tmp_path / "a" / "summary.json", res["summary"], array_input=False)


def test_flow_and_confinement_match_the_cli(trajectory, stack, tmp_path):
    run_cli("analyze", "flow", trajectory, "--out", tmp_path / "f", "-q", "--no-figures",
            "--strain-box", "6", "--strain-points", "8")
    res = cellfield.analyze_flow(trajectory, strain_box=6, strain_points=8, tables="dict")
    assert_tables_equal(tmp_path / "f", res, {"flow_frames": 2, "vorticity_correlation": 2, "strain_map": 64})
    assert_summary_equal(tmp_path / "f" / "summary.json", res["summary"], array_input=False)
    assert res["strain"]["E_xy"].shape == (8, 8)
    np.testing.assert_array_equal(res["strain"]["E_xy"].ravel(), res["strain_map"]["E_xy"])

    labels, path = stack
    run_cli("analyze", "confinement", path, "--out", tmp_path / "c", "-q", "--no-figures",
            "--center", "40,30")
    res = cellfield.analyze_confinement(labels, center=(40, 30), tables="dict")
    assert_tables_equal(tmp_path / "c", res, {"kymograph": 3, "angular_velocity": 3, "radial_profile": 3})
    assert_summary_equal(tmp_path / "c" / "summary.json", res["summary"])


def test_find_defects_on_a_given_field():
    # Director theta = +phi/2 around (20.3, 15.6) and -phi/2 around (9.4, 8.2)
    # (phi: polar angle about the core): found in the plaquettes of the cores.
    ny, nx = 40, 48
    y, x = np.mgrid[0:ny, 0:nx] * 0.5
    theta = 0.5 * np.arctan2(y - 15.6, x - 20.3) - 0.5 * np.arctan2(y - 8.2, x - 9.4)
    s11, s12 = np.cos(2 * theta), np.sin(2 * theta)
    for method in ("degenerate", "winding"):
        d = cellfield.find_defects(s11, s12, h=0.5, method=method, probe_radius=2.0, tables="dict")
        assert sorted(d["charge"]) == [-0.5, 0.5], method
        p = d["charge"] == 0.5
        m = ~p
        # The plaquette holding the core (h = 0.5).
        assert abs(d["x"][p][0] - 20.3) < 0.5 and abs(d["y"][p][0] - 15.6) < 0.5
        assert abs(d["x"][m][0] - 9.4) < 0.5 and abs(d["y"][m][0] - 8.2) < 0.5
    # Each alone, turned by alpha: theta = +-phi/2 + alpha gives f ~ e^{i(+-phi + 2 alpha)}:
    # +1/2 head axis 2 alpha + pi, -1/2 arm axis 2 alpha / 3 (mod 2 pi / 3).
    alpha = 0.4
    for charge, expected in ((0.5, 2 * alpha + np.pi - 2 * np.pi), (-0.5, 2 * alpha / 3)):
        th = charge * np.arctan2(y - 10.1, x - 12.3) + alpha
        d = cellfield.find_defects(np.cos(2 * th), np.sin(2 * th), h=0.5, probe_radius=2.0, tables="dict")
        assert list(d["charge"]) == [charge]
        # 1e-4 rad: the axis comes from bilinear samples on the probe circle.
        assert abs(d["axis"][0] - expected) < 1e-4, (charge, d["axis"][0], expected)
    # A mask without the +1/2's surroundings leaves the -1/2 only.
    valid = np.ones((ny, nx), bool)
    valid[25:38, 34:48] = False
    d = cellfield.find_defects(s11, s12, h=0.5, valid=valid, tables="dict")
    assert list(d["charge"]) == [-0.5]
    with pytest.raises(cellfield.InputError, match="same shape"):
        cellfield.find_defects(s11, s12[:-1])


# ---- director fields from images (docs/image-orientation.md) ---------------

def pair_theta(x, y, plus=(40.0, 48.0), minus=(90.0, 48.0)):
    """Director angle of a +1/2 at `plus` and a -1/2 at `minus` (pixels)."""
    return 0.5 * np.arctan2(y - plus[1], x - plus[0]) - 0.5 * np.arctan2(y - minus[1], x - minus[0])


def streaks(nx=130, ny=96, seed=4, half_length=6.0):
    """Line-integral convolution of white noise along pair_theta: streaks that
    follow the director (as tests/unit/defects_flow/image_synth.hpp)."""
    rng = np.random.default_rng(seed)
    noise = rng.uniform(size=(ny, nx))

    def sample(x, y):
        x = np.clip(x, 0, nx - 1.0)
        y = np.clip(y, 0, ny - 1.0)
        i = np.minimum(x.astype(int), nx - 2)
        j = np.minimum(y.astype(int), ny - 2)
        u, v = x - i, y - j
        return ((1 - v) * ((1 - u) * noise[j, i] + u * noise[j, i + 1])
                + v * ((1 - u) * noise[j + 1, i] + u * noise[j + 1, i + 1]))

    y0, x0 = np.mgrid[0:ny, 0:nx].astype(float)
    total, n = sample(x0, y0), 1
    for sign in (1, -1):
        x, y = x0.copy(), y0.copy()
        t = pair_theta(x0, y0)
        dx, dy = sign * np.cos(t), sign * np.sin(t)
        for _ in range(int(round(half_length / 0.5))):
            t = pair_theta(x, y)
            ex, ey = np.cos(t), np.sin(t)
            flip = ex * dx + ey * dy < 0
            ex[flip], ey[flip] = -ex[flip], -ey[flip]
            dx, dy = ex, ey
            x, y = x + 0.5 * dx, y + 0.5 * dy
            total, n = total + sample(x, y), n + 1
    return total / n


def assert_defects_match(tmp_path, res, array_input, min_defects=1):
    assert_tables_equal(tmp_path, res, {"defects": min_defects, "tracks": 0, "director": 20, "defect_steps": 0,
                                        "defect_events": 0, "contours": 0})
    with open(tmp_path / "summary.json") as f:
        ref = json.load(f)
    assert ref.keys() == res["summary"].keys()
    for k in ref:
        if k == "input" and array_input:
            assert res["summary"][k].startswith("NumPy ")
            continue
        assert same_json(ref[k], res["summary"][k]), f"{k}: CLI {ref[k]}, module {res['summary'][k]}"


def test_structure_tensor_defects_match_the_cli(tmp_path):
    img = np.stack([streaks(seed=4), streaks(seed=5)])
    path = tmp_path / "grey.npy"
    np.save(path, img.astype(np.float32))
    out = tmp_path / "cli"
    # sigma 6 pixels, gradient scale 1.5 pixels, in um.
    run_cli("analyze", "defects", path, "--orientation", "structure-tensor", "--sigma", "3",
            "--gradient-sigma", "0.75", "--pixel-size", "0.5um", "--out", out, "--no-figures", "-q")
    opts = dict(orientation="structure-tensor", sigma=3, gradient_sigma=0.75, pixel_size="0.5um",
                tables="dict")
    res = cellfield.analyze_defects(img.astype(np.float32), **opts)
    assert_defects_match(out, res, array_input=True, min_defects=2)
    assert res["summary"]["orientation"] == "structure-tensor"
    assert res["summary"]["units"]["length"] == "um"
    assert_defects_match(out, cellfield.analyze_defects(path, **opts), array_input=False, min_defects=2)
    # The constructed +1/2 (40, 48) and -1/2 (90, 48) pixels, at 0.5 um per pixel.
    d = res["defects"]
    for q, (px, py) in ((0.5, (40, 48)), (-0.5, (90, 48))):
        sel = d["charge"] == q
        assert sel.sum() == 2, d  # one per frame
        # Within sigma (6 pixels; measured up to 5.1 with these seeds).
        assert np.all(np.hypot(d["x"][sel] - 0.5 * px, d["y"][sel] - 0.5 * py) < 0.5 * 6), d


def test_angle_map_in_degrees_and_radians_and_the_cli(tmp_path):
    y, x = np.mgrid[0:96, 0:130].astype(float)
    rad = np.remainder(pair_theta(x, y) + np.pi / 2, np.pi) - np.pi / 2
    weight = 1.0 + 0.5 * np.cos(0.05 * x)
    common = dict(orientation="angle-map", sigma=3, angle_direction="cw", tables="dict")
    a = cellfield.analyze_defects(rad, angle_unit="rad", weight=weight, **common)
    b = cellfield.analyze_defects(np.degrees(rad), angle_unit="deg", weight=weight, **common)
    # OrientationJ's convention: counterclockwise on screen, i.e. the negated angles.
    c = cellfield.analyze_defects(-np.degrees(rad), angle_unit="deg", weight=weight,
                                  **{**common, "angle_direction": "ccw"})
    assert len(a["defects"]["x"]) == 2
    for other in (b, c):
        for col in ("x", "y", "charge", "axis"):
            np.testing.assert_allclose(other["defects"][col], a["defects"][col], rtol=0, atol=1e-9)
    np.save(tmp_path / "deg.npy", np.degrees(rad))
    np.save(tmp_path / "w.npy", weight)
    out = tmp_path / "cli"
    run_cli("analyze", "defects", tmp_path / "deg.npy", "--orientation", "angle-map", "--sigma", "3",
            "--angle-unit", "deg", "--angle-direction", "cw", "--weight", tmp_path / "w.npy",
            "--out", out, "--no-figures", "-q")
    assert_defects_match(out, cellfield.analyze_defects(tmp_path / "deg.npy", angle_unit="deg",
                                                        weight=tmp_path / "w.npy", **common),
                         array_input=False, min_defects=2)


def test_image_orientation_errors_have_the_cli_message(tmp_path):
    y, x = np.mgrid[0:40, 0:50].astype(float)
    path = tmp_path / "a.npy"
    np.save(path, 0.01 * x)
    assert_cli_message(("analyze", "defects", path, "--orientation", "angle-map", "--angle-unit", "rad",
                        "--out", tmp_path / "o", "-q", "--no-figures"), 2, cellfield.Error,
                       lambda: cellfield.analyze_defects(0.01 * x, orientation="angle-map", angle_unit="rad"))
    np.save(path, 1.5 * x)  # degrees read as radians
    assert_cli_message(("analyze", "defects", path, "--orientation", "angle-map", "--angle-unit", "rad",
                        "--angle-direction", "cw", "--out", tmp_path / "o", "-q", "--no-figures"), 3,
                       cellfield.InputError,
                       lambda: cellfield.analyze_defects(path, orientation="angle-map", angle_unit="rad",
                                                         angle_direction="cw"))
    with pytest.raises(cellfield.InputError, match=r"^angles: angle 7.5 at row 0, column 5 is outside"):
        cellfield.analyze_defects(1.5 * x, orientation="angle-map", angle_unit="rad", angle_direction="cw")
    with pytest.raises(cellfield.Error, match="coarse_length, min_coverage, tensor and skeleton apply"):
        cellfield.analyze_defects(x, orientation="structure-tensor", coarse_length=4)


def test_track_defects_of_given_detections_match_the_cli(stack, tmp_path):
    labels, path = stack
    run_cli("analyze", "defects", path, "--out", tmp_path, "--no-figures", "-q",
            "--coarse-length", "6", "--memory", "1", "--frame-interval", "0.5")
    ref = cellfield.analyze_defects(labels, coarse_length=6, memory=1, frame_interval=0.5,
                                    tables="dict")
    s = ref["summary"]
    det = {c: ref["defects"][c] for c in ("frame", "x", "y", "charge", "axis")}
    t = cellfield.track_defects(det, max_displacement=s["max_displacement"], memory=1,
                                pair_distance=s["pair_distance"], frame_interval=0.5,
                                n_frames=s["n_frames"], tables="dict")
    assert_tables_equal(tmp_path, t, {"defects": 2, "tracks": 1, "defect_steps": 1, "defect_events": 0})
    for k in ("n_tracks", "n_creations", "n_annihilations", "mean_speed_plus", "n_steps_plus"):
        assert same_json(s[k], t["summary"][k]), k
    # Rows in any order give the same tracks; a bad column is refused.
    rev = {c: v[::-1] for c, v in det.items()}
    t2 = cellfield.track_defects(rev, max_displacement=s["max_displacement"], memory=1,
                                 pair_distance=s["pair_distance"], frame_interval=0.5,
                                 n_frames=s["n_frames"], tables="dict")
    for name in ("defects", "tracks", "defect_steps", "defect_events"):
        for col in t[name]:
            np.testing.assert_array_equal(t2[name][col], t[name][col], err_msg=f"{name}.{col}")
    with pytest.raises(cellfield.InputError, match="charge 0.3"):
        cellfield.track_defects({"frame": [0], "x": [1.0], "y": [1.0], "charge": [0.3]},
                                max_displacement=2)
    # The statistics of persistent tracks: with a bound of 2 detections every
    # step counts; the module's analysis and its tracking agree at any bound.
    kw = dict(max_displacement=s["max_displacement"], memory=1, pair_distance=s["pair_distance"],
              frame_interval=0.5, n_frames=s["n_frames"])
    every = cellfield.track_defects(det, persistent_frames=2, **kw)["summary"]
    assert every["n_steps_plus_persistent"] == every["n_steps_plus"]
    assert same_json(every["head_first_fraction_plus_persistent"], every["head_first_fraction_plus"])
    for bound in (3, 4):  # (the stack has 4 frames)
        a = cellfield.analyze_defects(labels, coarse_length=6, memory=1, frame_interval=0.5,
                                      persistent_frames=bound)["summary"]
        b = cellfield.track_defects(det, persistent_frames=bound, **kw)["summary"]
        assert a["persistent_frames"] == bound
        for k in ("n_steps_plus_persistent", "mean_speed_plus_persistent",
                  "head_first_fraction_plus_persistent", "head_first_fraction_plus_persistent_ci"):
            assert np.array_equal(a[k], b[k], equal_nan=True), (bound, k)
        assert a["n_steps_plus_persistent"] <= a["n_steps_plus"]
    with pytest.raises(cellfield.Error, match="persistent_frames must be at least 2"):
        cellfield.track_defects(det, persistent_frames=1, **kw)


def run_paper_table(out, *args):
    """Runs scripts/paper_table.py into `out`; returns the finished process."""
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "paper_table.py")
    return subprocess.run([sys.executable, script, "--out", str(out), *args],
                          capture_output=True, text=True, env={**os.environ, "CELLFIELD": EXE})


def paper_table(out, *args):
    """Runs scripts/paper_table.py into `out`; returns its first run's record
    and that run's `analyze cells` summary."""
    r = run_paper_table(out, *args)
    assert r.returncode == 0, r.stderr + r.stdout
    with open(out / "paper_table.json") as f:
        run = json.load(f)["runs"][0]
    with open(out / run["label"] / "cells" / "summary.json") as f:
        cells = json.load(f)
    return run, cells


def test_paper_table_of_a_run(trajectory, tmp_path):
    # scripts/paper_table.py on the small run from t = 0.1: its covered and
    # overlap fractions, computed from the phase fields in numpy, equal the
    # cell analysis' own (C++) over the same frames; the table holds the
    # analysis' numbers and the random model's paper values.
    out = tmp_path / "table"
    run, cells = paper_table(out, f"small={trajectory}@0.1")
    assert run["model"] == "random" and not run["circle"]
    assert run["t_range"] == pytest.approx([0.1, 0.2])
    assert cells["n_frames"] == 2 and cells["frames_selected"]["first"] == 1
    assert run["covered_fraction"] == pytest.approx(cells["covered_fraction"], abs=1e-12)
    assert run["overlap_fraction_max"] == pytest.approx(cells["overlap_fraction_max"], abs=1e-12)
    assert run["mean_q"] == cells["mean_q"] and run["mu"] == cells["mu"]
    assert run["cells_in_pieces_fraction"] == cells["cells_in_pieces_fraction"]
    # every k-Gamma variable from the one cell analysis, the default one its k_gamma
    by = cells["k_gamma_by_variable"]
    assert run["k_gamma"][0] == cells["k_gamma"] == by["ar"]["k"]
    for key, var in (("k_gamma_atia", "atia"), ("k_gamma_eigen", "eigen"), ("k_gamma_shape", "shape")):
        assert run[key] == [by[var]["k"]] + by[var]["ci"], key
    with open(out / "small" / "defects" / "summary.json") as f:
        defects = json.load(f)
    for k in ("head_first_fraction_plus", "mean_speed_plus_persistent"):
        assert same_json(defects[k], run[k]), k
    table = (out / "paper_table.md").read_text()
    assert "| mean +1/2 speed (length/time) |" in table and "| 0.954 |" in table
    assert "| +1/2 head-first fraction, tracks of >= 10 frames [95 %] |" in table
    assert (out / "paper_table.png").stat().st_size > 10000


def test_paper_table_up_to_a_time(trajectory, tmp_path):
    # --to-time leaves the later frames out, in the analysis apps (their
    # --last-frame) and in the script's own figures from the phase fields.
    run, cells = paper_table(tmp_path / "table", "--to-time", "0.1", f"small={trajectory}")
    assert run["t_range"] == pytest.approx([0.0, 0.1])
    assert cells["n_frames"] == 2 and cells["frames_selected"]["last"] == 1
    assert run["covered_fraction"] == pytest.approx(cells["covered_fraction"], abs=1e-12)


def test_paper_table_refuses_a_window_that_ends_before_it_starts(trajectory, tmp_path):
    r = run_paper_table(tmp_path / "t", "--to-time", "0.1", f"small={trajectory}@0.15")
    assert r.returncode != 0 and "after --to-time" in r.stderr, r.stderr
    assert not (tmp_path / "t" / "paper_table.md").exists()


def test_tiling_keywords_match_the_cli(trajectory, tmp_path):
    # reach and max_void reach the analysis as --reach and --max-void do.
    run_cli("analyze", "cells", trajectory, "--out", tmp_path, "--no-figures", "-q", "--reach", "0.3",
            "--max-void", "0")
    res = cellfield.analyze_cells(trajectory, reach=0.3, max_void=0, tables="dict")
    assert_summary_equal(tmp_path / "summary.json", res["summary"], array_input=False)
    assert res["summary"]["reach"] == 0.3 and res["summary"]["max_void"] == 0
    with pytest.raises(cellfield.Error, match="max_void"):
        cellfield.analyze_cells(trajectory, max_void=-1)


def test_rosette_fractions_match_the_cli(trajectory, tmp_path):
    # rosette_fractions reaches the analysis as --rosette-fractions does.
    run_cli("analyze", "cells", trajectory, "--out", tmp_path, "--no-figures", "-q", "--rosette-fractions", "0.1,0.3")
    res = cellfield.analyze_cells(trajectory, rosette_fractions=[0.1, 0.3], tables="dict")
    assert_summary_equal(tmp_path / "summary.json", res["summary"], array_input=False)
    by = res["summary"]["rosette_ratio_by_merge_length"]
    assert [e["radius_fraction"] for e in by] == [0.1, 0.3]
    # A longer merge length joins junctions: never more vertices.
    assert by[1]["n_vertices"] <= by[0]["n_vertices"]
    with pytest.raises(cellfield.Error, match="rosette radius fraction"):
        cellfield.analyze_cells(trajectory, rosette_fractions=[0.1, 0])
