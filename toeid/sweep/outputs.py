"""The output folder of ``toeid sweep``: ``points.parquet``, ``summary.yaml``, plots.

- ``points.parquet`` (``points.csv`` when pyarrow is missing): one row per grid point,
  columns as listed in :mod:`toeid.sweep.evaluate`, a ``point`` index first;
- ``summary.yaml`` (schema ``toeid/sweep-result/1``): the design, status counts, the
  best point, the base point when it is on the grid, the Pareto front of energy against
  ZMP margin, per axis the energy range, how the run went (points computed and resumed,
  workers, seconds) and the provenance (SHA-256 of every input);
- ``energy_vs_<axis>.png``, ``energy_kc.png`` (K–C heat map at the base gait, when both
  are swept), ``pareto.png``.

Everything is written into a temporary folder and moved in at the end
(:func:`toeid.io.atomic_output_dir`); the checkpoints are removed only after that.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

from toeid.sweep.axes import axis_unit
from toeid.sweep.pareto import pareto_front
from toeid.sweep.row import PointStatus
from toeid.sweep.run import SweepRun

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SWEEP_RESULT_SCHEMA", "summary_dict", "summary_text", "write_sweep"]

SWEEP_RESULT_SCHEMA = "toeid/sweep-result/1"


def _point(run: SweepRun, i: int) -> dict[str, Any]:
    r = run.rows[i]
    return {
        "point": i,
        **{a: r.values[a] for a in run.design.names},
        "status": r.status.value,
        "energy": r.energy,
        "min_zmp_margin_m": r.min_zmp_margin_m,
    }


def base_point(run: SweepRun) -> int | None:
    """Row index of the base point (every axis at the toe/gait file's value), if gridded."""
    base = run.inputs.base_values
    for i, r in enumerate(run.rows):
        if all(r.values[a] == base[a] for a in run.design.names):
            return i
    return None


def summary_dict(run: SweepRun) -> dict[str, Any]:
    """Content of ``summary.yaml``."""
    from importlib.metadata import version

    import toeid

    rows = list(run.rows)
    ok = [i for i, r in enumerate(rows) if r.status is PointStatus.OK]
    best = min(ok, key=lambda i: rows[i].energy) if ok else None
    base = base_point(run)
    axes: dict[str, Any] = {}
    for axis in run.design.axes:
        per_value = {}
        for v in axis.values:
            e = [r.energy for r in rows if r.values[axis.name] == v and r.status is PointStatus.OK]
            per_value[float(v)] = min(e) if e else None
        axes[axis.name] = {
            "unit": axis.unit,
            "values": list(axis.values),
            "base": run.inputs.base_values[axis.name],
            "min_energy_ok_by_value": per_value,
        }
    failures = [
        {"point": i, "status": r.status.value, "message": r.message}
        for i, r in enumerate(rows)
        if r.status is not PointStatus.OK
    ]
    return {
        "schema": SWEEP_RESULT_SCHEMA,
        "units": {
            "energy": "J (∫|P| dt, both legs)",
            "min_zmp_margin_m": "m",
            **{a.name: a.unit for a in run.design.axes},
        },
        "points": len(rows),
        "status": run.status_counts(),
        "axes": axes,
        "best_ok": None if best is None else _point(run, best),
        "base": None if base is None else _point(run, base),
        "pareto_front": [_point(run, i) for i in pareto_front(rows)],
        "failures": failures[:50],
        "failures_listed": min(len(failures), 50),
        "run": {
            "computed": run.computed,
            "resumed": run.resumed,
            "seconds": run.seconds,
            "where": run.where,
            "workers": run.workers,
            "checkpoints_not_used": list(run.rejected),
        },
        "options": {
            "ds_split": run.design.ds_split,
            "friction": run.design.friction,
            "dt": run.design.dt,
        },
        "provenance": {
            "toeid_version": toeid.__version__,
            "dask_version": version("dask"),
            "design": str(run.design.path),
            "inputs": dict(run.inputs.sources),
            "robot": run.inputs.robot.name,
            "gait": run.inputs.gait.name,
        },
    }


def summary_text(run: SweepRun) -> str:
    """Terminal summary: counts, best point, base point, front size."""
    d = summary_dict(run)
    counts = ", ".join(f"{k} {v}" for k, v in sorted(d["status"].items()))
    where = "run here serially" if run.where == "serial" else f"on {run.where}"
    lines = [
        f"{d['points']} points ({counts}), {where}: {run.computed} computed, "
        f"{run.resumed} resumed, {run.seconds:.1f} s",
    ]
    if run.rejected:
        n = len(run.rejected)
        lines.append(
            f"{n} checkpoint file{'s' if n > 1 else ''} not used, "
            f"{'their' if n > 1 else 'its'} points computed again: " + "; ".join(run.rejected)
        )
    for label in ("best_ok", "base"):
        p = d[label]
        if p is None:
            continue
        vals = ", ".join(f"{a} {p[a]:.6g} {axis_unit(a)}" for a in run.design.names)
        lines.append(
            f"{'lowest energy' if label == 'best_ok' else 'base point'}: {vals}: "
            f"∫|P| {p['energy']:.2f} J, ZMP margin {p['min_zmp_margin_m'] * 1e3:.1f} mm"
        )
    lines.append(f"Pareto front (energy vs ZMP margin): {len(d['pareto_front'])} points")
    said: set[str] = set()
    for r in run.rows:  # why points failed, each status's first reason (all in summary.yaml)
        if r.status is PointStatus.OK or not r.message or r.status.value in said:
            continue
        said.add(r.status.value)
        n = sum(q.status is r.status for q in run.rows)
        vals = ", ".join(f"{a} {r.values[a]:.6g} {axis_unit(a)}" for a in run.design.names)
        lines.append(f"status {r.status.value}: {n} point(s), the first at {vals}: {r.message}")
    return "\n".join(lines)


def write_sweep(
    out_dir: str | os.PathLike[str], run: SweepRun, *, plots: bool = True
) -> list[Path]:
    """Write the output folder atomically, then remove the checkpoints.

    Args:
        out_dir: The folder.
        run: What :func:`toeid.sweep.run_sweep` returned.
        plots: Also write the PNG plots.

    Returns:
        The written files (final paths).
    """
    from toeid.io import atomic_output_dir, write_yaml

    names: list[str] = []
    frame = run.to_frame()
    with atomic_output_dir(out_dir) as tmp:
        names.append(write_table(frame, tmp))
        write_yaml(tmp / "summary.yaml", summary_dict(run))
        names.append("summary.yaml")
        if plots:
            from toeid.sweep.plots import write_sweep_plots

            names += write_sweep_plots(tmp, run)
    if run.checkpoint is not None:
        run.checkpoint.remove()
    return [Path(out_dir) / n for n in names]


def write_table(frame: pd.DataFrame, folder: Path, *, stem: str = "points") -> str:
    """``<stem>.parquet`` (or ``<stem>.csv`` without pyarrow); returns the file name."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        frame.to_csv(folder / f"{stem}.csv", index=False)
        return f"{stem}.csv"
    frame.to_parquet(folder / f"{stem}.parquet", index=False)
    return f"{stem}.parquet"
