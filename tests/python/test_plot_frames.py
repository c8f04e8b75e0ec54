"""scripts/cellfield_plot.py's frame and box bookkeeping: the phase-field
figure reads the trajectory frame that was analysed (--first-frame, --every),
and the cell map moves a periodic run's unwrapped contours into the box."""

import pytest

pytest.importorskip("matplotlib")

from plot_script import load_script


def test_analysed_frame_to_file_frame():
    mod = load_script()
    assert mod._file_frame({"path": "t.h5", "every": 2, "first": 3}, 4) == 11
    assert mod._file_frame({"path": "t.h5", "every": 1, "first": 20}, 30) == 50
    # summaries written before --first-frame existed
    assert mod._file_frame({"path": "t.h5", "every": 5}, 2) == 10


def square(x0, y0, side=2.0):
    return [(x0, y0), (x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side)]


def bounds(loop):
    xs, ys = [p[0] for p in loop], [p[1] for p in loop]
    return (min(xs), max(xs), min(ys), max(ys))


def test_unwrapped_loop_is_moved_into_the_box():
    mod = load_script()
    box = (10.0, 8.0)
    # Two periods to the left and one up: one copy, inside the box.
    out = mod._periodic_copies(square(-17.0, 10.0), box)
    assert [bounds(l) for l in out] == [pytest.approx((3.0, 5.0, 2.0, 4.0))]


def test_loop_across_an_edge_is_drawn_on_both_sides():
    mod = load_script()
    box = (10.0, 8.0)
    # Centroid at x = 10.5 (just outside): moved to -0.5, and its copy at 9.5
    # reaches into the box from the right.
    out = sorted(bounds(l) for l in mod._periodic_copies(square(9.5, 3.0), box))
    assert out == [pytest.approx((-0.5, 1.5, 3.0, 5.0)), pytest.approx((9.5, 11.5, 3.0, 5.0))]
    # Across a corner: four copies.
    assert len(mod._periodic_copies(square(9.0, 7.0), box)) == 4
