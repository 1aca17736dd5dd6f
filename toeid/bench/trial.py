"""One bench trial in SI units, and the checks every trial passes (file or arrays)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toeid.bench.jumps import check_angle_jumps
from toeid.errors import DataError

__all__ = ["BenchTrial", "bench_trial", "make_trial"]


@dataclass(frozen=True)
class BenchTrial:
    """One bench trial in SI units, rows in time order.

    Attributes:
        name: Trial label (file stem, plus the trial id for multi-trial files).
        t: (N,) time in [s], strictly increasing.
        current: (N,) motor current in [A] or raw driver units (see ``current_unit``).
        angle: (N,) joint angle in [rad], or ``None`` when only velocity was logged.
        velocity: (N,) joint velocity in [rad/s] if a velocity column was used.
        current_unit: ``A`` or ``raw``.
        path: Source file.
        sha256: SHA-256 of the source file.
        columns: Quantity → the column used (name or ``#index``) and the unit read.
        dropped_rows: Rows dropped because a used value was missing (NaN).
        warnings: Warnings raised while reading.
        current_is_torque: The current column holds a torque in [N·m] (the commanded
            one), to be fitted with Ki = 1.
    """

    name: str
    t: NDArray[np.float64]
    current: NDArray[np.float64]
    angle: NDArray[np.float64] | None
    velocity: NDArray[np.float64] | None
    current_unit: Literal["A", "raw"]
    path: str
    sha256: str
    columns: dict[str, str] = field(default_factory=dict)
    dropped_rows: int = 0
    warnings: tuple[str, ...] = ()
    current_is_torque: bool = False

    @property
    def duration(self) -> float:
        """Time span in [s]."""
        return float(self.t[-1] - self.t[0])


def make_trial(
    *,
    name: str,
    rows: NDArray[np.intp],
    t: NDArray[np.float64],
    current: NDArray[np.float64],
    angle: NDArray[np.float64] | None,
    velocity: NDArray[np.float64] | None,
    current_unit: Literal["A", "raw"],
    path: Path | str,
    sha: str,
    columns: dict[str, str],
    dropped: int,
    notes: tuple[str, ...],
    line_of: Callable[[int], int],
) -> BenchTrial:
    """Check and build the trial made of ``rows`` of a log's converted columns.

    Args:
        name: Trial label.
        rows: (n,) indices of the rows that form the trial, in file order.
        t: Time of every row of the log in [s].
        current: Current of every row [A or raw].
        angle: Angle of every row in [rad], or ``None``.
        velocity: Velocity of every row in [rad/s], or ``None``.
        current_unit: ``A`` or ``raw``.
        path: Source file (or a ``<name>`` label).
        sha: SHA-256 of the source file.
        columns: Quantity → column used and its unit.
        dropped: Rows of the file dropped for missing values.
        notes: Warnings raised while reading.
        line_of: Data row → file line, for messages.

    Returns:
        The trial.

    Raises:
        DataError: Fewer than 3 samples, time not strictly increasing, a jump in the
            angle its motion cannot make (:mod:`toeid.bench.jumps`), all-zero current.
    """
    if rows.size < 3:
        raise DataError(
            f"{path}: trial '{name}' has {rows.size} sample(s); a fit needs a log of many "
            "samples covering several motions"
        )
    tt = t[rows]
    steps = np.diff(tt)
    if np.any(steps <= 0):
        k = int(np.flatnonzero(steps <= 0)[0])
        row = int(rows[k + 1])
        if steps[k] == 0:
            repeats = int(np.count_nonzero(steps == 0))
            raise DataError(
                f"{path}: time repeats at data row {row} (line {line_of(row)}) with other "
                f"values, {tt[k]:.6g} s, in {repeats} of {tt.size} rows; the timestamps are "
                "coarser than the sampling: log time with more digits or from a faster clock"
            )
        raise DataError(
            f"{path}: time goes backwards at data row {row} (line {line_of(row)}): "
            f"{tt[k + 1]:.6g} s after {tt[k]:.6g} s; sort the log, or give each trial its "
            "own file or a trial=NAME|INDEX column"
        )
    step = float(np.median(steps))
    if not 1e-6 <= step <= 0.5:
        note = (
            f"{Path(path).name}: median time step {step:.3g} s is implausible for a bench log; "
            "is the time unit right? (pass time_unit='s'|'ms'|'us')"
        )
        notes = (*notes, note)
    if angle is not None and velocity is None:  # a logged velocity, when used, is θ̇
        check_angle_jumps(
            tt,
            angle[rows],
            where=f"{path}: trial '{name}'",
            line_of=lambda k: line_of(int(rows[k])),
        )
    cur = current[rows]
    if not np.any(cur != 0):
        raise DataError(
            f"{path}: trial '{name}': the current column ({columns['current']}) is zero "
            "everywhere; is it the right column, or was the driver disabled?"
        )
    return BenchTrial(
        name=name,
        t=tt,
        current=cur,
        angle=None if angle is None else angle[rows],
        velocity=None if velocity is None else velocity[rows],
        current_unit=current_unit,
        path=str(path),
        sha256=sha,
        columns=dict(columns),
        dropped_rows=dropped,
        warnings=notes,
    )


def bench_trial(
    name: str,
    t: NDArray[np.float64],
    current: NDArray[np.float64],
    *,
    angle: NDArray[np.float64] | None = None,
    velocity: NDArray[np.float64] | None = None,
    current_unit: Literal["A", "raw"] = "A",
) -> BenchTrial:
    """Build a validated trial from arrays already in SI units (no file).

    Args:
        name: Trial label.
        t: (N,) strictly increasing time in [s].
        current: (N,) current in [A] or raw units.
        angle: (N,) joint angle in [rad].
        velocity: (N,) joint velocity in [rad/s].
        current_unit: ``A`` or ``raw``.

    Returns:
        The trial.

    Raises:
        DataError: Same checks as :func:`read_bench_log`.
    """
    t = np.asarray(t, dtype=float)
    arrays = [np.asarray(x, dtype=float) for x in (current, angle, velocity) if x is not None]
    if any(a.shape != t.shape for a in arrays):
        raise DataError(f"trial '{name}': time, current, angle and velocity differ in length")
    if angle is None and velocity is None:
        raise DataError(f"trial '{name}': give an angle or a velocity")
    columns = {"time": "t [s]", "current": f"current [{current_unit}]"}
    return make_trial(
        name=name,
        rows=np.arange(t.size),
        t=t,
        current=np.asarray(current, dtype=float),
        angle=None if angle is None else np.asarray(angle, dtype=float),
        velocity=None if velocity is None else np.asarray(velocity, dtype=float),
        current_unit=current_unit,
        path=f"<{name}>",
        sha="",
        columns=columns,
        dropped=0,
        notes=(),
        line_of=lambda row: row + 1,
    )
