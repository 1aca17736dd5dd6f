"""Sub-sample extrema and the paper's logarithmic decrement (Eq. 1)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from toeid.errors import IdentificationError
from toeid.vibration.relations import damped_omega, zeta_from_decrement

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


def _refine_all(
    t: FloatArray, x: FloatArray, idx: NDArray[np.int64], half: int
) -> tuple[FloatArray, FloatArray]:
    """Vertices of least-squares parabolas through the samples i−half … i+half, all at once.

    The normal equations of each window are summed in one array operation; a window
    whose parabola opens the wrong way, or whose vertex leaves it, keeps its sample.
    """
    offsets = np.arange(-half, half + 1)
    win = idx[:, None] + offsets[None, :]
    tt = t[win] - t[idx][:, None]
    xx = x[win]
    s = [np.sum(tt**k, axis=1) for k in range(5)]
    sy = [np.sum(xx * tt**k, axis=1) for k in range(3)]
    normal = np.stack(
        [
            np.stack([s[4], s[3], s[2]], axis=-1),
            np.stack([s[3], s[2], s[1]], axis=-1),
            np.stack([s[2], s[1], s[0]], axis=-1),
        ],
        axis=-2,
    )
    rhs = np.stack([sy[2], sy[1], sy[0]], axis=-1)
    coef = np.linalg.solve(normal, rhs[..., None])[..., 0]
    a, b, c = coef[:, 0], coef[:, 1], coef[:, 2]
    t_out, x_out = t[idx].astype(float), x[idx].astype(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        tv = -b / (2 * a)
        xv = c - b * b / (4 * a)
    is_max = x[idx] > xx.mean(axis=1)
    ok = (a != 0) & ((a > 0) != is_max) & (np.abs(tv) <= 0.5 * (tt[:, -1] - tt[:, 0]))
    ok &= np.isfinite(tv) & np.isfinite(xv)
    t_out[ok] = t[idx][ok] + tv[ok]
    x_out[ok] = xv[ok]
    return t_out, x_out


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
    from toeid.vibration.windows import peaks_apart

    fs = 1.0 / float(np.median(np.diff(t)))
    distance = max(1, int(0.7 * period * fs))
    half = max(1, round(period * fs / 8))
    found: list[tuple[float, float, int]] = []
    for sign in (1, -1):
        idx = peaks_apart(sign * x, distance)
        idx = idx[(idx - half >= 0) & (idx + half < x.size)]
        idx = idx[sign * x[idx] > 0]
        if idx.size == 0:
            continue
        ti, xi = _refine_all(t, x, idx.astype(np.int64), half)
        found.extend(zip(ti.tolist(), xi.tolist(), [sign] * idx.size, strict=True))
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


def leading_swings(
    t: FloatArray,
    values: FloatArray,
    *,
    threshold: float,
    period: float,
    samples: FloatArray | None = None,
) -> int:
    """How many half-cycles from the start swing clearly, before the first that does not.

    A half-cycle (extremum j to j+1) counts while its swing, half the peak-to-peak change
    (independent of the rest value), is above ``threshold`` and it lasts under 0.75 of a
    period: a longer gap means the joint stopped (dry friction holds it off the rest
    value, where noise maxima would pass for turning points). Given the ``samples``, a
    half-cycle over missing samples (frames lost or bridged, left out of the fit) may
    last longer: its turning points went missing with the samples, not the swing.

    Args:
        t: Times of successive, alternating extrema in [s], shape (M,).
        values: Their values (signal unit), shape (M,).
        threshold: Smallest swing that counts (signal unit).
        period: Oscillation period in [s].
        samples: The measured samples' times [s] the extrema were found in, if the
            record may have gaps.

    Returns:
        The number of leading half-cycles, 0 … M − 1.
    """
    swing = 0.5 * np.abs(np.diff(values))
    short = np.diff(t) < 0.75 * period
    if samples is not None and samples.size >= 2:
        dt = np.diff(samples)
        gap_at = samples[:-1][dt > 1.5 * float(np.median(dt))]  # sample before each gap
        # A gap starts inside half-cycle j when t[j] ≤ gap < t[j + 1].
        short |= np.searchsorted(gap_at, t[1:]) - np.searchsorted(gap_at, t[:-1]) > 0
    ok = (swing > threshold) & short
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
    zeta = zeta_from_decrement(delta)
    return LogDecrement(
        n_cycles=n,
        t0=float(tp[0]),
        tn=float(tp[-1]),
        theta0=float(xp[0]),
        thetan=float(xp[-1]),
        period=period,
        delta=delta,
        omega_n=2 * math.pi / period / damped_omega(1.0, zeta),
        zeta=zeta,
    )
