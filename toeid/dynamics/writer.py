"""The output folder of ``toeid predict``, written atomically.

- ``summary.yaml`` (schema ``toeid/prediction/1``);
- ``timeseries.csv`` (and ``timeseries_rigid.csv`` with the rigid comparison);
- ``joints.csv``: the analysed motion in the ``--trajectory`` format;
- ``sweep.csv`` with a sweep;
- plots: ``zmp.png`` (Fig. 11), ``torque_power.png`` (Fig. 13), ``energy.png`` (Fig. 14),
  ``sweep_stiffness.png`` / ``sweep_damping.png`` (Figs. 15–18).

The plots are drawn in a child process while the tables are written when a core is
idle (:func:`toeid.background.spare_core`), else after them; the child returns the
PNGs and this process writes them into the folder. Numbers are
written in the shortest form that reads back to the same float.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from toeid.background import Background, Waiting, spare_core
from toeid.dynamics.report import PredictionReport
from toeid.dynamics.trajectory import trajectory_columns

if TYPE_CHECKING:
    import pandas as pd
    import pyarrow as pa
    from numpy.typing import ArrayLike, NDArray

    from toeid.dynamics.plots import Frames, PlotData

__all__ = ["Plotter", "start_plotter", "write_csv", "write_prediction"]

#: A child process that draws the plots once it gets their data: (file name, PNG).
Plotter = Waiting["PlotData", list[tuple[str, bytes]]]


def start_plotter() -> Plotter:
    """Start the plotting child now: it imports matplotlib while the prediction runs.

    With no idle core (:func:`toeid.background.spare_core`) no child is started and the
    plots are drawn in this process after the tables.

    Returns:
        The child; hand it to :func:`~toeid.dynamics.run.run_prediction`, which sends
        it the data as soon as it exists, and to :func:`write_prediction` (or
        ``cancel()`` it).
    """
    return Waiting(_draw, warm=_warm_up, parallel=spare_core())


#: The frames the plotting child laid out while it waited (empty in any other process).
_FRAMES: Frames = {}


def _draw(data: PlotData) -> list[tuple[str, bytes]]:
    from toeid.dynamics.plots import draw_plots

    return draw_plots(data, frames=_FRAMES)


def _warm_up() -> None:
    """What the plots cost before their data: imports, fonts, text layout, the frames."""
    from toeid.dynamics.plots import prepare_frames
    from toeid.figure import Figure

    fig = Figure(1.0, 1.0)
    fig.ax().plot([0.0, 1.0], [0.0, 1.0], label="x")
    fig.ax().set_title("warm-up")
    fig.png()
    _FRAMES.update(prepare_frames())


def write_csv(table: pd.DataFrame | Mapping[str, ArrayLike], path: Path) -> None:
    """Write a table as CSV: a header line, numbers in shortest round-trip form.

    Empty cells stand for NaN; booleans are ``True``/``False`` (as pandas writes them).
    A mapping of named (N,) columns is written without importing pandas.

    Args:
        table: The table (float, bool, integer or text columns), as a ``DataFrame`` or
            a mapping of column name to (N,) array.
        path: Destination file.
    """
    import numpy as np
    import pyarrow as pa
    import pyarrow.csv as pcsv

    names = [str(name) for name in table.keys()]
    columns = [_arrow_column(np.asarray(table[key])) for key in table.keys()]
    with open(path, "wb") as fh:
        fh.write((",".join(names) + "\n").encode("utf-8"))
        options = pcsv.WriteOptions(include_header=False, quoting_style="none")
        pcsv.write_csv(pa.table(columns, names=names), fh, options)


def _arrow_column(values: NDArray[Any]) -> pa.Array:
    """One column as an Arrow array, built from buffers.

    ``pyarrow.array`` on a NumPy array or a list imports pandas (~0.5 s) to check
    whether it was given a pandas object; the buffers say what the column is.
    """
    import numpy as np
    import pyarrow as pa

    if values.dtype.kind == "b":
        values = np.where(values, "True", "False")
    if values.dtype.kind in "fiu":
        data = np.ascontiguousarray(values, dtype=np.float64 if values.dtype.kind == "f" else None)
        kind = pa.from_numpy_dtype(data.dtype)
        missing = np.isnan(data) if data.dtype.kind == "f" else np.zeros(len(data), bool)
        valid = (
            None if not missing.any() else pa.py_buffer(np.packbits(~missing, bitorder="little"))
        )
        return pa.Array.from_buffers(kind, len(data), [valid, pa.py_buffer(data)])
    text = [str(v).encode("utf-8") for v in values.tolist()]
    offsets = np.zeros(len(text) + 1, dtype=np.int32)
    np.cumsum([len(b) for b in text], out=offsets[1:])
    return pa.Array.from_buffers(
        pa.string(), len(text), [None, pa.py_buffer(offsets), pa.py_buffer(b"".join(text))]
    )


def write_prediction(
    out_dir: str | os.PathLike[str],
    report: PredictionReport,
    *,
    plots: bool = True,
    plotter: Plotter | None = None,
) -> list[Path]:
    """Write the output folder atomically (nothing appears if any part fails).

    Args:
        out_dir: The folder.
        report: What :func:`toeid.dynamics.run.run_prediction` returned.
        plots: Also write the PNG plots.
        plotter: A plotting child from :func:`start_plotter`, sent the plots' data
            here unless that was done already (``None``: one is started here).

    Returns:
        The written files (final paths).
    """
    from toeid.io import atomic_output_dir, write_yaml

    names: list[str] = []
    with atomic_output_dir(out_dir) as tmp:
        drawing: Background[list[tuple[str, bytes]]] | Plotter | None = None
        if plots:
            from toeid.dynamics.plots import PlotData

            data = PlotData(report.prediction, report.rigid, report.sweep)
            if plotter is None:
                drawing = Background(lambda: _draw(data), parallel=spare_core())
            else:
                if not plotter.sent:
                    plotter.send(data)
                drawing = plotter
        try:
            write_yaml(tmp / "summary.yaml", report.to_dict())
            names.append("summary.yaml")
            tables: list[tuple[str, pd.DataFrame | Mapping[str, ArrayLike]]] = [
                ("timeseries.csv", report.prediction.to_columns()),
                ("joints.csv", trajectory_columns(report.trajectory, report.robot)),
            ]
            if report.rigid is not None:
                tables.append(("timeseries_rigid.csv", report.rigid.to_columns()))
            if report.sweep is not None:
                tables.append(("sweep.csv", report.sweep.to_frame()))
            for name, frame in tables:
                write_csv(frame, tmp / name)
                names.append(name)
        except BaseException:
            if drawing is not None:
                drawing.cancel()
            raise
        if drawing is not None:
            for name, png in drawing.result():
                (tmp / name).write_bytes(png)
                names.append(name)
    return [Path(out_dir) / n for n in names]
