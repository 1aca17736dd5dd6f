"""Sub-sample extrema and the paper's logarithmic decrement (Eq. 1)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import IdentificationError

__all__ = ["Extrema", "LogDecrement", "find_extrema", "leading_swings", "log_decrement"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Extrema:
    """Alternating maxima and minima of a decay, each refined below the sample spacing.

    Attributes:
        t: Times of the extrema in [s], shape (M,), increasing.
        value: Signal values at the extrema (relative to the rest value), shape (M,).
        sign: +1 for a maximum, −1 for a minimum, shape (M,), alternating.
    """

    t: FloatArray
    value: FloatArray
    sign: NDArray[np.int64]


def _refine(t: FloatArray, x: FloatArray, i: int, half: int) -> tuple[float, float]:
    """Vertex of a least-squares parabola through the samples i−half … i+half."""
    lo, hi = i - half, i + half + 1
    tt = t[lo:hi] - t[i]
    a, b, c = np.polyfit(tt, x[lo:hi], 2)
    if a == 0 or (a > 0) == (x[i] > np.mean(x[lo:hi])):
        return float(t[i]), float(x[i])
    tv = -b / (2 * a)
    if not abs(tv) <= 0.5 * (tt[-1] - tt[0]):
        return float(t[i]), float(x[i])
    return float(t[i] + tv), float(c - b * b / (4 * a))


def find_extrema(t: FloatArray, x: FloatArray, *, period: float) -> Extrema:
    """Find one maximum and one minimum per cycle, refined with a parabola.

    Peak candidates must be at least 0.7 of a period apart, which keeps noise maxima at
    high frame rates from counting as peaks; each is refined with a least-squares
    parabola over ±1/8 period (at least the 3 neighbouring samples). Extrema whose
    window would leave the record (e.g. the release instant itself) are dropped, and the
    sequence is made to alternate.

    Args:
        t: Sample times in [s], shape (N,).
        x: Signal relative to its rest value, shape (N,).
        period: Expected oscillation period in [s].

    Returns:
        The alternating extrema.
    """
    from scipy.signal import find_peaks

    fs = 1.0 / float(np.median(np.diff(t)))
    distance = max(1, int(0.7 * period * fs))
    half = max(1, round(period * fs / 8))
    found: list[tuple[float, float, int]] = []
    for sign in (1, -1):
        idx, _ = find_peaks(sign * x, distance=distance)
        for i in idx:
            if i - half < 0 or i + half >= x.size or sign * x[i] <= 0:
                continue
            ti, xi = _refine(t, x, int(i), half)
            found.append((ti, xi, sign))
    found.sort()
    merged: list[tuple[float, float, int]] = []
    for item in found:
        if merged and merged[-1][2] == item[2]:
            if abs(item[1]) > abs(merged[-1][1]):
                merged[-1] = item
            continue
        merged.append(item)
    if not merged:
        return Extrema(np.empty(0), np.empty(0), np.empty(0, dtype=np.int64))
    arr = np.array(merged)
    return Extrema(arr[:, 0].copy(), arr[:, 1].copy(), arr[:, 2].astype(np.int64))


def leading_swings(t: FloatArray, values: FloatArray, *, threshold: float, period: float) -> int:
    """How many half-cycles from the start swing clearly, before the first that does not.

    A half-cycle (extremum j to j+1) counts while its swing, half the peak-to-peak change
    (independent of the rest value), is above ``threshold`` and it lasts under 0.75 of a
    period: a longer gap means the joint stopped (dry friction holds it off the rest
    value, where noise maxima would pass for turning points).

    Args:
        t: Times of successive, alternating extrema in [s], shape (M,).
        values: Their values (signal unit), shape (M,).
        threshold: Smallest swing that counts (signal unit).
        period: Oscillation period in [s].

    Returns:
        The number of leading half-cycles, 0 … M − 1.
    """
    swing = 0.5 * np.abs(np.diff(values))
    ok = (swing > threshold) & (np.diff(t) < 0.75 * period)
    bad = np.nonzero(~ok)[0]
    return int(bad[0]) if bad.size else int(swing.size)


@dataclass(frozen=True)
class LogDecrement:
    """The paper's Eq. 1 evaluated on n cycles of one side's peaks.

    Attributes:
        n_cycles: n, the number of cycles between the first and last peak used.
        t0: Time of the first peak in [s].
        tn: Time of the n-th peak in [s].
        theta0: θ(t0) relative to the rest angle (signal unit).
        thetan: θ(tn) relative to the rest angle (signal unit).
        period: T = (tn − t0)/n in [s].
        delta: δ = ln(θ(t0)/θ(tn))/n.
        omega_n: ωn = √(4π² + δ²)/T in [rad/s].
        zeta: ζ = δ/√(4π² + δ²).
    """

    n_cycles: int
    t0: float
    tn: float
    theta0: float
    thetan: float
    period: float
    delta: float
    omega_n: float
    zeta: float

    def to_dict(self) -> dict[str, Any]:
        """Plain mapping for YAML (SI units)."""
        return asdict(self)


#: Target n·δ of the automatic choice of n: with noise on both end peaks,
#: var(δ) ∝ (1 + e^(2nδ))/n² is smallest near n·δ ≈ 1.1 (last peak ≈ first/3).
TARGET_DECAY = 1.1


def log_decrement(
    extrema: Extrema,
    *,
    side: int,
    min_amplitude: float = 0.0,
    n_cycles: int | None = None,
    unit: str = "",
) -> LogDecrement:
    """Evaluate Eq. 1 of the paper on the peaks of one side.

        T = (tn − t0)/n,  δ = ln(θ(t0)/θ(tn))/n,
        ωn = √(4π² + δ²)/T,  ζ = δ/√(4π² + δ²)

    θ must already be relative to the rest angle. Only peaks above ``min_amplitude``
    count. By default n is chosen so that n·δ ≈ 1.1, where the decrement is least noisy,
    with δ from a weighted straight-line fit of ln(peak) over all usable peaks; choosing
    n from that fit rather than stopping at the first peak below a threshold avoids
    picking end peaks that noise happened to lift.

    Args:
        extrema: Refined extrema from :func:`find_extrema`.
        side: +1 to use maxima, −1 to use minima.
        min_amplitude: Peaks at or below this (signal unit) are noise and not used.
        n_cycles: Use exactly this many cycles (capped by the usable peaks).
        unit: Unit of the signal, for messages (``rad`` or ``px``).

    Returns:
        The decrement block.

    Raises:
        IdentificationError: Fewer than two usable peaks.
    """
    mask = extrema.sign == side
    tp = extrema.t[mask]
    xp = side * extrema.value[mask]
    keep = 0
    while keep < xp.size and xp[keep] > min_amplitude:
        keep += 1
    tp, xp = tp[:keep], xp[:keep]
    if xp.size < 2:
        raise IdentificationError(
            f"log decrement needs two peaks above the noise ({min_amplitude:.3g}"
            f"{' ' + unit if unit else ''}); found "
            f"{xp.size}; the clip holds less than one full cycle of free decay"
        )
    if n_cycles is None:
        k = np.arange(xp.size)
        slope = -np.polyfit(k, np.log(xp), 1, w=xp)[0] if xp.size > 2 else 0.0
        n_cycles = round(TARGET_DECAY / slope) if slope > 0 else xp.size - 1
    n_cycles = int(min(max(n_cycles, 1), xp.size - 1))
    tp, xp = tp[: n_cycles + 1], xp[: n_cycles + 1]
    n = xp.size - 1
    period = float(tp[-1] - tp[0]) / n
    delta = math.log(xp[0] / xp[-1]) / n
    root = math.sqrt(4 * math.pi**2 + delta**2)
    return LogDecrement(
        n_cycles=n,
        t0=float(tp[0]),
        tn=float(tp[-1]),
        theta0=float(xp[0]),
        thetan=float(xp[-1]),
        period=period,
        delta=delta,
        omega_n=root / period,
        zeta=delta / root,
    )
