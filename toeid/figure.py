"""One figure helper for every plot module: matplotlib's object API, no pyplot state.

:class:`Figure` makes a grid of axes, draws long lines decimated to the figure's pixel
width (each pixel column keeps the first, smallest, largest and last sample, so peaks
survive), lays the axes out once and writes a PNG through the Agg canvas. Nothing is
registered with pyplot, so figures are freed with their object and no GUI backend is
ever touched.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.lines import Line2D

__all__ = ["DPI", "MAX_TICKS", "PNG_COMPRESSION", "Figure", "decimate"]

#: Resolution of every PNG [dots per inch].
DPI = 110
#: Most major ticks on an x axis (one fewer on a y axis).
MAX_TICKS = 5
#: zlib level of the PNG encoder (0–9).
PNG_COMPRESSION = 3
_Z_RLE = 3  # zlib.Z_RLE, the deflate strategy for long runs of one value


def decimate(x: ArrayLike, y: ArrayLike, columns: int) -> tuple[NDArray[Any], NDArray[Any]]:
    """Reduce a line to at most four points per pixel column, keeping its extremes.

    Args:
        x: (N,) increasing abscissae.
        y: (N,) values (NaN allowed).
        columns: Pixel columns the line spans.

    Returns:
        The kept (x, y), in order; the input itself when it is already short.
    """
    xs, ys = np.asarray(x), np.asarray(y)
    n = len(xs)
    if n <= 4 * max(columns, 1) or ys.ndim != 1 or xs.dtype.kind not in "fiu":
        return xs, ys
    edges = np.linspace(0, n, columns + 1).astype(int)
    starts, stops = edges[:-1], edges[1:] - 1
    keep = [starts, stops]
    finite = np.where(np.isfinite(ys), ys, np.nan)
    if np.isfinite(finite).any():
        filled_lo = np.where(np.isfinite(finite), finite, np.inf)
        filled_hi = np.where(np.isfinite(finite), finite, -np.inf)
        keep.append(starts + _argreduce(filled_lo, edges, lowest=True))
        keep.append(starts + _argreduce(filled_hi, edges, lowest=False))
    idx = np.unique(np.concatenate(keep))
    # a NaN gap must stay a gap: keep every non-finite sample
    idx = np.union1d(idx, np.flatnonzero(~np.isfinite(ys)))
    return xs[idx], ys[idx]


def _argreduce(values: NDArray[Any], edges: NDArray[Any], lowest: bool) -> NDArray[np.intp]:
    """Per bin [edges[k], edges[k+1]), the offset of its smallest (or largest) value."""
    width = int(np.diff(edges).max())
    rows = edges[:-1, None] + np.arange(width)[None, :]
    valid = rows < edges[1:, None]
    fill = np.inf if lowest else -np.inf
    block = np.where(valid, values[np.minimum(rows, len(values) - 1)], fill)
    return np.asarray(np.argmin(block, axis=1) if lowest else np.argmax(block, axis=1))


class Figure:
    """A figure with a grid of axes.

    Args:
        width: Width [in].
        height: Height [in].
        rows: Rows of axes.
        cols: Columns of axes.
        sharex: Share the x axis between all axes.
        dpi: Resolution of the written PNG.
        margins: Subplot parameters (``left``, ``right``, ``bottom``, ``top`` as figure
            fractions, ``hspace``, ``wspace``); ``None`` lays the axes out from their
            labels (matplotlib's tight layout, which costs a second pass over the ticks).
    """

    def __init__(
        self,
        width: float,
        height: float,
        *,
        rows: int = 1,
        cols: int = 1,
        sharex: bool = False,
        dpi: int = DPI,
        margins: dict[str, float] | None = None,
    ) -> None:
        from matplotlib.figure import Figure as MplFigure

        self.figure = MplFigure(figsize=(width, height), dpi=dpi)
        self.dpi = dpi
        self.margins = margins
        if margins is not None:
            self.figure.subplots_adjust(**margins)
        self.axes: NDArray[Any] = np.asarray(
            self.figure.subplots(rows, cols, sharex=sharex, squeeze=False)
        )
        from matplotlib.ticker import MaxNLocator

        # Every tick is a handful of artists (two marks, a label, a grid line) that
        # matplotlib builds and draws in Python: at most ~5 per axis keeps a 12-axes
        # figure from spending most of its time on ticks.
        for ax in self.axes.flat:
            ax.xaxis.set_major_locator(MaxNLocator(nbins=MAX_TICKS))
            ax.yaxis.set_major_locator(MaxNLocator(nbins=MAX_TICKS - 1))

    def make_ticks(self, count: int) -> None:
        """Create ``count`` tick artists per axis now rather than in the first draw.

        matplotlib builds a tick's marks, label and grid line by copying its first
        tick's properties, about a third of a first draw; a figure laid out ahead of
        its data (while the data is computed) can pay for that ahead too. Ticks beyond
        the ones the data needs are left undrawn.

        Args:
            count: Ticks per axis (:data:`MAX_TICKS` bins need up to ``MAX_TICKS + 3``).
        """
        for ax in self.axes.flat:
            ax.xaxis.get_major_ticks(count)
            ax.yaxis.get_major_ticks(count)

    def ax(self, row: int = 0, col: int = 0) -> Axes:
        """The axes at (row, col)."""
        ax: Axes = self.axes[row, col]
        return ax

    def line(self, ax: Axes, x: ArrayLike, y: ArrayLike, *args: Any, **kwargs: Any) -> Line2D:
        """``ax.plot(x, y, …)`` with the line decimated to the axes' pixel width."""
        columns = int(self.figure.get_figwidth() * self.dpi / self.axes.shape[1])
        xs, ys = decimate(x, y, columns)
        lines: list[Line2D] = ax.plot(xs, ys, *args, **kwargs)
        return lines[0]

    def png(self) -> bytes:
        """Lay the axes out and render the PNG."""
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from PIL import Image

        # the Agg canvas (no pyplot, no GUI backend); its methods carry no type hints
        canvas: Any = FigureCanvasAgg(self.figure)
        if self.margins is None:
            self.figure.tight_layout()
        # What savefig(format="png") at the figure's own dpi draws, encoded here: an
        # opaque figure as RGB (a quarter less to filter and compress, same pixels).
        canvas.draw()
        rgba = np.asarray(canvas.buffer_rgba())
        image = Image.fromarray(rgba[..., :3] if (rgba[..., 3] == 255).all() else rgba)
        buf = io.BytesIO()
        # zlib level 3 and run-length matching: ~35 % less time than level 6, files no
        # larger (a plot is long runs of flat colour)
        image.save(buf, format="png", compress_level=PNG_COMPRESSION, compress_type=_Z_RLE)
        return buf.getvalue()

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the PNG to ``path`` (directly; use it inside an atomic output folder)."""
        dest = Path(path)
        dest.write_bytes(self.png())
        return dest
