"""The time column of a sampled log: increasing, from a clock finer than the sampling, no holes.

One rule for every log toeid differentiates or integrates over time: a time that repeats
(a clock coarser than the sampling, e.g. times rounded to 0.01 s in a 1 kHz log) is told
apart from one that goes backwards (unsorted rows, a restarted clock), and a step far
above the log's median step, and long against the motion, is a hole in the log, not
jitter (a logger that is not real-time stalls for a few steps now and then).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from toeid.errors import DataError

__all__ = ["MAX_STEP_RATIO", "MIN_STEP", "check_increasing", "check_no_gaps", "checked_times"]

#: Smallest time step [s] counted as an increase (a finer one is a repeated time).
MIN_STEP = 1e-9

#: Largest step over the log's median step that is still sampling. A longer step is a hole
#: that a spline or an energy sum bridges with motion nobody measured (0.5 s of a 1 kHz walk
#: log missing put ∫|P| 4.8 % high); jitter (10/12 ms steps) and a few dropped rows (a step
#: of 2–4 times the median) stay well below it.
MAX_STEP_RATIO = 10.0


def check_increasing(
    t: NDArray[np.float64],
    *,
    path: Path | str,
    line_of: Callable[[int], int],
    column: str = "t_s",
) -> None:
    """Refuse a time column that repeats or goes backwards, naming the file line.

    Args:
        t: (N,) times [s], finite.
        path: The log, for messages.
        line_of: Data row → file line.
        column: The time column's name, for messages.

    Raises:
        DataError: A step below :data:`MIN_STEP`. Repeated times (step ≥ 0) are called
            timestamps coarser than the sampling; a negative step, unsorted rows.
    """
    steps = np.diff(t)
    bad = np.flatnonzero(steps < MIN_STEP)
    if not bad.size:
        return
    k = int(bad[0])
    line = line_of(k + 1)
    if steps[k] >= 0:
        repeats = int(np.count_nonzero((steps >= 0) & (steps < MIN_STEP)))
        if repeats > 1:
            fix = (
                "the timestamps are coarser than the sampling: log time with more digits "
                "or from a faster clock"
            )
        else:
            fix = "drop the repeated row"
        raise DataError(
            f"{path}: {column} must increase strictly, but it repeats at line {line} "
            f"({t[k + 1]:.9g} s after {t[k]:.9g} s, in {repeats} of {t.size} rows); {fix}"
        )
    back = int(np.count_nonzero(steps < 0))
    raise DataError(
        f"{path}: {column} must increase strictly; line {line} has t = {t[k + 1]:.9g} s "
        f"after {t[k]:.9g} s ({back} such step(s)); sort the rows, or split the log where "
        "its clock restarts"
    )


def checked_times(
    t: NDArray[np.float64],
    *,
    path: Path | str,
    line_of: Callable[[int], int],
    at_least: int,
    needs: str = "the log",
    min_gap: float = 0.0,
    column: str = "t_s",
) -> NDArray[np.float64]:
    """A log's time column, refused unless long enough, finite, increasing and whole.

    Args:
        t: (N,) times [s] as read.
        path: The log, for messages.
        line_of: Data row → file line.
        at_least: Fewest rows accepted (≥ 2).
        needs: What needs them, for the message (``"a trajectory"``).
        min_gap: A step no longer than this [s] is never a gap (:func:`check_no_gaps`).
        column: The time column's name, for messages.

    Returns:
        ``t`` as float64.

    Raises:
        DataError: Too few rows (their count and time span, and the count needed), a
            missing or non-finite time (its file line), or :func:`check_increasing`'s and
            :func:`check_no_gaps`' refusals.
    """
    t = np.asarray(t, dtype=np.float64)
    if len(t) < at_least:
        span = float(t[-1] - t[0]) if len(t) > 1 and np.isfinite(t[[0, -1]]).all() else 0.0
        raise DataError(
            f"{path}: {len(t)} row(s) over {span:.4g} s; {needs} needs at least {at_least} "
            "samples: log a longer stretch of the motion"
        )
    if not np.isfinite(t).all():
        line = line_of(int(np.flatnonzero(~np.isfinite(t))[0]))
        raise DataError(
            f"{path}: {column} is empty or not finite at line {line}; fill or drop the row"
        )
    check_increasing(t, path=path, line_of=line_of, column=column)
    check_no_gaps(t, path=path, line_of=line_of, min_gap=min_gap)
    return t


def check_no_gaps(
    t: NDArray[np.float64],
    *,
    path: Path | str,
    line_of: Callable[[int], int],
    max_ratio: float = MAX_STEP_RATIO,
    min_gap: float = 0.0,
) -> None:
    """Refuse a step more than ``max_ratio`` times the median step and over ``min_gap``.

    A step of a few median steps is a logger's stall, not a hole, as long as it is short
    against the motion: ``min_gap`` is the longest step the motion's numbers survive
    (an 11 ms stall in a 1 kHz log of a toe sampled well at 10 ms is no gap).

    Args:
        t: (N,) strictly increasing times [s], N ≥ 2.
        path: The log, for messages.
        line_of: Data row → file line.
        max_ratio: Largest step over the median step accepted whatever its length.
        min_gap: Longest step [s] accepted whatever the median step.

    Raises:
        DataError: Names the first gap's line, its times and length, and how many there are.
    """
    steps = np.diff(t)
    median = float(np.median(steps))
    gaps = np.flatnonzero((steps > max_ratio * median) & (steps > min_gap))
    if not gaps.size:
        return
    k = int(gaps[0])
    longest = "" if min_gap <= 0 else f", and over the {min_gap:.4g} s the motion's numbers allow"
    raise DataError(
        f"{path}: a gap of {steps[k]:.4g} s before line {line_of(k + 1)} (t = {t[k]:.6g} s → "
        f"{t[k + 1]:.6g} s), {steps[k] / median:.0f} times the log's median step "
        f"{median:.4g} s{longest} ({gaps.size} such gap(s)); rows are missing there: split "
        "the log at the gap, or fill it at the log's step"
    )
