"""Where the free decay is: the release of the held toe, and where the swing sinks into noise."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.vibration.decay import dominant_frequency

__all__ = ["Release", "decay_end", "find_release"]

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
    the first sample moving at more than half that speed, the hold is the last stretch
    whose range over one period stays below 30 % of the largest swing. The free decay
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
    lag = max(1, round(fs / 100))
    i_peak = int(np.argmax(np.abs(x[lag:] - x[:-lag])))
    tail = slice(i_peak, None) if n - i_peak >= 16 else slice(None)
    per = 2 * math.pi / dominant_frequency(t[tail], x[tail]) * fs  # samples per period
    smooth = _moving_average(x, max(1, int(per / 6)))
    speed = np.abs(np.diff(smooth))
    i_fast = int(np.argmax(speed > 0.5 * float(speed.max())))
    w = max(3, round(per))
    if i_fast + 1 < w + 1:
        log.info("no hold before the first swing; the free decay starts at the first sample")
        return Release(0, float(t[0]), False, math.nan)
    windows = np.lib.stride_tricks.sliding_window_view(x, w)
    spread = windows.max(axis=1) - windows.min(axis=1)  # spread[k] covers x[k : k + w]
    quiet = spread < 0.3 * float(spread.max())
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
