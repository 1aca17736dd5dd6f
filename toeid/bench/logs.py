"""Reading test-bench logs: column auto-detection, unit conversion, validation.

A bench log is a delimited text file with a time, a joint angle (or velocity) and a
motor current column, in whatever names and units the bench writes. Column names
that carry units (``Time (sec)``, ``Current (A)``, ``joint_deg``, ``t_ms``) are
recognised, an unnamed index column is ignored, and headerless logs are read with
explicit zero-based column indices. Everything is converted to SI here and nowhere
else: time in [s], angle in [rad], velocity in [rad/s], current in [A] (or raw
driver units when the log has no amperes).
"""

from __future__ import annotations

import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from numpy.typing import NDArray

from toeid.bench.columns import (
    CURRENT_SCALE,
    TIME_SCALE,
    VELOCITY_SCALE,
    classify_column,
    is_index_column,
)
from toeid.bench.table import LogTable, read_table
from toeid.bench.timebase import clean_time, clock_seconds, resolve_time_unit
from toeid.bench.trial import BenchTrial, bench_trial, make_trial
from toeid.errors import DataError, ParameterError

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["BenchTrial", "ColumnSpec", "bench_trial", "read_bench_log"]  # trial.py re-exported

log = logging.getLogger(__name__)

TimeUnit = Literal["s", "ms", "us"]
AngleUnit = Literal["rad", "deg", "counts"]
CurrentUnit = Literal["A", "mA", "raw"]


@dataclass(frozen=True)
class ColumnSpec:
    """Which log columns to use and in what units; ``None`` means auto-detect.

    Attributes:
        time: Time column name or zero-based index.
        current: Current column name or index.
        angle: Angle column name or index.
        velocity: Optional velocity column name or index; used for θ̇ when given.
        trial: Optional trial-id column; one file then holds several trials.
        time_unit: Unit of the time column; overrides the unit in its name.
        angle_unit: Unit of the angle column; overrides the unit in its name.
        counts_per_rev: Encoder counts per joint revolution, for ``angle_unit="counts"``.
        current_unit: Unit of the current column; ``raw`` keeps driver units.
    """

    time: str | int | None = None
    current: str | int | None = None
    angle: str | int | None = None
    velocity: str | int | None = None
    trial: str | int | None = None
    time_unit: TimeUnit | None = None
    angle_unit: AngleUnit | None = None
    counts_per_rev: float | None = None
    current_unit: CurrentUnit | None = None

    def __post_init__(self) -> None:
        if self.counts_per_rev is not None and not self.counts_per_rev > 0:
            raise ParameterError(f"--counts-per-rev must be > 0, got {self.counts_per_rev}")
        if self.angle_unit == "counts" and self.counts_per_rev is None:
            raise ParameterError("--angle-unit counts needs --counts-per-rev N (counts per rev)")


def _pick(
    frame: pd.DataFrame, header: bool, wanted: str | int | None, quantity: str, path: Path
) -> tuple[str | None, str | None]:
    """Resolve a column: explicit name/index, else auto-detection; returns (column, unit)."""
    names = [str(c) for c in frame.columns]
    if wanted is not None:
        if isinstance(wanted, int) or (isinstance(wanted, str) and wanted.isdigit()):
            index = int(wanted)
            if not 0 <= index < len(names):
                raise ParameterError(
                    f"{path}: {quantity} column index {index} is out of range; the log has "
                    f"{len(names)} columns (0–{len(names) - 1})"
                )
            col = frame.columns[index]
        else:
            matches = [c for c in frame.columns if str(c).strip() == wanted.strip()]
            if not matches:
                raise DataError(
                    f"{path}: no column named '{wanted}' for {quantity}; columns are: "
                    + ", ".join(repr(n) for n in names)
                )
            col = matches[0]
        unit = classify_column(str(col))[1] if header else None
        return str(col), unit
    if not header:
        return None, None
    found = [
        (str(c), u)
        for c in frame.columns
        if not is_index_column(str(c))
        for q, u in [classify_column(str(c))]
        if q == quantity
    ]
    if len(found) > 1:
        raise DataError(
            f"{path}: several columns could be the {quantity}: "
            + ", ".join(repr(f[0]) for f in found)
            + f"; pass --{quantity}-col NAME"
        )
    return found[0] if found else (None, None)


def _numeric(table: LogTable, col: str, path: Path) -> NDArray[np.float64]:
    import pandas as pd

    frame = table.frame
    raw = frame[col] if col in frame.columns else frame[frame.columns[int(col)]]
    text = raw.astype(str).str.strip()
    if table.decimal == ",":
        text = text.str.replace(",", ".", regex=False)
    values = pd.to_numeric(text.where(text != "", None), errors="coerce")
    bad = values.isna() & (text != "") & ~text.str.lower().isin(("nan", "na", "null", "none"))
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0])
        raise DataError(
            f"{path}: column '{col}' row {row} (line {table.line_of(row)}) holds "
            f"{raw.iloc[row].strip()!r}, not a number; fix the log or choose another column"
        )
    return values.to_numpy(dtype=float)


def _only_jitters(values: NDArray[np.float64]) -> bool:
    """Whether a column spans at most 10 of its smallest steps (a joint at rest)."""
    v = values[np.isfinite(values)]
    steps = np.abs(np.diff(v))
    steps = steps[steps > 0]
    return v.size > 2 and (steps.size == 0 or float(np.ptp(v)) <= 10.0 * float(steps.min()))


def _changing(table: LogTable) -> str:
    """Which columns change over the log (to find the joint that moves)."""
    moving = []
    for k, col in enumerate(table.frame.columns):
        text = table.frame[col].astype(str).str.strip()
        if table.decimal == ",":
            text = text.str.replace(",", ".", regex=False)
        values = np.asarray(_to_numeric(text), dtype=float)
        if np.any(np.isfinite(values)) and not _only_jitters(values):
            moving.append(str(k) if not table.header else f"{k} {str(col)!r}")
    if not moving:
        return "no column changes"
    return f"columns that change: {', '.join(moving)} (of {len(table.frame.columns)})"


def _to_numeric(text: Any) -> Any:
    """``pandas.to_numeric`` with text coerced to NaN (lazy pandas import)."""
    import pandas as pd

    return pd.to_numeric(text, errors="coerce")


def _label(col: str | int, header: bool) -> str:
    return str(col) if header else f"#{col}"


def read_bench_log(
    path: str | os.PathLike[str], columns: ColumnSpec | None = None
) -> list[BenchTrial]:
    """Read one bench log into one or more trials in SI units.

    Args:
        path: A CSV/TSV/whitespace-delimited log, with or without a header row.
        columns: Which columns to use and their units; auto-detected where ``None``.

    Returns:
        The trials in the file (one unless ``columns.trial`` names a trial column,
        or a column named ``trial`` exists).

    Raises:
        DataError: Missing or ambiguous column, text in a numeric column, time not
            strictly increasing (with the row), fewer than 3 samples, all-zero current.
        ParameterError: A column index out of range, or inconsistent unit options.
    """
    from toeid.io import sha256_file

    spec = columns or ColumnSpec()
    p = Path(path)
    if not p.is_file():
        raise DataError(f"{p}: file not found; check the path")
    table = read_table(p)
    frame = table.frame
    frame.columns = [str(c) for c in frame.columns]
    header = table.header

    picked: dict[str, tuple[str | None, str | None]] = {}
    for quantity, wanted in (
        ("time", spec.time),
        ("current", spec.current),
        ("angle", spec.angle),
        ("velocity", spec.velocity),
        ("trial", spec.trial),
    ):
        if quantity == "velocity" and wanted is None and picked["angle"][0] is not None:
            picked[quantity] = (None, None)  # beside an angle, a velocity only on request
            continue
        picked[quantity] = _pick(frame, header, wanted, quantity, p)

    if header:
        listing = "columns: " + ", ".join(repr(c) for c in frame.columns)
    else:
        n_cols = len(frame.columns)
        listing = (
            f"the log has {n_cols} columns and no header row: give 0-based indices; "
            f"{_changing(table)}"
        )
    for quantity in ("time", "current"):
        if picked[quantity][0] is None:
            raise DataError(
                f"{p}: no {quantity} column found; pass --{quantity}-col NAME|INDEX ({listing})"
            )
    if picked["angle"][0] is None and picked["velocity"][0] is None:
        raise DataError(
            f"{p}: no angle column found; pass --angle-col NAME|INDEX or --velocity-col ({listing})"
        )

    angle_unit = spec.angle_unit or picked["angle"][1] or "rad"
    current_unit = spec.current_unit or picked["current"][1] or "A"
    velocity_unit = picked["velocity"][1] or ("deg/s" if spec.angle_unit == "deg" else "rad/s")
    named_time_unit = spec.time_unit or picked["time"][1]
    if named_time_unit is not None and named_time_unit not in TIME_SCALE:
        raise DataError(
            f"{p}: time column unit '{named_time_unit}' is not a time; pass --time-unit s|ms|us"
        )
    if angle_unit == "counts" and spec.counts_per_rev is None:
        raise ParameterError(f"{p}: the angle column is in encoder counts; pass --counts-per-rev N")

    used = {q: c for q, (c, _) in picked.items() if c is not None}
    clock = clock_seconds(frame[used["time"]])
    if clock is not None:
        named_time_unit = "s"
    data = {
        q: clock if q == "time" and clock is not None else _numeric(table, c, p)
        for q, c in used.items()
        if q != "trial"
    }
    if "angle" in data and data["angle"].size >= 100 and _only_jitters(data["angle"]):
        span = float(np.nanmax(data["angle"]) - np.nanmin(data["angle"]))
        raise DataError(
            f"{p}: no motion, the angle column {_label(used['angle'], header)} spans "
            f"{span:.4g} {angle_unit}, a few encoder steps at most; pick the joint that "
            f"moves: {_changing(table)}"
        )
    n_rows = len(frame)
    keep = np.ones(n_rows, dtype=bool)
    for values in data.values():
        keep &= np.isfinite(values)
    dropped = int(n_rows - keep.sum())
    notes: list[str] = list(table.notes)
    if clock is not None:
        notes.append(
            f"{p.name}: time column {_label(used['time'], header)!r} holds clock times "
            f"(e.g. {str(frame[used['time']].iloc[0]).strip()!r}): read as seconds from the "
            "first row"
        )
    if dropped:
        notes.append(f"{p.name}: dropped {dropped} of {n_rows} rows with a missing value")

    trial_ids: NDArray[Any]
    if "trial" in used:
        trial_ids = frame[used["trial"]].astype(str).str.strip().to_numpy()
    else:
        trial_ids = np.zeros(n_rows, dtype=int)
    time_raw, trial_ids, time_notes = clean_time(p, data, keep, trial_ids, "trial" in used)
    notes += time_notes
    time_unit, time_note = resolve_time_unit(
        p, named_time_unit, time_raw[keep], _label(used["time"], header)
    )
    if time_note:
        notes.append(time_note)
    for msg in notes:
        log.info(msg)  # carried into the fit's warnings

    t = time_raw * TIME_SCALE[time_unit]
    current = data["current"] * CURRENT_SCALE[current_unit]
    angle = None
    if "angle" in data:
        scale = {"rad": 1.0, "deg": math.pi / 180.0}.get(angle_unit)
        if scale is None:
            scale = 2.0 * math.pi / float(spec.counts_per_rev or 1.0)
        angle = data["angle"] * scale
    velocity = None
    if "velocity" in data:
        velocity = data["velocity"] * VELOCITY_SCALE.get(velocity_unit, 1.0)

    sha = sha256_file(p)
    column_labels = {
        "time": f"{_label(used['time'], header)} [{time_unit}]",
        "current": f"{_label(used['current'], header)} [{current_unit}]",
    }
    if "angle" in used:
        column_labels["angle"] = f"{_label(used['angle'], header)} [{angle_unit}]"
    if "velocity" in used:
        column_labels["velocity"] = f"{_label(used['velocity'], header)} [{velocity_unit}]"
    if "trial" in used:
        column_labels["trial"] = _label(used["trial"], header)

    trials: list[BenchTrial] = []
    for tid in dict.fromkeys(trial_ids[keep].tolist()):
        rows = np.flatnonzero(keep & (trial_ids == tid))
        split = "trial" in used or len(set(trial_ids[keep].tolist())) > 1
        name = f"{p.stem}[{tid}]" if split else p.stem
        trials.append(
            make_trial(
                name=name,
                rows=rows,
                t=t,
                current=current,
                angle=angle,
                velocity=velocity,
                current_unit="raw" if current_unit == "raw" else "A",
                path=p,
                sha=sha,
                columns=column_labels,
                dropped=dropped,
                notes=tuple(notes),
                line_of=table.line_of,
            )
        )
    if not trials:
        empty = [
            f"{q} ({_label(used[q], header)})" for q, v in data.items() if not np.isfinite(v).any()
        ]
        raise DataError(
            f"{p}: no complete rows (every row has a missing value"
            + (f"; empty: {', '.join(empty)}" if empty else "")
            + "); check the column choice"
        )
    return trials
