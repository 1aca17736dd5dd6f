"""Where the free decay is: the release of the held toe, and where the swing sinks into noise."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from toeid.vibration.decay import dominant_frequency
from toeid.vibration.decrement import leading_swings

__all__ = [
    "Release",
    "decay_end",
    "early_period",
    "find_disturbance",
    "find_release",
    "sunk_index",
    "window_stats",
]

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
        hold_sd: Noise standard deviation of the held samples (signal unit), NaN without
            a hold.
    """

    index: int
    time: float
    held: bool
    hold_level: float
    hold_sd: float = math.nan


def _moving_average(x: FloatArray, width: int) -> FloatArray:
    """Centred moving average of ``width`` samples (edges padded), O(N) via a cumulative sum."""
    if width <= 1:
        return x.copy()
    padded = np.pad(x - x[0], (width // 2, width - 1 - width // 2), mode="edge")
    c = np.concatenate(([0.0], np.cumsum(padded)))
    return np.asarray((c[width:] - c[:-width]) / width + x[0], dtype=float)


def window_stats(x: FloatArray, width: int) -> tuple[FloatArray, FloatArray]:
    """Mean and standard deviation of every window ``x[k : k + width]``, O(N).

    Cumulative sums of the signal and its square about the median (which keeps the
    cancellation error far below the noise); a sliding-window view would cost
    O(N·width) time and, for ``std``, memory.

    Args:
        x: Signal, shape (N,).
        width: Window length in samples (≤ N).

    Returns:
        (mean, sd), each shape (N − width + 1,).
    """
    centre = float(np.median(x))
    y = x - centre
    c1 = np.concatenate(([0.0], np.cumsum(y)))
    c2 = np.concatenate(([0.0], np.cumsum(y * y)))
    mean = (c1[width:] - c1[:-width]) / width
    var = (c2[width:] - c2[:-width]) / width - mean**2
    return mean + centre, np.sqrt(np.maximum(var, 0.0))


def _window_range(x: FloatArray, width: int) -> FloatArray:
    """Range (max − min) of every window ``x[k : k + width]``, O(N) (van Herk filters)."""
    from toeid.vibration.windows import window_range

    return window_range(x, width)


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
    lag = max(1, min(round(fs / 100), n // 8))
    raw = np.abs(x[lag:] - x[:-lag])
    # In heavy noise (or heavy damping: a short swing) single samples are not enough:
    # the release is also a step of the mean from the hold to the rest level, so use
    # the change of a 25 ms average when noise could mimic the raw 10 ms change.
    if float(raw.max()) < 8 * noise1:
        lag = max(1, min(round(fs / 40), n // 8))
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
    if i_fast + 1 < w + 1 or w >= n:
        return _short_hold(t, x, i_fast, per)
    spread = _window_range(x, w)  # spread[k] covers x[k : k + w]
    # Quiet: a small standard deviation over the window (less noise-driven than the range).
    _, sd = window_stats(x, w)
    quiet = sd < 0.3 * float(sd.max())
    k = i_fast - w + 1  # window ending at i_fast
    while k >= 0 and not quiet[k]:
        k -= 1
    if k < 1 or not quiet[k - 1]:
        return _short_hold(t, x, i_fast, per)
    k0 = k
    while k0 > 0 and quiet[k0 - 1] and k - k0 < 4 * w:  # the last few periods of the hold
        k0 -= 1
    hold = x[k0 : k + w]
    level = float(np.median(hold))
    # Noise of the hold: robust sd of the differences, or of the values when most
    # differences are exactly zero (an encoder repeating still pixels). A held sample
    # taken for a moving one would sit ½·ωn²·A·τ² off the model, so err on the wide
    # side: at least 0.5 % of the swing (which skips under 3 ms of true decay).
    noise = _hold_noise(hold, level)
    tol = max(4.0 * noise, 0.005 * float(spread.max()))
    inside = np.abs(x[k : i_fast + 1] - level) <= tol
    last_held = k + int(np.nonzero(inside)[0].max()) if np.any(inside) else k + w - 1
    start = min(last_held + 1, n - 1)
    return Release(start, float(t[start]), True, level, noise)


def _hold_noise(hold: FloatArray, level: float) -> float:
    """Noise sd of held samples (see :func:`find_release`)."""
    return max(
        float(np.median(np.abs(np.diff(hold)))) / (0.6745 * math.sqrt(2)),
        float(np.median(np.abs(hold - level))) / 0.6745,
    )


def _short_hold(t: FloatArray, x: FloatArray, i_fast: int, per: float) -> Release:
    """The release after a hold shorter than a period, as a slow toe shows one.

    A ball on a string (1 Hz) held for 0.3 s holds for a third of a period: too short
    for the windowed test of :func:`find_release`. The record then opens with a still
    stretch: a tenth of a period (8 samples at least) before the first fast swing that
    stays within 5 noise sd of its median, the noise taken from the stretch's second
    differences about their median (a turning point's curvature is no noise). A swing
    stays that still about a turning point only where its noise hides the curvature.
    Without one, the free decay starts at the first sample.
    """
    m = max(8, round(per / 10))
    if i_fast > m:
        head = x[:m]
        d2 = np.diff(head, 2)
        noise = float(np.median(np.abs(d2 - np.median(d2)))) / (0.6745 * math.sqrt(6))
        level = float(np.median(head))
        tol = max(5.0 * noise, 0.0025 * float(np.ptp(x[: i_fast + 1])))
        if float(np.abs(head - level).max()) <= tol:
            moved = np.nonzero(np.abs(x[m : i_fast + 1] - level) > tol)[0]
            start = m + int(moved[0]) if moved.size else i_fast
            hold = x[:start]
            level = float(np.median(hold))
            return Release(start, float(t[start]), True, level, _hold_noise(hold, level))
    log.info("no hold before the first swing; the free decay starts at the first sample")
    return Release(0, float(t[0]), False, math.nan)


#: Samples the early-period spectrum looks at, at most.
EARLY_SAMPLES = 20_000


def sunk_index(x: FloatArray, *, start: int, period_samples: int) -> int | None:
    """A cheap end of a long record's swing, so the fit runs on the decay, not the noise.

    The RMS over one-period windows is compared with its median over the last tenth of
    the record; the cut is four periods after the last window above three times that
    (a tail of noise is kept for the noise floor).

    Args:
        x: Signal, shape (N,).
        start: First sample of the free decay.
        period_samples: Samples per period.

    Returns:
        The exclusive end, or None to keep the whole record.
    """
    w = max(3, period_samples)
    seg = x[start:]
    if seg.size < 20 * w:
        return None
    _, rms = window_stats(seg, w)
    floor = float(np.median(rms[-max(rms.size // 10, 1) :]))
    above = np.nonzero(rms > 3.0 * floor)[0]
    if above.size == 0:
        return None
    cut = start + int(above[-1]) + w + max(4 * w, 48)
    return cut if cut < x.size - 4 * w else None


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
    m = min(n, max(64, n // 3), EARLY_SAMPLES)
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
    mean, _ = window_stats(seg, w)
    half = w // 2
    # Rest level: median window mean over the first half (a late disturbance is a minority).
    rest = float(np.median(mean[half : max(half + w, mean.size // 2)]))
    a0 = 0.5 * float(np.ptp(seg[:w]))
    big = max(8, 2 * w)
    _, rms = window_stats(seg, min(big, seg.size))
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
    t_extrema: FloatArray,
    values: FloatArray,
    *,
    noise_sd: float,
    period: float,
    t_last: float | None = None,
) -> float | None:
    """Time where the swing sinks into the noise.

    The swing of each half-cycle is half the peak-to-peak change between successive
    extrema, which does not depend on the rest value (a joint stopped by dry friction
    rests off it). The decay ends at the first half-cycle whose swing is at most 3 noise
    sd or that lasts too long (:func:`toeid.vibration.decrement.leading_swings`), or
    where the extrema stop while the record goes on (the joint at rest).

    Args:
        t_extrema: Times of successive, alternating extrema in [s], shape (M,).
        values: Their values relative to the rest value (signal unit), shape (M,).
        noise_sd: Noise standard deviation (signal unit), measured where the motion has
            died out.
        period: Oscillation period in [s].
        t_last: Last time of the record in [s], if known.

    Returns:
        Half a period after the last extremum that closes a swing above 3 noise sd, or
        None if the decay never sinks into the noise.
    """
    if t_extrema.size == 0:
        return None
    run = leading_swings(t_extrema, values, threshold=3.0 * noise_sd, period=period)
    if run < t_extrema.size - 1:
        return float(t_extrema[run]) + 0.5 * period
    if t_last is not None and t_last - float(t_extrema[-1]) > 1.5 * period:
        return float(t_extrema[-1]) + 0.5 * period
    return None


def stalled_swing(
    t_extrema: FloatArray, values: FloatArray, *, noise_sd: float, period: float
) -> tuple[float, float, float] | None:
    """The half-cycle that ended the decay by lasting too long while it still swung widely.

    A free decay's half-cycles last half a period; one lasting 0.75 of a period or more
    with a swing of 10 noise sd or more is no joint at rest (:func:`decay_end`) but
    turning points gone missing: repeated or dropped frames the time base did not see.

    Returns:
        (its start [s], its length [periods], its swing [signal unit]), or None.
    """
    run = leading_swings(t_extrema, values, threshold=3.0 * noise_sd, period=period)
    if run >= t_extrema.size - 1:
        return None
    swing = 0.5 * abs(float(values[run + 1] - values[run]))
    length = float(t_extrema[run + 1] - t_extrema[run]) / period
    if swing < 10.0 * noise_sd or length < 0.75:
        return None
    return float(t_extrema[run]), length, swing
