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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.bench.columns import (
    check_chosen_column,
    check_unit_option,
    classify_column,
    is_index_column,
    torque_symbol,
)
from toeid.bench.timebase import clean_time, clock_seconds, resolve_time_unit
from toeid.bench.trial import BenchTrial, bench_trial, make_trial
from toeid.errors import DataError, ParameterError
from toeid.io.columns import AngleUnit, CurrentUnit, TimeUnit, split_name, unit_scale
from toeid.io.table import MISSING, Table, read_table

__all__ = ["BenchTrial", "ColumnSpec", "bench_trial", "read_bench_log"]  # trial.py re-exported

log = logging.getLogger(__name__)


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
            raise ParameterError(
                f"counts_per_rev must be > 0, got {self.counts_per_rev}", key="counts_per_rev"
            )
        if self.angle_unit == "counts" and self.counts_per_rev is None:
            raise ParameterError(
                "angle_unit='counts' needs counts_per_rev=N (counts per rev)",
                key="counts_per_rev",
            )


def _pick(
    table: Table, wanted: str | int | None, quantity: str, *, time_unit: str | None = None
) -> tuple[int | None, str | None]:
    """Resolve a column: explicit name/index, else auto-detection; returns (index, unit).

    A time column that counts the rows is refused unless ``time_unit`` is given (a
    logger's sample counter at 1 kHz read in ms).
    """
    names = table.names
    if wanted is not None:
        if isinstance(wanted, int) or (isinstance(wanted, str) and wanted.isdigit()):
            index = int(wanted)
            if not 0 <= index < len(names):
                raise ParameterError(
                    f"{table.path}: {quantity} column index {index} is out of range; the log "
                    f"has {len(names)} columns (0–{len(names) - 1})"
                )
        else:
            found = next((k for k, n in enumerate(names) if n.strip() == wanted.strip()), None)
            if found is None:
                raise DataError(
                    f"{table.path}: no column named '{wanted}' for {quantity}; columns are: "
                    + ", ".join(repr(n) for n in names)
                )
            index = found
        if not table.header:
            return index, None
        if quantity != "trial":
            check_chosen_column(names, index, quantity, wanted, where=str(table.path))
        if (
            quantity == "time"
            and time_unit is None
            and is_index_column(names[index])
            and _counts_rows(table, index)
        ):
            raise DataError(
                f"{table.path}: time={wanted!r} names {names[index]!r}, the row number "
                f"(0, 1, 2, …), not a time; choose the time column, or pass time_unit='ms' "
                "if it counts samples at 1 kHz; the columns are: "
                + ", ".join(repr(n) for n in names)
            )
        return index, classify_column(names[index])[1]
    if not table.header:
        return None, None
    hits = [
        (k, u)
        for k, c in enumerate(names)
        if not is_index_column(c)
        for q, u in [classify_column(c)]
        if q == quantity
    ]
    if len(hits) > 1:
        raise DataError(
            f"{table.path}: several columns could be the {quantity}: "
            + ", ".join(repr(names[k]) for k, _ in hits)
            + f"; pass --{quantity}-col NAME"
        )
    return hits[0] if hits else (None, None)


def _counts_rows(table: Table, index: int) -> bool:
    """Whether a column holds the row numbers, up by exactly 1 a row."""
    try:
        values = table.numbers(index)
    except DataError:
        return False  # text
    return values.size > 2 and bool(np.all(np.diff(values) == 1.0))


def _unitless_angle_note(path: Path, label: str, angle: NDArray[np.float64]) -> list[str]:
    """A note when an angle column without a unit, read as radians, spans over a turn.

    A joint on a bench moves within a turn; a span of more than 2π "rad" is most often a
    log in degrees (±10° reads as a 20 rad swing and J, C come out 57 times too small).
    """
    span = float(np.max(angle) - np.min(angle)) if angle.size else 0.0
    if span <= 2 * math.pi:
        return []
    return [
        f"{path.name}: angle column {label!r} has no unit and spans {span:.4g} rad "
        f"({math.degrees(span):.4g}°), more than a turn: is it in degrees? name it "
        "angle_deg or pass angle_unit='deg'; read as rad"
    ]


def _unitless_notes(
    path: Path,
    table: Table,
    used: dict[str, int],
    picked: dict[str, tuple[int | None, str | None]],
    spec: ColumnSpec,
    data: dict[str, NDArray[np.float64]],
    keep: NDArray[np.bool_],
) -> list[str]:
    """The unit read for a current or velocity column whose name gives none.

    As for the angle and the time: a current logged in mA, or a speed in deg/s or rpm,
    under a bare name scales J, C and B by 1000, 57 or 9.5 without a word otherwise.
    """
    notes = []
    for quantity, unit, option in (
        ("current", "A", "current_unit='mA' or name it current_mA"),
        ("velocity", "rad/s", "name it with its unit, e.g. velocity_deg_s"),
    ):
        if quantity not in used or picked[quantity][1] is not None:
            continue
        if quantity == "current" and spec.current_unit is not None:
            continue
        values = data[quantity][keep]
        peak = float(np.max(np.abs(values))) if values.size else 0.0
        notes.append(
            f"{path.name}: {quantity} column {table.label(used[quantity])!r} has no unit; "
            f"read as {unit} (peak {peak:.4g} {unit}); if that is wrong, {option}"
        )
    return notes


def _only_jitters(values: NDArray[np.float64]) -> bool:
    """Whether a column spans at most 10 of its smallest steps (a joint at rest)."""
    v = values[np.isfinite(values)]
    with np.errstate(over="ignore", invalid="ignore"):  # ±1e308 cells: an infinite span
        steps = np.abs(np.diff(v))
        steps = steps[steps > 0]
        return v.size > 2 and (steps.size == 0 or float(np.ptp(v)) <= 10.0 * float(steps.min()))


def _changing(table: Table) -> str:
    """Which columns change over the log (to find the joint that moves)."""
    moving = []
    for k, name in enumerate(table.names):
        try:
            values = table.numbers(k)
        except DataError:
            continue  # a text column
        if np.any(np.isfinite(values)) and not _only_jitters(values):
            moving.append(str(k) if not table.header else f"{k} {name!r}")
    if not moving:
        return "no column changes"
    return f"columns that change: {', '.join(moving)} (of {len(table.names)})"


def _check_unit(table: Table, index: int, quantity: str, given: str | None) -> None:
    """Refuse a bracketed unit toeid does not know, unless an option sets the unit."""
    col = split_name(table.names[index])
    if table.header and given is None and col.unit_text is not None and col.unit is None:
        raise DataError(
            f"{table.path}: column {col.name!r}: {col.unit_text!r} is not a unit toeid knows "
            f"for the {quantity}; "
            + (f"rename it or pass --{quantity}-unit" if quantity != "velocity" else "rename it")
        )


def _check_trial_labels(table: Table, column: int, labels: NDArray[np.str_]) -> None:
    """Refuse rows with an empty trial label: they belong to no trial the log names."""
    missing = np.flatnonzero((labels == "") | np.isin(np.char.lower(labels), list(MISSING)))
    if not missing.size:
        return
    runs = np.split(missing, np.flatnonzero(np.diff(missing) > 1) + 1)
    spans = [
        f"{table.line_of(int(r[0]))}–{table.line_of(int(r[-1]))}"
        if r.size > 1
        else f"{table.line_of(int(r[0]))}"
        for r in runs[:3]
    ]
    raise DataError(
        f"{table.path}: {missing.size} row(s) have no label in the trial column "
        f"{table.label(column)!r} (line(s) {', '.join(spans)}{', …' if len(runs) > 3 else ''}); "
        "give them the label of their trial, or delete them"
    )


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
    table = read_table(p, kind="bench log")  # it says what a path that is no file is
    header = table.header

    picked: dict[str, tuple[int | None, str | None]] = {}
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
        picked[quantity] = _pick(table, wanted, quantity, time_unit=spec.time_unit)

    if header:
        listing = "columns: " + ", ".join(repr(c) for c in table.names)
    else:
        n_cols = len(table.names)
        listing = (
            f"the log has {n_cols} columns and no header row: give 0-based indices; "
            f"{_changing(table)}"
        )
    for quantity in ("time", "current"):
        if picked[quantity][0] is None:
            raise DataError(
                f"{p}: no {quantity} column found; pass {quantity}=NAME|INDEX ({listing})"
            )
    if picked["angle"][0] is None and picked["velocity"][0] is None:
        raise DataError(
            f"{p}: no angle column found; pass angle=NAME|INDEX or velocity=NAME|INDEX ({listing})"
        )

    current_col = picked["current"][0]
    torque = torque_symbol(table.names[current_col]) if header and current_col is not None else None
    if torque is not None:  # the commanded torque, read in its unit
        picked["current"] = (current_col, torque)
    given = {"time": spec.time_unit, "current": spec.current_unit, "angle": spec.angle_unit}
    overridden: list[str] = []
    for quantity, (index, stated) in picked.items():
        if index is not None and quantity != "trial":
            _check_unit(table, index, quantity, given.get(quantity, None))
            if quantity == "time" and stated and spec.time_unit not in (None, stated):
                # A header over values in another unit happens (`time (s)` over ms); the
                # step's plausibility check in resolve_time_unit guards the option.
                overridden.append(
                    f"{p.name}: time column {table.label(index)!r} states {stated}; "
                    f"read in {spec.time_unit} as time_unit='{spec.time_unit}' says"
                )
            elif quantity in given:
                check_unit_option(
                    table.names[index], stated, quantity, given[quantity], where=str(p)
                )
    angle_unit = spec.angle_unit or picked["angle"][1] or "rad"
    current_unit = spec.current_unit or picked["current"][1] or "A"
    velocity_unit = picked["velocity"][1] or ("deg/s" if spec.angle_unit == "deg" else "rad/s")
    named_time_unit = spec.time_unit or picked["time"][1]
    if angle_unit == "counts" and spec.counts_per_rev is None:
        raise ParameterError(f"{p}: the angle column is in encoder counts; pass counts_per_rev=N")

    used = {q: c for q, (c, _) in picked.items() if c is not None}
    clock = None if table.parsed(used["time"]) else clock_seconds(table.cells[used["time"]])
    if clock is not None:
        named_time_unit = "s"
    data = {
        q: clock
        if q == "time" and clock is not None
        else table.numbers(c, fix="fix the log or choose another column")
        for q, c in used.items()
        if q != "trial"
    }
    if "angle" in data and data["angle"].size >= 100 and _only_jitters(data["angle"]):
        span = float(np.nanmax(data["angle"]) - np.nanmin(data["angle"]))
        raise DataError(
            f"{p}: no motion, the angle column {table.label(used['angle'])} spans "
            f"{span:.4g} {angle_unit}, a few encoder steps at most; pick the joint that "
            f"moves: {_changing(table)}"
        )
    n_rows = len(table)
    keep = np.ones(n_rows, dtype=bool)
    for values in data.values():
        keep &= np.isfinite(values)
    dropped = int(n_rows - keep.sum())
    notes: list[str] = [*table.notes, *overridden]
    if clock is not None:
        notes.append(
            f"{p.name}: time column {table.label(used['time'])!r} holds clock times "
            f"(e.g. {table.cell(0, used['time'])!r}): read as seconds from the "
            "first row"
        )
    if dropped:
        notes.append(f"{p.name}: dropped {dropped} of {n_rows} rows with a missing value")
    if "angle" in data and spec.angle_unit is None and picked["angle"][1] is None:
        notes += _unitless_angle_note(p, table.label(used["angle"]), data["angle"][keep])
    if header:
        notes += _unitless_notes(p, table, used, picked, spec, data, keep)

    trial_ids: NDArray[Any]
    if "trial" in used:
        trial_ids = table.text(used["trial"])
        _check_trial_labels(table, used["trial"], trial_ids)
    else:
        trial_ids = np.zeros(n_rows, dtype=int)
    time_raw, trial_ids, time_notes = clean_time(p, data, keep, trial_ids, "trial" in used)
    notes += time_notes
    time_unit, time_note = resolve_time_unit(
        p, named_time_unit, time_raw[keep], table.label(used["time"])
    )
    if time_note:
        notes.append(time_note)
    for msg in notes:
        log.info(msg)  # carried into the fit's warnings

    t = time_raw * unit_scale("time", time_unit)
    current = data["current"] * unit_scale("torque" if torque else "current", current_unit)
    angle = None
    if "angle" in data:
        if angle_unit == "counts":
            angle = data["angle"] * (2.0 * math.pi / float(spec.counts_per_rev or 1.0))
        else:
            angle = data["angle"] * unit_scale("angle", angle_unit)
    velocity = None
    if "velocity" in data:
        velocity = data["velocity"] * unit_scale("angular_velocity", velocity_unit)

    sha = sha256_file(p)
    column_labels = {
        "time": f"{table.label(used['time'])} [{time_unit}]",
        "current": f"{table.label(used['current'])} [{current_unit}]",
    }
    if "angle" in used:
        column_labels["angle"] = f"{table.label(used['angle'])} [{angle_unit}]"
    if "velocity" in used:
        column_labels["velocity"] = f"{table.label(used['velocity'])} [{velocity_unit}]"
    if "trial" in used:
        column_labels["trial"] = table.label(used["trial"])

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
        if torque is not None:
            trials[-1] = replace(trials[-1], current_is_torque=True)
    if not trials:
        empty = [
            f"{q} ({table.label(used[q])})" for q, v in data.items() if not np.isfinite(v).any()
        ]
        raise DataError(
            f"{p}: no complete rows (every row has a missing value"
            + (f"; empty: {', '.join(empty)}" if empty else "")
            + "); check the column choice"
        )
    return trials
