"""Reading a joints CSV: its table, the checks on its columns, and their derivatives.

The helpers :func:`toeid.dynamics.read_joint_trajectory` reads a joints file with: the
table (through :func:`toeid.io.read_table`, a header line required), the time column
and the checks that name a bad value's file line, and the spline or Savitzky–Golay
derivatives of the sampled columns.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from toeid.errors import DataError
from toeid.io.table import Table, read_table

if TYPE_CHECKING:
    from toeid.robot import Robot

__all__ = [
    "BASE_COLUMNS",
    "check_base",
    "check_finite",
    "check_ranges",
    "derivatives",
    "labels",
    "read_joints_table",
    "times",
    "toe_states",
]

logger = logging.getLogger(__name__)

BASE_COLUMNS = (
    "base_x_m",
    "base_y_m",
    "base_z_m",
    "base_roll_rad",
    "base_pitch_rad",
    "base_yaw_rad",
)

F64 = NDArray[np.float64]


def derivatives(values: F64, t: F64, window: float | None) -> tuple[F64, F64, F64]:
    """Position, rate and acceleration of each column.

    Without a window: a C² cubic spline (exact for smooth planned data, any sampling).
    With one: a cubic Savitzky–Golay fit over ``window`` seconds and its own derivatives
    (uniform sampling only), so noise is not re-amplified by a spline through it.
    """
    if not window:
        from scipy.interpolate import CubicSpline

        spline = CubicSpline(t, values, axis=0)
        return spline(t), spline(t, 1), spline(t, 2)
    from scipy.signal import savgol_filter

    dt = np.diff(t)
    step = float(np.median(dt))
    if np.ptp(dt) > 0.01 * step:
        raise DataError(
            "smoothing needs uniformly sampled data; the time steps vary from "
            f"{dt.min():.6g} to {dt.max():.6g} s; drop smooth= or resample"
        )
    n = round(window / step) | 1
    if n < 5 or n > len(t):
        raise DataError(
            f"smooth={window} s spans {n} samples at {step:.6g} s; use a window of 5 "
            f"samples ({5 * step:.3g} s) up to the record length"
        )
    out = [np.asarray(savgol_filter(values, n, 3, deriv=k, delta=step, axis=0)) for k in range(3)]
    return out[0], out[1], out[2]


def read_joints_table(p: Path) -> Table:
    """The table of a joints or zmp file; a file without a line of column names is refused."""
    table = read_table(p, kind="joints CSV")
    for note in table.notes:
        logger.info("%s", note)
    if not table.header:
        raise DataError(
            f"{p}: not a CSV table of named columns (no header line above its numbers); "
            "pass a joints CSV with a header such as t_s,base_x_m,…"
        )
    return table


def labels(table: Table, names: tuple[str, str]) -> dict[str, NDArray[np.str_]]:
    """Side → (N,) labels of the ``r_…``/``l_…`` text columns (both present)."""
    out = {}
    for side, name in zip(("r", "l"), names, strict=True):
        hit = table.lookup(name)
        assert hit is not None  # checked by the caller
        out[side] = table.text(hit[0])
    return out


def times(table: Table, *, at_least: int) -> F64:
    """The time column in [s]: numbers, finite, strictly increasing (else the line is named)."""
    p = table.path
    t = table.si_columns(["t_s"])[:, 0]
    if len(t) < at_least:
        raise DataError(f"{p}: {len(t)} rows; a trajectory needs at least {at_least} samples")
    if not np.isfinite(t).all():
        i = int(np.flatnonzero(~np.isfinite(t))[0])
        raise DataError(
            f"{p}: t_s is empty or not finite at line {table.line_of(i)}; fill or drop the row"
        )
    if np.abs(t).max() > 1e7:
        i = int(np.argmax(np.abs(t)))
        raise DataError(
            f"{p}: t_s = {t[i]:.4g} s at line {table.line_of(i)} is beyond ±1e7 s; times in s"
        )
    back = np.flatnonzero(np.diff(t) < 1e-9)
    if back.size:
        i = int(back[0]) + 1
        raise DataError(
            f"{p}: t_s must increase strictly (by at least 1 ns); line {table.line_of(i)} has "
            f"t = {t[i]:.9g} s after {t[i - 1]:.9g} s ({back.size} such step(s)); sort or drop "
            "the rows"
        )
    return np.asarray(t, dtype=np.float64)


_MAX_BASE = (1e4, 1e4, 1e4, 100.0, 100.0, 100.0)  # [m] and [rad]: far beyond any walk


def check_base(table: Table, base: F64, t: F64) -> None:
    """Refuse pelvis poses no walk reaches (they overflow the derivatives)."""
    for k, name in enumerate(BASE_COLUMNS):
        bad = np.flatnonzero(np.abs(base[:, k]) > _MAX_BASE[k])
        if bad.size:
            i = int(bad[0])
            unit = "m" if k < 3 else "rad"
            raise DataError(
                f"{table.path}: {name} = {base[i, k]:.4g} {unit} at line {table.line_of(i)} "
                f"(t = {t[i]:.4g} s) is beyond ±{_MAX_BASE[k]:g} {unit}; check the column's unit"
            )


def check_finite(table: Table, values: F64, columns: list[str]) -> None:
    """Refuse an empty or non-finite cell, naming its column and file line."""
    bad = ~np.isfinite(values)
    if bad.any():
        i, k = (int(x[0]) for x in np.nonzero(bad))
        raise DataError(
            f"{table.path}: column {columns[k]!r} is empty or not finite at line "
            f"{table.line_of(i)} ({int(bad.sum())} such cell(s)); fill or drop the gaps before "
            "predicting"
        )


def check_ranges(table: Table, robot: Robot, joints: list[str], angles: F64, t: F64) -> None:
    """Refuse joint angles outside the robot's ranges, as the planner's own angles are."""
    for k, name in enumerate(joints):
        lim = robot.limits.get(name)
        if lim is None:
            continue
        col = angles[:, k]
        bad = np.flatnonzero((col < lim.lower - 1e-9) | (col > lim.upper + 1e-9))
        if bad.size:
            i = int(bad[0])
            raise DataError(
                f"{table.path}: {name} = {col[i]:.4g} rad at sample {i} (t = {t[i]:.4f} s, line "
                f"{table.line_of(i)}) is outside its range [{lim.lower:.4f}, {lim.upper:.4f}] "
                f"rad ({bad.size} sample(s) outside); fix the trajectory or the robot file's limits"
            )


def toe_states(table: Table) -> dict[str, NDArray[np.str_]]:
    """Side → (N,) passive toe states of the optional ``r_toe_state``/``l_toe_state``."""
    out = {}
    for side in ("r", "l"):
        hit = table.lookup(f"{side}_toe_state")
        if hit is not None:
            out[side] = table.text(hit[0])
    return out
