"""Rates and accelerations of sampled columns: a C² cubic spline, or a Savitzky–Golay fit."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from toeid.errors import DataError

__all__ = ["derivatives"]

F64 = NDArray[np.float64]


def derivatives(values: F64, t: F64, window: float | None) -> tuple[F64, F64, F64]:
    """Position, rate and acceleration of each column.

    Without a window: a C² cubic spline (exact for smooth planned data, any sampling).
    With one: a cubic Savitzky–Golay fit over ``window`` seconds and its own derivatives
    (uniform sampling only), so noise is not re-amplified by a spline through it.

    Args:
        values: (N, k) columns.
        t: (N,) strictly increasing times [s].
        window: Savitzky–Golay window [s], or ``None`` for the spline.

    Returns:
        (N, k) positions, rates [1/s] and accelerations [1/s²] of the columns.

    Raises:
        DataError: A window on non-uniform sampling, or one outside 5 samples … N.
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
