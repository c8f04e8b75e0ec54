"""cellfield from Python: the analyses of ``cellfield analyze cells`` and
``cellfield analyze defects`` on NumPy label arrays (or any input the command
line reads), and the trajectory reader. See docs/python.md.

Tables have the command line's names and columns (``cells``, ``vertices``,
``defects``, ...): pandas DataFrames when pandas is importable, else dicts of
NumPy columns (``tables="dict"`` always gives dicts). Summaries are dicts with
the keys of summary.json (NaN where the file writes null).
"""
import numpy as _np

from . import _cellfield
from ._cellfield import Error, InputError, RuntimeFailure, Trajectory

__all__ = ["analyze_cells", "analyze_defects", "analyze_flow", "analyze_confinement", "find_defects", "track_defects", "Trajectory", "frame_fields",
           "Error", "InputError", "RuntimeFailure"]

_CELL_TABLES = ("cells", "vertices", "msd", "tracks", "contours")
_DEFECT_TABLES = ("defects", "tracks", "defect_steps", "defect_events", "director", "contours")


def _convert(result, names, tables):
    if tables not in ("auto", "pandas", "dict"):
        raise ValueError(f"tables={tables!r}: expected 'auto', 'pandas' or 'dict'")
    if tables == "dict":
        return result
    try:
        import pandas
    except ImportError:
        if tables == "pandas":
            raise
        return result
    for name in names:
        result[name] = pandas.DataFrame(result[name])
    return result


def analyze_cells(labels, *, tables="auto", **options):
    """Cell analysis of a label image (2-D array, row = y, column = x), a
    stack (3-D array, frame first) or a path the command line accepts.

    Keywords are the options of ``cellfield analyze cells`` (``--max-gap`` ->
    ``max_gap``, ...): pixel_size, frame_interval (numbers or strings with a
    unit such as "0.65um"), skeleton, max_pixels, every, max_gap,
    merge_length, min_contact, min_exposed, rim_cells, kgamma_variable,
    include_border, frame, snapshots.

    Returns a dict: "cells", "vertices", "msd", "tracks", "contours" (tables)
    and "summary" (dict).
    """
    return _convert(_cellfield.analyze_cells(labels, **options), _CELL_TABLES, tables)


def analyze_defects(labels, *, tables="auto", **options):
    """Nematic field, +-1/2 defects and their tracks, as ``cellfield analyze
    defects``. Keywords: the input ones of analyze_cells, and coarse_length,
    min_coverage, tensor, method, max_displacement, memory, pair_distance,
    figure_frame.

    With orientation="structure-tensor" the input is a grey-level image or
    movie (array or path) and the director is its structure tensor (sigma,
    gradient_sigma, min_weight); with orientation="angle-map" it is an image
    of angles (angle_unit "rad" or "deg" and angle_direction "ccw" or "cw"
    required; weight: an optional array or path of weights). See
    docs/image-orientation.md.

    Returns a dict: "defects", "tracks", "defect_steps", "defect_events",
    "director", "contours" (tables), "summary" (dict) and "warnings" (list of
    the messages the command line prints as warnings).
    """
    return _convert(_cellfield.analyze_defects(labels, **options), _DEFECT_TABLES, tables)


def analyze_flow(data, *, tables="auto", **options):
    """Velocity field, vorticity correlation and strain rate around +1/2
    defects, as ``cellfield analyze flow`` (inputs with velocities: a
    trajectory, or a label movie). Keywords: the input ones of analyze_cells,
    and spacing, dr, strain_box, strain_points, coarse_length.

    Returns a dict: "vorticity_correlation", "flow_frames", "strain_map"
    (tables), "strain" (the map as 2-D arrays [eta, xi] and its coordinates)
    and "summary"."""
    return _convert(_cellfield.analyze_flow(data, **options),
                    ("vorticity_correlation", "flow_frames", "strain_map"), tables)


def analyze_confinement(data, *, tables="auto", **options):
    """Radial kymograph of the velocity and the angular velocity of a
    confined monolayer, as ``cellfield analyze confinement``. Keywords: the
    input ones of analyze_cells, and center (an (x, y) pair, length units),
    dr, spacing.

    Returns a dict: "kymograph", "angular_velocity" (tables) and "summary"."""
    return _convert(_cellfield.analyze_confinement(data, **options),
                    ("kymograph", "angular_velocity"), tables)


def find_defects(s11, s12, *, tables="auto", **options):
    """+-1/2 defects of a nematic field of your own (for instance from an
    orientation analysis of an image): s11 = S cos(2 theta), s12 = S sin(2
    theta) on a grid, row = y, column = x, theta from +x toward +y. The
    detectors of ``cellfield analyze defects`` (docs/defects-and-flow.md).
    Keywords: h (grid spacing, length units), periodic, method ("degenerate"
    or "winding"), probe_radius (radius of the circle on which the axis is
    measured, default 2 h), valid (mask: defects only in plaquettes whose
    corners are valid).

    Returns a table: x, y (length units), charge, axis (radians), delta,
    ix, iy (lower-left corner of the plaquette)."""
    t = _cellfield.find_defects(s11, s12, **options)
    return _convert({"defects": t}, ("defects",), tables)["defects"]


def track_defects(defects, *, tables="auto", **options):
    """Tracks of defects detected by you (for instance find_defects on each
    frame of your own field): the tracker of ``cellfield analyze defects``
    (docs/defects-and-flow.md, "Tracking"), each charge separately.

    ``defects``: a table (DataFrame or dict of columns) with columns frame
    (integer index, 0 = first frame), x, y (length units), charge (+-0.5;
    +-1 are tracked too) and optionally axis (radians, as find_defects
    reports it; needed for motion_angle).
    Keywords: max_displacement (required: the longest link, length units),
    memory (default 3), pair_distance (default 2 max_displacement), times
    (one per frame) or frame_interval (default 1), n_frames (default: the
    last frame + 1), periodic with shape=(rows, columns) and h for
    minimum-image displacements on a periodic grid.

    Returns a dict: "defects" (the detections with their track), "tracks",
    "defect_steps", "defect_events" (the command line's columns) and
    "summary" (n_tracks, n_creations, mean speeds, ...)."""
    cols = {c: _np.asarray(defects[c]) for c in ("frame", "x", "y", "charge")}
    axis = _np.asarray(defects["axis"]) if "axis" in defects else None
    res = _cellfield.track_defects(cols["frame"], cols["x"], cols["y"], cols["charge"],
                                   axis=axis, **options)
    return _convert(res, ("defects", "tracks", "defect_steps", "defect_events"), tables)


def frame_fields(frame):
    """Full-grid arrays of a trajectory frame (a dict from Trajectory.read):
    ``phi_max`` (ny, nx), the largest phi of any cell at each point (-1 where
    no patch reaches), and ``labels`` (ny, nx), the label of that cell where
    phi_max > 0, else -1 (simulation cells are numbered from 0). Patches wrap on periodic grids; on bounded grids
    points outside the grid are dropped."""
    ny, nx = frame["ny"], frame["nx"]
    phi_max = _np.full((ny, nx), -1.0)
    labels = _np.full((ny, nx), -1, dtype=_np.int64)
    for cell in frame["cells"]:
        phi = cell["phi"]
        h, w = phi.shape
        ys = cell["oy"] + _np.arange(h)
        xs = cell["ox"] + _np.arange(w)
        if frame["periodic"]:
            ys, xs = ys % ny, xs % nx
            sub = phi
        else:
            ky = (ys >= 0) & (ys < ny)
            kx = (xs >= 0) & (xs < nx)
            ys, xs, sub = ys[ky], xs[kx], phi[_np.ix_(ky, kx)]
        cur = phi_max[_np.ix_(ys, xs)]
        better = sub > cur
        cur = _np.where(better, sub, cur)
        phi_max[_np.ix_(ys, xs)] = cur
        lab = labels[_np.ix_(ys, xs)]
        labels[_np.ix_(ys, xs)] = _np.where(better, cell["label"], lab)
    labels[phi_max <= 0] = -1
    return {"phi_max": phi_max, "labels": labels}
