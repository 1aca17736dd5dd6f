"""From a trial's samples to regression rows: resampling, parallel filtering, derivatives.

Logs are often sampled unevenly (jitter, mixed 10/12 ms steps). Every signal is first
interpolated onto a uniform grid whose step is the median logged step, using the
logged timestamps; derivatives are then taken on that grid, so their time scale is
the real one. A zero-phase low-pass (Butterworth forward-backward, or a
Savitzky–Golay smoother) is applied identically to the current and to every column
of the regressor of Eq. 12 — θ̈, θ̇ and sgn(θ̇), plus the asymmetric-Coulomb and
offset columns — ("parallel filtering"), so filtering the current does not smear
Coulomb steps into the viscous term.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toeid.bench.logs import BenchTrial
from toeid.bench.timebase import mark_gaps
from toeid.errors import DataError, ParameterError

__all__ = [
    "FilterKind",
    "TrialRows",
    "UniformTrial",
    "auto_cutoff",
    "build_rows",
    "lowpass",
    "resample_trial",
    "resample_uniform",
    "savgol_window",
]

FilterKind = Literal["butter", "savgol"]
BUTTER_ORDER = 4
SAVGOL_POLYORDER = 3


@dataclass(frozen=True)
class TrialRows:
    """One trial's filtered signals on a uniform grid, before the dead zone.

    Attributes:
        name: Trial label.
        t: (M,) uniform time grid in [s].
        current: (M,) filtered current [A or raw].
        qd: (M,) filtered velocity θ̇ in [rad/s].
        qdd: (M,) filtered acceleration θ̈ in [rad/s²].
        sign_pos: (M,) filtered indicator of θ̇ > 0 (0…1).
        sign_neg: (M,) filtered indicator of θ̇ < 0 (0…1).
        edge: (M,) True on samples spoiled by filter start-up at either end, or
            interpolated across a long logging gap.
        dt: Grid step in [s] (median of the logged steps).
    """

    name: str
    t: NDArray[np.float64]
    current: NDArray[np.float64]
    qd: NDArray[np.float64]
    qdd: NDArray[np.float64]
    sign_pos: NDArray[np.float64]
    sign_neg: NDArray[np.float64]
    edge: NDArray[np.bool_]
    dt: float

    @property
    def sign(self) -> NDArray[np.float64]:
        """(M,) filtered sgn(θ̇) = indicator(θ̇ > 0) − indicator(θ̇ < 0)."""
        return self.sign_pos - self.sign_neg


def resample_uniform(
    t: NDArray[np.float64], *signals: NDArray[np.float64]
) -> tuple[NDArray[np.float64], list[NDArray[np.float64]]]:
    """Interpolate signals linearly onto a uniform grid with the median logged step.

    Args:
        t: (N,) strictly increasing time in [s].
        *signals: (N,) arrays sampled at ``t``.

    Returns:
        The (M,) uniform grid in [s] and the signals on it.
    """
    dt = float(np.median(np.diff(t)))
    n = math.floor((t[-1] - t[0]) / dt + 1e-9) + 1
    grid = t[0] + dt * np.arange(n)
    return grid, [np.interp(grid, t, s) for s in signals]


def savgol_window(cutoff: float, fs: float, polyorder: int = SAVGOL_POLYORDER) -> int:
    """Odd Savitzky–Golay window whose −3 dB frequency is about ``cutoff``.

    Uses Schafer's approximation f_c ≈ (N+1)/(3.2·M − 4.6)·fs/2 for half-width M
    and even polynomial order N (R. W. Schafer, "What is a Savitzky–Golay filter?",
    IEEE Signal Processing Magazine, 2011); an odd order has the response of the
    even order below it.

    Args:
        cutoff: Wanted −3 dB frequency in [Hz].
        fs: Sampling rate in [Hz].
        polyorder: Polynomial order.

    Returns:
        The window length 2M+1 in samples.
    """
    even = polyorder - polyorder % 2
    half = ((even + 1) * fs / (2.0 * cutoff) + 4.6) / 3.2
    return 2 * max(round(half), polyorder // 2 + 2) + 1


@functools.lru_cache(maxsize=64)
def _butter_sos(cutoff: float, fs: float) -> NDArray[np.float64]:
    from scipy import signal

    return np.asarray(signal.butter(BUTTER_ORDER, cutoff, fs=fs, output="sos"), dtype=float)


def lowpass(
    x: NDArray[np.float64],
    fs: float,
    cutoff: float,
    kind: FilterKind = "butter",
    *,
    deriv: int = 0,
) -> NDArray[np.float64]:
    """Zero-phase low-pass along the last axis, optionally returning a time derivative.

    Args:
        x: (..., M) uniformly sampled signal(s).
        fs: Sampling rate in [Hz].
        cutoff: Cut-off frequency in [Hz] (−6 dB for the forward-backward
            Butterworth, about −3 dB for Savitzky–Golay).
        kind: ``butter`` (4th-order Butterworth, forward-backward) or ``savgol``.
        deriv: 0, 1 or 2: derivative order of the output, in [unit/s^deriv].

    Returns:
        (..., M) filtered signal(s) or their derivative.
    """
    return _smooth(x, fs, cutoff, kind, deriv)[deriv]


def _smooth(
    x: NDArray[np.float64], fs: float, cutoff: float, kind: FilterKind, max_deriv: int
) -> list[NDArray[np.float64]]:
    """Filtered signal and its derivatives up to ``max_deriv`` (one filter pass for butter)."""
    from scipy import signal

    dt = 1.0 / fs
    n = x.shape[-1]
    if kind == "savgol":
        window = min(savgol_window(cutoff, fs), n - (1 - n % 2))
        if window <= SAVGOL_POLYORDER:
            raise DataError(
                f"trial too short ({n} samples) for the Savitzky–Golay window; raise "
                "the cut-off (cutoff=HZ) or use filter='butter'"
            )
        return [
            np.asarray(
                signal.savgol_filter(x, window, SAVGOL_POLYORDER, deriv=d, delta=dt, mode="interp"),
                dtype=float,
            )
            for d in range(max_deriv + 1)
        ]
    out = [np.asarray(signal.sosfiltfilt(_butter_sos(float(cutoff), float(fs)), x), dtype=float)]
    for _ in range(max_deriv):
        out.append(np.gradient(out[-1], dt, axis=-1))
    return out


def auto_cutoff(trials: Sequence[UniformTrial]) -> float:
    """Default cut-off [Hz]: 15× the frequency holding 99 % of the velocity's power.

    The motion of a bench trial lives at a few hertz at most; a cut-off an order of
    magnitude above it keeps the dynamics (the regression is filtered in parallel,
    so attenuation inside the band does not bias the fit) while removing encoder
    quantisation and current noise. Clamped to [0.5 Hz, fs/8] of the slowest trial.

    Args:
        trials: The resampled trials to fit (:func:`resample_trial`).

    Returns:
        The cut-off frequency in [Hz].
    """
    from scipy import signal

    f99: list[float] = []
    fs_min = math.inf
    for trial in trials:
        fs = 1.0 / trial.dt
        fs_min = min(fs_min, fs)
        v = trial.motion if trial.is_velocity else np.gradient(trial.motion, trial.dt)
        nper = min(v.size, max(256, 2 ** math.ceil(math.log2(20.0 * fs))))
        f, p = signal.welch(v - v.mean(), fs=fs, nperseg=nper)
        total = float(p.sum())
        if total > 0:
            f99.append(float(f[np.searchsorted(np.cumsum(p) / total, 0.99)]))
    base = float(np.median(f99)) if f99 else 1.0
    return float(np.clip(15.0 * base, 0.5, fs_min / 8.0))


@dataclass(frozen=True)
class UniformTrial:
    """A trial interpolated onto a uniform grid (the step is the median logged step).

    Attributes:
        name: Trial label.
        t: (M,) uniform grid in [s].
        current: (M,) current [A or raw].
        motion: (M,) angle [rad], or velocity [rad/s] when ``is_velocity``.
        is_velocity: Whether ``motion`` is the logged velocity.
        duration: Logged time span in [s].
        gaps: (start, end) times in [s] of logged steps longer than 5 median steps.
    """

    name: str
    t: NDArray[np.float64]
    current: NDArray[np.float64]
    motion: NDArray[np.float64]
    is_velocity: bool
    duration: float
    gaps: tuple[tuple[float, float], ...] = ()

    def long_gaps(self, cutoff: float) -> list[tuple[float, float]]:
        """Gaps long enough to matter at ``cutoff`` [Hz]: longer than 0.1/cutoff too."""
        return [(a, b) for a, b in self.gaps if b - a > 0.1 / cutoff]

    @property
    def dt(self) -> float:
        """Grid step in [s]."""
        return float(self.t[1] - self.t[0])


def resample_trial(trial: BenchTrial) -> UniformTrial:
    """Interpolate a trial's current and angle (or velocity) onto its uniform grid."""
    is_velocity = trial.velocity is not None
    motion = trial.velocity if trial.velocity is not None else trial.angle
    assert motion is not None
    grid, (current, moved) = resample_uniform(trial.t, trial.current, motion)
    spans = tuple(
        (float(trial.t[k]), float(trial.t[k + 1])) for k in np.flatnonzero(mark_gaps(trial.t))
    )
    return UniformTrial(
        name=trial.name,
        t=grid,
        current=current,
        motion=moved,
        is_velocity=is_velocity,
        duration=trial.duration,
        gaps=spans,
    )


def build_rows(
    trial: BenchTrial | UniformTrial, *, cutoff: float, kind: FilterKind = "butter"
) -> TrialRows:
    """Resample a trial, filter it in parallel and differentiate (Eq. 12 regressors).

    Args:
        trial: The trial in SI units, or already resampled (:func:`resample_trial`).
        cutoff: Low-pass cut-off in [Hz].
        kind: ``butter`` or ``savgol``.

    Returns:
        The filtered rows on a uniform grid.

    Raises:
        ParameterError: The cut-off is not below the Nyquist frequency.
        DataError: The trial is shorter than the filter needs.
    """
    uniform = trial if isinstance(trial, UniformTrial) else resample_trial(trial)
    grid, current, motion = uniform.t, uniform.current, uniform.motion
    dt = uniform.dt
    fs = 1.0 / dt
    if not 0 < cutoff < 0.5 * fs:
        raise ParameterError(
            f"cutoff={cutoff:g} Hz must be between 0 and the Nyquist frequency "
            f"{0.5 * fs:g} Hz of trial '{trial.name}'"
        )
    edge_n = math.ceil(2.0 * fs / cutoff)
    if grid.size < 4 * edge_n:
        raise DataError(
            f"trial '{trial.name}' lasts {trial.duration:.3g} s, too short for a {cutoff:g} Hz "
            f"filter (needs ≥ {4 * edge_n * dt:.3g} s); raise the cut-off (cutoff=HZ) or log longer"
        )
    first = 0 if uniform.is_velocity else 1  # derivative order of θ̇ from the motion
    if kind == "butter":
        # One pass over current and motion together; derivatives of the filtered motion.
        both = _smooth(np.stack([current, motion]), fs, cutoff, kind, first + 1)
        current_f = both[0][0]
        qd, qdd = both[first][1], both[first + 1][1]
    else:
        current_f = lowpass(current, fs, cutoff, kind)
        derivs = _smooth(motion, fs, cutoff, kind, first + 1)
        qd, qdd = derivs[first], derivs[first + 1]
    # The sign columns come from the filtered velocity and then pass the same filter.
    pos, neg = lowpass(np.stack([qd > 0, qd < 0]).astype(float), fs, cutoff, kind)
    edge = np.zeros(grid.size, dtype=bool)
    edge[:edge_n] = True
    edge[-edge_n:] = True
    # Interpolation across a long logging gap invents data; leave it and the filter's
    # transient on either side out of the fit.
    margin = edge_n * dt
    for start, end in uniform.long_gaps(cutoff):
        edge |= (grid > start - margin) & (grid < end + margin)
    return TrialRows(
        name=trial.name,
        t=grid,
        current=current_f,
        qd=qd,
        qdd=qdd,
        sign_pos=pos,
        sign_neg=neg,
        edge=edge,
        dt=dt,
    )
