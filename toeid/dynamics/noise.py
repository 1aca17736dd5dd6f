"""Noise in a joints file's columns, and whether their second derivative survives it.

Accelerations (and so the torques and energy of Eq. 11) come from differentiating each
column twice; white noise of sd σ on a column sampled every Δt becomes acceleration noise
of sd g·σ/Δt², with g = 6 for the C² cubic spline (2 mrad at 1 kHz: 12,000 rad/s²) and
far less after a Savitzky–Golay window. A column's σ is estimated from its scatter about
a local cubic: at each sample the combination of 5 neighbours that cancels every cubic
(unit norm, any sampling) leaves a smooth motion at ~0 and white noise at sd σ; the
median absolute value (×1.4826) ignores the few samples where the motion's acceleration
jumps (contact switches, toe impacts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.dynamics.derivatives import derivatives
from toeid.errors import DataError

__all__ = [
    "MIN_ROWS",
    "NOISE_LIMITS",
    "NoiseLimits",
    "acceleration_gain",
    "check_noise",
    "column_noise",
]

F64 = NDArray[np.float64]

#: Fewest rows whose noise :func:`column_noise` can tell: N rows leave N − 4 residuals
#: about local cubics, and the median of 21 gives σ within about ±25 % (1 sd: 1.17/√21),
#: so a column at half the noise limit is not taken for one above it (4 sd off).
MIN_ROWS = 25

#: A column's scatter up to this many float64 roundings of its values counts as none.
ROUNDING = 1e3


@dataclass(frozen=True)
class NoiseLimits:
    """When a column's acceleration counts as noise.

    Attributes:
        max_noise_to_signal: Largest acceleration noise sd over the motion's RMS
            acceleration accepted [1]. With 2 mrad on the right knee of the shipped walk
            at 1 kHz, smoothed over 51, 41 and 31 samples, shares of 0.35, 0.59 and 1.17
            put ∫|P| 0.44 %, 1.6 % and 5.2 % high (1319.7, 1334.9, 1382.2 J for 1314.0 J).
        floor_fraction: A column's motion counts as at least this fraction of the
            largest RMS acceleration among the columns of its unit [1], so a joint held
            still is not refused for noise no torque feels.
        gravity: The pelvis's linear accelerations count as at least gravity's [m/s²]
            in that scale: the torques feel a − g, so noise well below g is no matter.
        window_samples: Savitzky–Golay windows [samples] tried, smallest first, for the
            window a refusal suggests.
    """

    max_noise_to_signal: float = 0.5
    floor_fraction: float = 0.05
    gravity: float = 9.81
    window_samples: tuple[int, ...] = (5, 7, 9, 11, 15, 21, 31, 41, 51, 71, 101, 151, 201)


NOISE_LIMITS = NoiseLimits()


def column_noise(t: F64, x: F64) -> F64:
    """Sd of each column's white noise, from its scatter about local cubics.

    The combination of 5 neighbours that cancels every cubic is the 4th divided
    difference, w_j ∝ 1/∏_{i≠j}(t_j − t_i); scaled to unit norm it carries white noise
    at its own sd.

    Args:
        t: (N,) strictly increasing times [s], N ≥ 5.
        x: (N,) or (N, k) values.

    Returns:
        () or (k,) σ in the columns' units (0 for a column cubic over every 5 samples).
    """
    half = 2
    rows = np.arange(half, t.size - half)[:, None] + np.arange(-half, half + 1)[None, :]
    tt = t[rows]
    tt = (tt - tt[:, half : half + 1]) / (tt[:, -1:] - tt[:, :1])
    gaps = tt[:, :, None] - tt[:, None, :]  # (M, 5, 5)
    gaps[:, np.arange(5), np.arange(5)] = 1.0
    weights = 1.0 / np.prod(gaps, axis=2)
    weights /= np.linalg.norm(weights, axis=1, keepdims=True)
    residual = np.einsum("mk,mk...->m...", weights, x[rows])
    return np.asarray(1.4826 * np.median(np.abs(residual), axis=0), dtype=np.float64)


def acceleration_gain(step: float, window: float | None) -> float:
    """Acceleration noise sd per unit of white noise on a uniform grid, ×step² [1].

    The sum of squares of the second derivative of a unit impulse: the spline's
    (``window`` ``None``) or the cubic Savitzky–Golay fit's over ``window`` seconds.

    Args:
        step: Sample step [s].
        window: Smoothing window [s], or ``None``.

    Returns:
        g such that the acceleration noise is g·σ/step².
    """
    span = 5 if window is None else round(window / step) | 1
    n = 4 * max(span, 21) + 1
    impulse = np.zeros((n, 1))
    impulse[n // 2] = 1.0
    acc = derivatives(impulse, np.arange(n, dtype=np.float64) * step, window)[2]
    return float(np.sqrt(np.sum(acc**2))) * step**2


def check_noise(
    names: list[str],
    units: list[str],
    values: F64,
    acc: F64,
    t: F64,
    smooth: float | None,
    *,
    path: str,
    limits: NoiseLimits = NOISE_LIMITS,
) -> None:
    """Refuse a column whose acceleration is dominated by its noise.

    Args:
        names: Each column's name as the file spells it.
        units: Each column's SI unit (``rad``, ``m``); columns of a unit share a scale.
        values: (N, k) the columns as read [SI].
        acc: (N, k) their second derivatives as computed (with ``smooth``) [SI/s²].
        t: (N,) times [s].
        smooth: The Savitzky–Golay window used [s], or ``None``.
        path: The file, for messages.
        limits: The thresholds.

    Raises:
        DataError: Names the worst column, its noise, the acceleration noise it makes
            and the motion's, and a ``smooth=`` window that brings it below the limit.
    """
    if t.size < 5:
        return
    step = float(np.median(np.diff(t)))
    gain = acceleration_gain(step, smooth) / step**2
    sigma = column_noise(t, values)
    # scatter within float64's rounding of the values is arithmetic, not a sensor's noise
    # (a joint held still scatters 1.6e-16 rad about its cubics)
    sigma[sigma <= ROUNDING * np.finfo(np.float64).eps * np.abs(values).max(axis=0)] = 0.0
    noise = sigma * gain
    rms = np.sqrt(np.mean(acc**2, axis=0))
    motion = np.sqrt(np.maximum(rms**2 - noise**2, 0.0))
    # the scale of each unit's motion, from the columns whose motion outweighs their noise
    # (a noise-dominated column's motion estimate is the leftover of two large numbers)
    floor = np.zeros_like(motion)
    for unit in set(units):
        mine = np.array([u == unit for u in units])
        clear = motion[mine & (noise < motion)]
        scale = max(clear.max(initial=0.0), limits.gravity if unit == "m" else 0.0)
        floor[mine] = limits.floor_fraction * scale
    share = noise / np.maximum(np.maximum(motion, floor), 1e-300)
    k = int(np.argmax(share))
    if share[k] <= limits.max_noise_to_signal:
        return
    unit = units[k]
    used = "" if smooth is None else f" after smooth={smooth:g}"
    fix = _smoothing(values[:, k], float(sigma[k]), float(floor[k]), step, smooth, limits)
    if fix is None:
        against = f"{max(motion[k], floor[k]):.3g} {unit}/s² of motion"
        advice = (
            f"no smoothing window up to {limits.window_samples[-1]} samples brings it below "
            "the motion: the column holds no usable motion (check its sensor and unit)"
        )
    else:
        window, span, seen = fix
        against = f"about {seen:.3g} {unit}/s² of motion (smoothed over {window:.3g} s)"
        advice = (
            f"smooth it before differentiating: try smooth={window:.3g} (a Savitzky–Golay "
            f"window of {span} samples; it needs uniform sampling)"
        )
    raise DataError(
        f"{path}: column {names[k]!r} is mostly noise once differentiated: its noise of "
        f"about {sigma[k]:.2g} {unit} (scatter about a local cubic) makes {noise[k]:.3g} "
        f"{unit}/s² of acceleration noise at the log's {step:.3g} s step{used}, against "
        f"{against}, so its torques and energy would be noise "
        f"({int(np.count_nonzero(share > limits.max_noise_to_signal))} such column(s)); "
        f"{advice}"
    )


def _smoothing(
    x: F64, sigma: float, floor: float, step: float, smooth: float | None, limits: NoiseLimits
) -> tuple[float, int, float] | None:
    """The smallest tried window above the one used that passes the check.

    Returns:
        The window [s], its samples and the motion's RMS acceleration it leaves, or
        ``None`` when no tried window passes.
    """
    from scipy.signal import savgol_filter

    used = 0 if smooth is None else round(smooth / step) | 1
    for span in limits.window_samples:
        if span > x.size:
            break
        if span <= used:
            continue
        window = span * step
        acc = np.asarray(savgol_filter(x, span, 3, deriv=2, delta=step))
        noise = sigma * acceleration_gain(step, window) / step**2
        motion = np.sqrt(max(float(np.mean(acc**2)) - noise**2, 0.0))
        if noise <= limits.max_noise_to_signal * max(motion, floor, 1e-300):
            return window, span, motion
    return None
