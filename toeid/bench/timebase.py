"""Timestamps of bench logs: unit guess, exact duplicate rows, counter wrap-around, resets.

USB loggers resend rows (same time, same values); free-running counters wrap at
2¹⁶ or 2³² ticks; a logger restarted between trials starts its clock again at zero.
The first is dropped and counted, the second unwrapped, the third splits the file
into trials. Everything else that is not strictly increasing stays an error.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import DataError
from toeid.io.columns import unit_scale

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "clean_time",
    "clock_seconds",
    "guess_time_unit",
    "mark_gaps",
    "repeated_rows",
    "resolve_time_unit",
    "split_resets",
]

# Counter moduli (in the log's own time unit) whose wrap-around is undone.
WRAP_MODULI = (2.0**16, 2.0**24, 2.0**32)
# A backward jump longer than this many median steps is a restart of the clock.
RESET_STEPS = 100
# A time step longer than this many median steps is a gap in the logging.
GAP_STEPS = 5.0


_TIME_OF_DAY = r"^\d{1,2}:\d{2}:\d{2}(?:[.,]\d+)?$"
_DATE_TIME = r"^\d{4}-\d{2}-\d{2}[T ]\d{1,2}:\d{2}:\d{2}(?:[.,]\d+)?(?:Z|[+-]\d{2}:?\d{2})?$"


def mark_gaps(t: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which time steps are gaps in the logging: longer than ``GAP_STEPS`` median steps.

    Args:
        t: (N,) strictly increasing time in [s].

    Returns:
        (N − 1,) one flag per step; the fit's resampling and the angle's jump check
        both split a log there.
    """
    dt = np.diff(t)
    return dt > GAP_STEPS * float(np.median(dt)) if dt.size else dt > 0


def clock_seconds(column: pd.Series[Any]) -> NDArray[np.float64] | None:
    """Seconds from the first row of a column of clock times, or ``None`` if it holds none.

    Reads ISO date-times (``2024-03-01T12:00:00.002``, ``2024-03-01 12:00:00,002``) and
    times of day (``12:00:00.002``, rolled over at midnight). Empty cells become NaN.

    Args:
        column: The time column's cells as text (a pandas Series).

    Returns:
        (N,) seconds from the first clock time, or ``None`` when the cells are not
        clock times (e.g. plain numbers).
    """
    import re

    import pandas as pd

    head = column.iloc[: min(len(column), 50)].astype(str).str.strip()
    sample = next((c.replace(",", ".") for c in head if c), "")
    if not (re.match(_TIME_OF_DAY, sample) or re.match(_DATE_TIME, sample)):
        return None  # plain numbers, the usual case: no parsing of the whole column
    text = column.astype(str).str.strip().str.replace(",", ".", regex=False)
    filled = text[text != ""]
    if filled.str.match(_TIME_OF_DAY).all():
        seconds = pd.to_timedelta(text.where(text != "", None), errors="coerce").dt.total_seconds()
        values = seconds.to_numpy(dtype=float)
        day = np.zeros_like(values)
        finite = np.flatnonzero(np.isfinite(values))
        back = np.flatnonzero(np.diff(values[finite]) < -43200.0)  # past midnight
        for k in back:
            day[finite[k + 1] :] += 86400.0
        values = values + day
    elif filled.str.match(_DATE_TIME).all():
        stamps = pd.to_datetime(text.where(text != "", None), errors="coerce", format="ISO8601")
        if getattr(stamps.dt, "tz", None) is not None:
            stamps = stamps.dt.tz_convert(None)
        values = (stamps - stamps.dropna().iloc[0]).dt.total_seconds().to_numpy(dtype=float)
    else:
        return None
    out: NDArray[np.float64] = np.asarray(values, dtype=float)
    first = out[np.isfinite(out)]
    return out - first[0] if first.size else out


def _median_step(t: NDArray[np.float64]) -> float:
    steps = np.diff(t)
    steps = steps[steps > 0]
    return float(np.median(steps)) if steps.size else 0.0


def guess_time_unit(t: NDArray[np.float64]) -> tuple[str, float]:
    """The unit (``s``, ``ms``, ``us``) that makes the median step plausible for a bench.

    Bench logs are sampled between 2 Hz and 1 MHz: a median step of 0.5–500 is read
    as milliseconds, 500–500 000 as microseconds, anything else as seconds.

    Args:
        t: (N,) time values in the log's unit.

    Returns:
        The unit and the median positive step in the log's unit.
    """
    step = _median_step(t)
    if 0.5 < step <= 500.0:
        return "ms", step
    if 500.0 < step <= 5e5:
        return "us", step
    return "s", step


def repeated_rows(t: NDArray[np.float64], values: list[NDArray[np.float64]]) -> NDArray[np.bool_]:
    """(N,) True on rows that repeat the previous row exactly (time and every value)."""
    same = np.zeros(t.size, dtype=bool)
    if t.size < 2:
        return same
    same[1:] = t[1:] == t[:-1]
    for v in values:
        same[1:] &= v[1:] == v[:-1]
    return same


def split_resets(
    t: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.int_], int]:
    """Undo counter wrap-around and number the segments between clock restarts.

    A backward jump is a wrap-around when it is one counter modulus (2¹⁶, 2²⁴, 2³²
    ticks of the log's unit) within 5 median steps, and a restart (new trial) when it
    is longer than 100 median steps; shorter jumps are left for the caller to report.

    Args:
        t: (N,) time values in the log's unit.

    Returns:
        The unwrapped times, a segment number per row (0, 1, … after each restart),
        and how many wrap-arounds were undone.
    """
    step = _median_step(t)
    out = t.astype(float).copy()
    segment = np.zeros(t.size, dtype=int)
    if step <= 0 or t.size < 3:
        return out, segment, 0
    wraps = 0
    for k in np.flatnonzero(np.diff(t) < 0):
        jump = float(t[k] - t[k + 1])
        modulus = next((m for m in WRAP_MODULI if abs(jump + step - m) <= 5.0 * step), None)
        if modulus is not None and t[k] < modulus + 5.0 * step:
            out[k + 1 :] += modulus
            wraps += 1
        elif jump > RESET_STEPS * step:
            segment[k + 1 :] += 1
    return out, segment, wraps


def clean_time(
    path: Path,
    data: dict[str, NDArray[np.float64]],
    keep: NDArray[np.bool_],
    trial_ids: NDArray[Any],
    has_trial_col: bool,
) -> tuple[NDArray[np.float64], NDArray[Any], list[str]]:
    """Drop exact repeated rows, undo counter wrap-around, split at clock restarts.

    Args:
        path: The log, for messages.
        data: Quantity → (N,) values of every row in the log's units, ``time`` included.
        keep: (N,) rows still in use; repeated rows are cleared in place.
        trial_ids: (N,) trial id of every row.
        has_trial_col: Whether the ids come from a trial column (then the clock is
            left as it is).

    Returns:
        The (N,) times with wrap-arounds undone, the trial ids (numbered 1, 2, … after
        clock restarts) and notes on what was done.
    """
    notes: list[str] = []
    rows = np.flatnonzero(keep)
    t = data["time"]
    others = [v[rows] for q, v in data.items() if q != "time"]
    repeat = repeated_rows(t[rows], others)
    if repeat.any():
        keep[rows[repeat]] = False
        notes.append(
            f"{path.name}: dropped {int(repeat.sum())} row(s) repeating the row before "
            "(same time and values, as USB loggers resend)"
        )
    if has_trial_col:
        return t, trial_ids, notes
    rows = np.flatnonzero(keep)
    unwrapped, segment, wraps = split_resets(t[rows])
    t = t.copy()
    t[rows] = unwrapped
    if wraps:
        notes.append(f"{path.name}: undid {wraps} wrap-around(s) of the time counter")
    if segment[-1:].sum() > 0:
        trial_ids = np.zeros(t.size, dtype=int)
        trial_ids[rows] = segment + 1
        starts = [int(rows[k]) for k in np.flatnonzero(np.diff(segment)) + 1]
        notes.append(
            f"{path.name}: the clock restarts at data row(s) {', '.join(map(str, starts[:5]))}"
            f"{', …' if len(starts) > 5 else ''}; read as {len(starts) + 1} trials"
        )
    return t, trial_ids, notes


def resolve_time_unit(
    path: Path, named: str | None, t: NDArray[np.float64], label: str
) -> tuple[str, str | None]:
    """The time unit: as given or named, else guessed from the step (with a note).

    Args:
        path: The log, for messages.
        named: Unit given (``ColumnSpec.time_unit``) or from the column name, or ``None``.
        t: (N,) time values in the log's unit.
        label: The time column's label, for messages.

    Returns:
        The unit and a note when it was guessed.

    Raises:
        DataError: The given unit makes the median step implausible (below 10 µs or
            above 1 s).
    """
    guess, step = guess_time_unit(t)
    if named is None:
        if guess == "s":
            return "s", None
        return guess, (
            f"{path.name}: time column {label!r} has no unit and a median step "
            f"of {step:.4g}: read as {guess} ({1e3 * step * unit_scale('time', guess):.4g} ms "
            f"steps); is the time unit right? pass time_unit='s'|'ms'|'us' to set it"
        )
    seconds = step * unit_scale("time", named)
    if step > 0 and not 1e-5 <= seconds <= 1.0:
        hint = f"; it reads as {guess} (pass time_unit='{guess}')" if guess != named else ""
        raise DataError(
            f"{path}: median time step {seconds:.3g} s ({1 / seconds:.3g} Hz) with time in "
            f"{named} is implausible for a bench log{hint}; is the time unit right?"
        )
    return named, None
