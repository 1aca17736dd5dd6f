"""The shared Figure helper: decimated lines keep what the eye sees, PNGs without pyplot."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from toeid.figure import Figure, decimate


@given(
    y=arrays(np.float64, st.integers(1, 5000), elements=st.floats(-1e6, 1e6)),
    columns=st.integers(1, 400),
)
def test_decimated_line_keeps_the_ends_the_extremes_and_at_most_four_points_a_column(y, columns):
    x = np.arange(len(y), dtype=float)
    xs, ys = decimate(x, y, columns)
    assert len(xs) <= max(len(y), 4 * columns)
    assert xs[0] == x[0] and xs[-1] == x[-1]
    assert np.all(np.diff(xs) > 0)
    assert ys.max() == y.max() and ys.min() == y.min()
    np.testing.assert_array_equal(ys, y[xs.astype(int)])  # kept points are real samples
    # every pixel column keeps its own extremes, not just the global ones
    edges = np.linspace(0, len(y), columns + 1).astype(int)
    for lo, hi in itertools.pairwise(edges):
        if hi > lo and len(y) > 4 * columns:
            inside = (xs >= lo) & (xs < hi)
            assert ys[inside].max() == y[lo:hi].max()
            assert ys[inside].min() == y[lo:hi].min()


def test_gaps_stay_gaps_and_a_figure_renders_without_pyplot():
    import sys

    y = np.sin(np.linspace(0, 20, 9041))
    y[4000:4100] = np.nan
    xs, ys = decimate(np.arange(9041.0), y, 300)
    assert np.isnan(ys).sum() == 100 and len(xs) < 1300
    fig = Figure(4, 3, rows=2, sharex=True)
    fig.line(fig.ax(0, 0), np.arange(9041.0), y)
    fig.line(fig.ax(1, 0), np.arange(9041.0), -y)
    png = fig.png()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    pyplot = sys.modules.get("matplotlib.pyplot")
    assert pyplot is None or not pyplot.get_fignums()  # nothing registered with pyplot


def test_png_has_the_pixels_savefig_draws():
    import io

    from PIL import Image

    x = np.linspace(0.0, 9.0, 9041)
    fig = Figure(5, 3, rows=2, sharex=True, margins={"left": 0.15, "bottom": 0.15})
    fig.line(fig.ax(0, 0), x, np.sin(x), label="sin")
    fig.line(fig.ax(1, 0), x, np.cos(3 * x), "--", color="tab:red")
    fig.ax(0, 0).legend()
    fig.ax(0, 0).set_title("two lines")
    ours = np.asarray(Image.open(io.BytesIO(fig.png())))
    buf = io.BytesIO()
    fig.figure.savefig(buf, format="png", dpi=fig.dpi)
    theirs = np.asarray(Image.open(buf))
    assert ours.shape == (*theirs.shape[:2], 3)  # opaque: written as RGB
    assert (theirs[..., 3] == 255).all()
    np.testing.assert_array_equal(ours, theirs[..., :3])
