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

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from toeid.bench.logs import BenchTrial
from toeid.errors import DataError, ParameterError

__all__ = [
    "FilterKind",
    "TrialRows",
    "auto_cutoff",
    "build_rows",
    "lowpass",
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
        edge: (M,) True on samples spoiled by filter start-up at either end.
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


def lowpass(
    x: NDArray[np.float64],
    fs: float,
    cutoff: float,
    kind: FilterKind = "butter",
    *,
    deriv: int = 0,
) -> NDArray[np.float64]:
    """Zero-phase low-pass, optionally returning a time derivative.

    Args:
        x: (M,) uniformly sampled signal.
        fs: Sampling rate in [Hz].
        cutoff: Cut-off frequency in [Hz] (−6 dB for the forward-backward
            Butterworth, about −3 dB for Savitzky–Golay).
        kind: ``butter`` (4th-order Butterworth, forward-backward) or ``savgol``.
        deriv: 0, 1 or 2: derivative order of the output, in [unit/s^deriv].

    Returns:
        (M,) filtered signal or its derivative.
    """
    from scipy import signal

    dt = 1.0 / fs
    if kind == "savgol":
        window = min(savgol_window(cutoff, fs), x.size - (1 - x.size % 2))
        if window <= SAVGOL_POLYORDER:
            raise DataError(f"trial too short ({x.size} samples) for the Savitzky–Golay window")
        out = signal.savgol_filter(
            x, window, SAVGOL_POLYORDER, deriv=deriv, delta=dt, mode="interp"
        )
        return np.asarray(out, dtype=float)
    sos = signal.butter(BUTTER_ORDER, cutoff, fs=fs, output="sos")
    y = np.asarray(signal.sosfiltfilt(sos, x), dtype=float)
    for _ in range(deriv):
        y = np.gradient(y, dt)
    return y


def auto_cutoff(trials: list[BenchTrial]) -> float:
    """Default cut-off [Hz]: 15× the frequency holding 99 % of the velocity's power.

    The motion of a bench trial lives at a few hertz at most; a cut-off an order of
    magnitude above it keeps the dynamics (the regression is filtered in parallel,
    so attenuation inside the band does not bias the fit) while removing encoder
    quantisation and current noise. Clamped to [0.5 Hz, fs/8] of the slowest trial.

    Args:
        trials: The trials to fit.

    Returns:
        The cut-off frequency in [Hz].
    """
    from scipy import signal

    f99: list[float] = []
    fs_min = math.inf
    for trial in trials:
        grid, (q,) = resample_uniform(trial.t, _angle_or_integral(trial))
        dt = float(grid[1] - grid[0])
        fs = 1.0 / dt
        fs_min = min(fs_min, fs)
        v = np.gradient(q, dt)
        nper = min(v.size, max(256, int(2 ** math.ceil(math.log2(20.0 * fs)))))
        f, p = signal.welch(v - v.mean(), fs=fs, nperseg=nper)
        total = float(p.sum())
        if total > 0:
            f99.append(float(f[np.searchsorted(np.cumsum(p) / total, 0.99)]))
    base = float(np.median(f99)) if f99 else 1.0
    return float(np.clip(15.0 * base, 0.5, fs_min / 8.0))


def _angle_or_integral(trial: BenchTrial) -> NDArray[np.float64]:
    if trial.angle is not None:
        return trial.angle
    assert trial.velocity is not None
    steps = np.diff(trial.t) * 0.5 * (trial.velocity[1:] + trial.velocity[:-1])
    return np.concatenate([[0.0], np.cumsum(steps)])


def build_rows(trial: BenchTrial, *, cutoff: float, kind: FilterKind = "butter") -> TrialRows:
    """Resample a trial, filter it in parallel and differentiate (Eq. 12 regressors).

    Args:
        trial: The trial in SI units.
        cutoff: Low-pass cut-off in [Hz].
        kind: ``butter`` or ``savgol``.

    Returns:
        The filtered rows on a uniform grid.

    Raises:
        ParameterError: The cut-off is not below the Nyquist frequency.
        DataError: The trial is shorter than the filter needs.
    """
    grid, (current,) = resample_uniform(trial.t, trial.current)
    dt = float(grid[1] - grid[0])
    fs = 1.0 / dt
    if not 0 < cutoff < 0.5 * fs:
        raise ParameterError(
            f"--cutoff {cutoff:g} Hz must be between 0 and the Nyquist frequency "
            f"{0.5 * fs:g} Hz of trial '{trial.name}'"
        )
    edge_n = math.ceil(2.0 * fs / cutoff)
    if grid.size < 4 * edge_n:
        raise DataError(
            f"trial '{trial.name}' lasts {trial.duration:.3g} s, too short for a {cutoff:g} Hz "
            f"filter (needs ≥ {4 * edge_n * dt:.3g} s); raise --cutoff or log longer"
        )
    if trial.velocity is not None:
        _, (v,) = resample_uniform(trial.t, trial.velocity)
        qd = lowpass(v, fs, cutoff, kind)
        qdd = lowpass(v, fs, cutoff, kind, deriv=1)
    else:
        assert trial.angle is not None
        _, (q,) = resample_uniform(trial.t, trial.angle)
        qd = lowpass(q, fs, cutoff, kind, deriv=1)
        qdd = lowpass(q, fs, cutoff, kind, deriv=2)
    # The sign columns come from the filtered velocity and then pass the same filter.
    pos = lowpass((qd > 0).astype(float), fs, cutoff, kind)
    neg = lowpass((qd < 0).astype(float), fs, cutoff, kind)
    edge = np.zeros(grid.size, dtype=bool)
    edge[:edge_n] = True
    edge[-edge_n:] = True
    return TrialRows(
        name=trial.name,
        t=grid,
        current=lowpass(current, fs, cutoff, kind),
        qd=qd,
        qdd=qdd,
        sign_pos=pos,
        sign_neg=neg,
        edge=edge,
        dt=dt,
    )
