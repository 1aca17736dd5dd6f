"""Where the free decay is: the release of the held toe, and where the swing sinks into noise."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.vibration.decay import dominant_frequency

__all__ = ["Release", "decay_end", "early_period", "find_disturbance", "find_release"]

FloatArray = NDArray[np.float64]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Release:
    """The detected start of the free decay.

    Attributes:
        index: First sample of the free decay.
        time: Its time in [s].
        held: True when a hold (toe kept deflected, then let go) was found before it.
        hold_level: Mean signal during the hold (signal unit), NaN without a hold.
    """

    index: int
    time: float
    held: bool
    hold_level: float


def _moving_average(x: FloatArray, width: int) -> FloatArray:
    if width <= 1:
        return x.copy()
    kernel = np.ones(width) / width
    padded = np.pad(x, (width // 2, width - 1 - width // 2), mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def find_release(t: FloatArray, x: FloatArray) -> Release:
    """Find the instant the held toe is let go.

    The first swing after release is the fastest motion of the clip. Walking back from
    the first sample moving at more than 60 % of that speed, the hold is the last stretch
    whose standard deviation over one period stays below 30 % of the largest. The free decay
    starts after the last sample still within 4 noise sd of the hold level, so that no
    held sample enters the fit. Without a hold (the clip starts mid-swing) the decay
    starts at the first sample.

    Args:
        t: Sample times in [s], shape (N,).
        x: Signal (angle or displacement), shape (N,).

    Returns:
        The release.
    """
    n = x.size
    fs = 1.0 / float(np.median(np.diff(t)))
    # The frequency from the fastest motion on: a hold before it is a step whose
    # low-frequency content can outweigh a strongly damped swing. Changes over 10 ms
    # rather than one frame keep sensor noise at high frame rates from being "fastest".
    # Noise sd of one sample from the differences (robust to the swing itself).
    noise1 = float(np.median(np.abs(np.diff(x)))) / (0.6745 * math.sqrt(2))
    lag = max(1, round(fs / 100))
    raw = np.abs(x[lag:] - x[:-lag])
    # In heavy noise (or heavy damping: a short swing) single samples are not enough:
    # the release is also a step of the mean from the hold to the rest level, so use
    # the change of a 25 ms average when noise could mimic the raw 10 ms change.
    if float(raw.max()) < 8 * noise1:
        lag = max(1, round(fs / 40))
        avg = _moving_average(x, lag)
        raw = np.abs(avg[lag:] - avg[:-lag])
    i_peak = int(np.argmax(raw))
    per = early_period(t, x, i_peak) * fs  # samples per period
    # Change over 1/8 period of the smoothed signal: the first swing moves ~0.7 A in that
    # time while the noise of a smoothed difference stays far below.
    smooth = _moving_average(x, max(1, int(per / 6)))
    step = max(1, round(per / 8))
    change = np.abs(smooth[step:] - smooth[:-step])
    i_fast = min(int(np.argmax(change > 0.6 * float(change.max()))) + step, n - 1)
    w = max(3, round(per))
    if i_fast + 1 < w + 1:
        log.info("no hold before the first swing; the free decay starts at the first sample")
        return Release(0, float(t[0]), False, math.nan)
    windows = np.lib.stride_tricks.sliding_window_view(x, w)
    spread = windows.max(axis=1) - windows.min(axis=1)  # spread[k] covers x[k : k + w]
    # Quiet: a small standard deviation over the window (less noise-driven than the range).
    sd = windows.std(axis=1)
    quiet = sd < 0.3 * float(sd.max())
    k = i_fast - w + 1  # window ending at i_fast
    while k >= 0 and not quiet[k]:
        k -= 1
    if k < 1 or not quiet[k - 1]:
        log.info("no hold before the first swing; the free decay starts at the first sample")
        return Release(0, float(t[0]), False, math.nan)
    k0 = k
    while k0 > 0 and quiet[k0 - 1] and k - k0 < 4 * w:  # the last few periods of the hold
        k0 -= 1
    hold = x[k0 : k + w]
    level = float(np.median(hold))
    # Noise of the hold: robust sd of the differences, or of the values when most
    # differences are exactly zero (an encoder repeating still pixels). A held sample
    # taken for a moving one would sit ½·ωn²·A·τ² off the model, so err on the wide
    # side: at least 0.5 % of the swing (which skips under 3 ms of true decay).
    noise = max(
        float(np.median(np.abs(np.diff(hold)))) / (0.6745 * math.sqrt(2)),
        float(np.median(np.abs(hold - level))) / 0.6745,
    )
    tol = max(4.0 * noise, 0.005 * float(spread.max()))
    inside = np.abs(x[k : i_fast + 1] - level) <= tol
    last_held = k + int(np.nonzero(inside)[0].max()) if np.any(inside) else k + w - 1
    start = min(last_held + 1, n - 1)
    return Release(start, float(t[start]), True, level)


def early_period(t: FloatArray, x: FloatArray, start: int) -> float:
    """Oscillation period from the first third of the record after ``start``.

    The large early swings dominate there; a later disturbance (the toe grabbed or the
    rig moved at the end of the clip) would otherwise pull the spectral peak.

    Args:
        t: Sample times in [s], shape (N,).
        x: Signal, shape (N,).
        start: First sample to look at.

    Returns:
        The period in [s].
    """
    n = x.size - start
    if n < 16:
        return 2 * math.pi / dominant_frequency(t, x)
    m = min(n, max(64, n // 3))
    return 2 * math.pi / dominant_frequency(t[start : start + m], x[start : start + m])


def find_disturbance(t: FloatArray, x: FloatArray, *, start: int, period: float) -> int | None:
    """First sample where the free decay is disturbed (toe touched, rig moved).

    A free decay keeps a constant mean over any one-period window and never grows.
    The decay is declared over at the first one-period window whose mean leaves the
    rest level by more than a quarter of the initial swing, or at the first window of
    two periods (at least 8 samples) whose RMS about its mean exceeds 1.3 × the RMS two
    periods earlier plus a tenth of the initial RMS (RMS rather than range: noise
    barely moves it). Both thresholds add a margin for the noise, taken as the RMS of
    the quietest window.

    Args:
        t: Sample times in [s], shape (N,).
        x: Signal, shape (N,).
        start: First sample of the free decay.
        period: Oscillation period in [s].

    Returns:
        The first sample of the disturbed window (exclusive end of the free decay),
        or None if the decay is undisturbed.
    """
    fs = 1.0 / float(np.median(np.diff(t)))
    w = max(3, round(period * fs))
    seg = x[start:]
    if seg.size < 3 * w:
        return None
    windows = np.lib.stride_tricks.sliding_window_view(seg, w)
    mean = windows.mean(axis=1)
    half = w // 2
    # Rest level: median window mean over the first half (a late disturbance is a minority).
    rest = float(np.median(mean[half : max(half + w, mean.size // 2)]))
    a0 = 0.5 * float(np.ptp(windows[0]))
    big = max(8, 2 * w)
    long = np.lib.stride_tricks.sliding_window_view(seg, min(big, seg.size))
    rms = long.std(axis=1)
    noise = float(rms.min())  # the quietest stretch: noise, or the end of the decay
    shifted = np.abs(mean - rest) > 0.25 * a0 + 4.0 * noise / math.sqrt(w)
    shifted[:half] = False  # windows that still hold the release
    if seg.size >= 2 * big:
        grown = np.zeros(mean.size, dtype=bool)
        grows = rms[big:] > 1.3 * rms[:-big] + 0.1 * rms[0] + noise
        grown[big : big + grows.size] = grows[: max(mean.size - big, 0)]
        shifted |= grown
    bad = np.nonzero(shifted)[0]
    if bad.size == 0:
        return None
    return start + int(bad[0])


def decay_end(
    t_extrema: FloatArray, amplitude: FloatArray, *, noise_sd: float, period: float
) -> float | None:
    """Time where the swing sinks into the noise.

    Args:
        t_extrema: Times of successive extrema in [s], shape (M,).
        amplitude: Their distance from the rest value (signal unit), shape (M,).
        noise_sd: Noise standard deviation (signal unit).
        period: Oscillation period in [s].

    Returns:
        Half a period after the last extremum still above 3 noise sd before the first one
        below it, or None if the decay never sinks into the noise.
    """
    below = np.nonzero(np.abs(amplitude) <= 3.0 * noise_sd)[0]
    if below.size == 0:
        return None
    first = int(below[0])
    if first == 0:
        return float(t_extrema[0]) + 0.5 * period
    return float(t_extrema[first - 1]) + 0.5 * period
